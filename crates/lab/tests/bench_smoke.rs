//! The benchmarks and the profiler run end to end on a tiny configuration (they are measured by hand
//! with `illume bench perf`; here only their plumbing and sanity are checked, never their speed).

#[path = "../../../tests/common/mod.rs"]
mod common;

use illume::compare::max_abs_diff;
use illume::output::Policy;
use illume::scene::builtin::Builtin;
use illume_lab::bench::perf::{self, PerfConfig, VARIANTS};

#[test]
fn perf_sweep_produces_a_row_per_variant_and_point() {
    let ctx = common::gpu::real_context();
    let config = PerfConfig {
        resolutions: vec![(160, 90)],
        light_counts: vec![1, 16],
        segments: vec![8],
        triangle_lights: 4,
        repeats: 1,
        ..PerfConfig::default()
    };
    let rows = perf::run(&ctx, &config, |_, _| {}).unwrap();
    common::gpu::assert_clean(&ctx, "perf sweep");
    // 2 light counts × 5 variants + 1 triangle point × 5 variants.
    assert_eq!(rows.len(), 15, "{rows:#?}");
    for v in VARIANTS {
        assert_eq!(rows.iter().filter(|r| r.variant == v).count(), 3, "variant {v}");
    }
    for r in &rows {
        assert!(r.frame_ms.is_finite() && r.frame_ms > 0.0, "{r:?}");
        assert!(r.pixel_lights_per_s.is_finite() && r.pixel_lights_per_s > 0.0, "{r:?}");
        assert!(r.triangles > 0 && r.device.contains("llvmpipe"));
        // The CSV names the frames measured, their spread, the thread count and the build.
        assert_eq!(r.frames, 1, "{r:?}");
        assert!(r.frame_ms_min <= r.frame_ms && r.frame_ms <= r.frame_ms_max && r.frame_ms_p10 <= r.frame_ms_p90, "{r:?}");
        assert_eq!(r.lavapipe_threads, Some(illume_lab::profile::LavapipeThreads::current().count));
        assert!(!r.commit.is_empty());
        // Culling is conservative: a pixel's tile list holds every light that reaches the pixel.
        assert!(
            r.reaching_lights > 0.0 && r.tile_list_lights >= r.reaching_lights && r.tile_list_lights <= r.lights as f64,
            "{r:?}"
        );
        // The culled rows carry the paired lighting ÷ CPU ratio (the CPU baseline runs beside them).
        assert_eq!(r.lighting_vs_cpu.is_some(), r.variant == VARIANTS[0], "{r:?}");
        assert!(r.lighting_vs_cpu.is_none_or(|x| x.is_finite() && x > 0.0), "{r:?}");
    }
    let dir = tempfile::tempdir().unwrap();
    illume_lab::bench::plot::write_png(&dir.path().join("perf.png"), &rows, &Policy::default()).unwrap();
    illume_lab::bench::plot::write_svg(&dir.path().join("perf.svg"), &rows, &Policy::default()).unwrap();
    assert!(std::fs::metadata(dir.path().join("perf.png")).unwrap().len() > 10_000);
    assert!(std::fs::read_to_string(dir.path().join("perf.svg")).unwrap().contains("Frame time vs light count"));
}

#[test]
fn the_cpu_baseline_matches_the_gpu_lighting_pass() {
    // Same equation over the same G-buffer: the f32 CPU image equals the GPU's to f32 rounding.
    let ctx = common::gpu::real_context();
    let built = Builtin::LightField { lights: 32, spheres_per_side: 2, segments: 16 }.build().unwrap();
    let (view, scene) = (built.view(160, 90), built.scene);
    let gpu = illume::GpuScene::new(&ctx, &scene).unwrap();
    let out = ctx
        .render(
            &scene,
            &gpu,
            &view,
            &illume::RenderOptions { read_gbuffer: illume::options::GBufferRead::Surfaces, ..Default::default() },
        )
        .unwrap();
    common::gpu::assert_clean(&ctx, "CPU baseline");
    let cpu =
        illume_lab::bench::cpu_baseline::shade(&scene, &view, out.gbuffer.as_ref().unwrap(), illume::SpecularModel::BlinnPhong);
    let max = max_abs_diff(&out.pixels, &cpu, 3);
    // Culling drops < 0.5/255 per light the GPU skips; the CPU baseline is brute force.
    assert!(max < 2.0 / 255.0, "CPU baseline and GPU differ by {max}");
}

#[test]
fn the_wall_fills_the_view_and_every_light_reaches_every_pixel() {
    let ctx = common::gpu::real_context();
    let config = illume_lab::bench::wall::WallConfig { width: 160, height: 90, lights: 12, frames: 2, compare_loop: true };
    let r = illume_lab::bench::wall::run(&ctx, &config).unwrap();
    common::gpu::assert_clean(&ctx, "wall bench");
    // Every pixel is wall, so covered pixels × lights counts every evaluation.
    assert_eq!(r.covered_pixels, 160 * 90, "{r:?}");
    assert_eq!(r.lighting_ms.len(), 2, "{r:?}");
    assert!(r.median_lighting_ms.is_finite() && r.median_lighting_ms > 0.0, "{r:?}");
    assert!(r.pixel_lights_per_s.is_finite() && r.pixel_lights_per_s > 0.0, "{r:?}");
    // The paired side: one frame of the loop next to each frame of the default.
    let l = r.loop_side.as_ref().expect("compare_loop");
    assert_eq!(l.lighting_ms.len(), 2, "{r:?}");
    assert!(l.median_ratio.is_finite() && l.median_ratio > 0.0 && l.default_faster <= 2, "{r:?}");
    // Every light is in front of the wall (N = +Z, the wall at z = 0) and has no range: each one
    // lights every pixel, so culling could drop none of them.
    let (scene, _) = illume_lab::bench::wall::scene(12, 160, 90).unwrap();
    assert_eq!(scene.lights.len(), 12);
    for l in &scene.lights {
        assert!(l.position.z > 0.0, "{l:?}");
        assert_eq!(l.attenuation, illume::scene::Attenuation::Khr { range: None }, "{l:?}");
    }
}
