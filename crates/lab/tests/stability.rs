//! The stability suite: one test per case of crates/lab/src/stability/. Each runs the library case —
//! every method it applies to, measured against the f64 truth or an analytic expectation — and
//! asserts every measurement's documented bound (docs/stability.md), which includes zero NaN/Inf
//! pixels per method, and a clean validation layer.

#[path = "../../../tests/common/mod.rs"]
mod common;

use illume_lab::stability::{self, report};

fn check(id: u32) {
    let ctx = common::gpu::context();
    let case = stability::case(id).expect("case exists");
    let r = (case.run)(&ctx).unwrap_or_else(|e| panic!("case {id} ({}) could not run: {e}", case.name));
    common::gpu::assert_clean(&ctx, case.name);
    print!("{}", report::table(std::slice::from_ref(&r)));
    assert!(!r.measurements.is_empty(), "case {id} measured nothing");
    // Every method a case renders gets a NaN/Inf count; it must be zero.
    for m in r.measurements.iter().filter(|m| m.quantity.starts_with("NaN/Inf")) {
        assert_eq!(m.value, 0.0, "case {id}: {} wrote {} NaN/Inf pixels", m.method, m.value);
    }
    let failures: Vec<String> = r
        .failures()
        .iter()
        .map(|m| format!("{} / {}: {} (bound {})", m.method, m.quantity, report::number(m.value), m.bound))
        .collect();
    assert!(
        failures.is_empty(),
        "case {id} ({}): {} measurements outside their bounds:\n{}",
        case.name,
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn case_01_gouraud_loses_a_highlight_inside_a_large_triangle() {
    check(1);
}

#[test]
fn case_02_flat_shading_is_discontinuous_across_edges() {
    check(2);
}

#[test]
fn case_03_interpolated_normals_are_renormalised() {
    check(3);
}

#[test]
fn case_04_shininess_extremes_and_non_positive_specular_bases() {
    check(4);
}

#[test]
fn case_05_light_at_a_shaded_point_and_in_the_surface_plane() {
    check(5);
}

#[test]
fn case_06_opposite_light_and_view_back_faces_and_two_sided_materials() {
    check(6);
}

#[test]
fn case_07_zero_and_missing_normals_and_zero_area_triangles() {
    check(7);
}

#[test]
fn case_08_spotlight_cutoff_cone_and_exponent_extremes() {
    check(8);
}

#[test]
fn case_09_far_and_tiny_scenes_keep_position_precision() {
    check(9);
}

#[test]
fn case_10_thousands_of_lights_and_overflowing_brightness() {
    check(10);
}

#[test]
fn case_11_non_finite_parameters_past_loading() {
    check(11);
}

#[test]
fn case_12_method_by_tessellation_matrix() {
    check(12);
}

#[test]
fn case_13_f32_range_extents_and_near_planes() {
    check(13);
}
