//! The default G-buffer layout is the smallest whose error (against RGBA32F positions and normals,
//! same scenes, same device) stays below 0.5/255 on the built-in scenes: it passes, and every smaller
//! layout fails.

#[path = "../../../tests/common/mod.rs"]
mod common;

use illume::gbuffer_layout::GBufferLayout;
use illume_lab::bench::gbuffer::{all_layouts, measure, DEFAULT_BOUND};

#[test]
fn the_default_layout_is_the_smallest_within_half_a_step() {
    let ctx = common::gpu::real_context();
    let results = measure(&ctx, 320, 200).unwrap();
    common::gpu::assert_clean(&ctx, "G-buffer layouts");
    for r in &results {
        println!("{:40} {:3} B/px  max error {:.3}/255  ({})", r.layout, r.bytes_per_pixel, r.max_error * 255.0, r.worst_scene);
    }
    let default = GBufferLayout::default();
    let index = all_layouts().iter().position(|l| *l == default).unwrap();
    assert!(results[index].max_error < DEFAULT_BOUND, "the default layout errs by {:.3}/255", results[index].max_error * 255.0);
    for r in results.iter().filter(|r| r.bytes_per_pixel < default.bytes_per_pixel()) {
        assert!(
            r.max_error >= DEFAULT_BOUND,
            "{} is smaller than the default and within the bound ({:.3}/255): it should be the default",
            r.layout,
            r.max_error * 255.0
        );
    }
}
