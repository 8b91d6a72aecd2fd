//! The profiler's measurements on a real device (lavapipe, validation on): per-frame samples, the
//! report built from them, paired alternation on one context, and the trace of the frames. Only
//! structure and consistency are checked, never speed.

#[path = "../../../tests/common/mod.rs"]
mod common;

use illume::options::{RenderOptions, Shading, ShadingMethod};
use illume::scene::builtin::Builtin;
use illume::{FrameTargets, GpuScene};
use illume_lab::profile::compare::{self, alternate, Ratio};
use illume_lab::profile::{
    self, FrameCounts, FrameSetup, LavapipeThreads, Measure, OptionsReport, ProfileReport, SceneReport, SetupTimes,
};
use illume_lab::trace::Trace;
use std::time::Instant;

#[test]
fn a_profile_reports_every_frame_and_shares_that_add_up() {
    let ctx = common::gpu::real_context();
    let built = Builtin::LightField { lights: 16, spheres_per_side: 2, segments: 12 }.build().unwrap();
    let (view, scene) = (built.view(96, 64), built.scene);
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let options = RenderOptions::default();
    let targets = FrameTargets::new(&ctx, view.width, view.height, options.layout).unwrap();
    let setup = FrameSetup { scene: &scene, gpu: &gpu, view: &view, options: &options, targets: &targets };
    let origin = Instant::now();
    let frames = profile::measure(&ctx, &setup, FrameCounts { warmup: 1, measure: Measure::Frames(6) }, origin).unwrap();
    common::gpu::assert_clean(&ctx, "profiled frames");
    assert_eq!((frames.warmup.len(), frames.measured.len()), (1, 6));
    let all: Vec<_> = std::iter::once(&frames.first).chain(&frames.warmup).chain(&frames.measured).collect();
    for (i, f) in all.iter().enumerate() {
        let names: Vec<&str> = f.passes.iter().map(|p| p.name.as_str()).collect();
        // 16 lights: above the unrolled loop's 8, so the tile culling pass runs.
        assert_eq!(names, ["gbuffer", "tile culling", "lighting", "readback"], "frame {i}");
        let sum: f64 = f.passes.iter().map(|p| p.gpu_ms).sum();
        assert!(f.gpu_ms.is_finite() && f.gpu_ms > 0.0 && f.gpu_ms >= sum - 1e-9, "frame {i}: {f:?}");
        // Passes are recorded in order and do not overlap.
        for w in f.passes.windows(2) {
            assert!(w[1].start_ms >= w[0].start_ms + w[0].gpu_ms - 1e-9, "frame {i}: {:?}", f.passes);
        }
        let phases = f.prepare_ms + f.record_ms + f.submit_wait_ms + f.readback_ms;
        assert!(phases > 0.0 && phases <= f.host_ms + 1e-9, "frame {i}: {f:?}");
        assert!(f.submit_wait_ms >= f.gpu_ms * 0.5, "the host waits for the GPU's work: {f:?}");
        if i > 0 {
            assert!(f.at_ms > all[i - 1].at_ms, "frames in order");
        }
    }
    let lighting = frames.plan.lighting.as_ref().expect("a deferred half");
    assert_eq!(profile::light_loop_name(lighting.light_loop), "tiled");

    let report = ProfileReport::new(
        &ctx.device.info.name,
        Some(LavapipeThreads::current()),
        SceneReport { scene: "light field".into(), width: 96, height: 64, triangles: scene.triangle_count(), lights: 16 },
        OptionsReport::new("phong", &options, &frames.plan),
        SetupTimes::default(),
        frames.clone(),
    );
    assert_eq!(report.options.culling_used, "tile-pass");
    assert_eq!(report.options.gbuffer_formats, ["R32_SFLOAT", "R16G16_SNORM", "R32_UINT", "D32_SFLOAT"]);
    let shares: f64 = report.passes.iter().map(|p| p.share).sum();
    assert!((shares - 1.0).abs() < 1e-9, "shares add up to {shares}");
    assert!(report.passes.iter().all(|p| p.implausible.is_none()), "{:?}", report.notes);
    assert_eq!(report.samples, frames.measured);
    assert!(report.frame_gpu_ms.median_ci95.is_some(), "6 frames give an interval");
    // A saved report reads back whole (--compare-json), its numbers to the last digit or two.
    let back: ProfileReport = serde_json::from_str(&serde_json::to_string(&report).unwrap()).unwrap();
    assert_eq!((&back.options, &back.scene, back.frames), (&report.options, &report.scene, report.frames));
    assert_eq!(back.samples.len(), report.samples.len());
    for (b, r) in back.samples.iter().zip(&report.samples) {
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
        assert!(close(b.gpu_ms, r.gpu_ms) && close(b.host_ms, r.host_ms), "{b:?} vs {r:?}");
        assert_eq!(b.passes.len(), r.passes.len());
        assert!(b.passes.iter().zip(&r.passes).all(|(p, q)| p.name == q.name && close(p.gpu_ms, q.gpu_ms)));
    }
}

#[test]
fn paired_frames_alternate_on_one_context_and_trace_on_their_tracks() {
    let ctx = common::gpu::real_context();
    let built = Builtin::LightField { lights: 4, spheres_per_side: 2, segments: 12 }.build().unwrap();
    let (view, scene) = (built.view(80, 48), built.scene);
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let phong = RenderOptions::default();
    let gouraud = RenderOptions { shading: Shading::All(ShadingMethod::Gouraud), ..Default::default() };
    let targets = FrameTargets::new(&ctx, view.width, view.height, phong.layout).unwrap();
    let a = FrameSetup { scene: &scene, gpu: &gpu, view: &view, options: &phong, targets: &targets };
    let b = FrameSetup { options: &gouraud, ..a };
    let origin = Instant::now();
    let (sa, sb) = alternate(|n| n < 5, || a.render(&ctx, origin).map(|r| r.0), || b.render(&ctx, origin).map(|r| r.0)).unwrap();
    common::gpu::assert_clean(&ctx, "alternating frames");
    // AB, BA, AB…: B's frame of pair 1 comes before A's.
    assert!(sa[0].at_ms < sb[0].at_ms && sb[1].at_ms < sa[1].at_ms, "{:?} {:?}", sa[1].at_ms, sb[1].at_ms);
    let c = compare::paired(("phong", &sa), ("gouraud", &sb));
    assert_eq!(c.a_frames, 5);
    assert!(c.only_in_a.contains(&"lighting".to_string()) && c.only_in_b.contains(&"vertex lighting".to_string()), "{c:?}");
    for r in &c.rows {
        let Ratio::Paired(p) = r.ratio else { panic!("paired") };
        assert_eq!(p.pairs, 5);
        assert_eq!(p.a_faster + p.b_faster + p.ties, 5);
        assert!(r.ratio.value().is_finite() && r.ratio.value() > 0.0, "{r:?}");
    }

    let mut trace = Trace::starting_at(origin);
    let ta = trace.frame_tracks("A");
    let tb = trace.frame_tracks("B");
    for (tracks, samples) in [(ta, &sa), (tb, &sb)] {
        for (i, s) in samples.iter().enumerate() {
            trace.frame(tracks, &format!("frame {i}"), s.at_ms * 1e3, s);
        }
    }
    // A caller with only the engine's output (the batch runner) traces a frame from it.
    let start = Instant::now();
    let out = ctx.render_into(&scene, &gpu, &view, &phong, &targets).unwrap();
    let end = Instant::now();
    common::gpu::assert_clean(&ctx, "the traced frame");
    trace.render(ta, "rendered", start, end, &out);
    let json = trace.to_json();
    let events = json["traceEvents"].as_array().unwrap();
    let on = |tid: u64, name: &str| events.iter().filter(|e| e["ph"] == "X" && e["tid"] == tid && e["name"] == name).count();
    assert_eq!((on(1, "frame 0"), on(1, "submit+wait"), on(2, "lighting"), on(2, "gbuffer")), (1, 6, 6, 6));
    assert_eq!((on(3, "frame 4"), on(4, "vertex lighting"), on(4, "raster"), on(4, "lighting")), (1, 5, 5, 0));
    let event = |name: &str| events.iter().find(|e| e["ph"] == "X" && e["name"] == name).unwrap();
    let rendered = event("rendered");
    let us = |e: &serde_json::Value, key: &str| e[key].as_f64().unwrap();
    let ms = (end - start).as_secs_f64() * 1e3;
    assert!((us(rendered, "dur") - ms * 1e3).abs() < 1.0, "{rendered}");
    assert!((us(rendered, "ts") - (start - origin).as_secs_f64() * 1e6).abs() < 1.0, "{rendered}");
    let phases = ["prepare", "record", "submit+wait", "readback"];
    let spans: Vec<&serde_json::Value> =
        events.iter().filter(|e| e["tid"] == 1 && phases.contains(&e["name"].as_str().unwrap_or(""))).rev().take(4).collect();
    let (from, to) = (us(rendered, "ts"), us(rendered, "ts") + us(rendered, "dur"));
    for e in &spans {
        assert!(us(e, "ts") >= from - 1e-6 && us(e, "ts") + us(e, "dur") <= to + 1.0, "{e} outside {rendered}");
    }
    let submit = spans.iter().find(|e| e["name"] == "submit+wait").unwrap();
    let lighting = events.iter().rfind(|e| e["tid"] == 2 && e["name"] == "lighting").unwrap();
    let pass = out.passes.iter().find(|p| p.name == "lighting").unwrap();
    assert!((us(lighting, "ts") - us(submit, "ts") - pass.start_ms * 1e3).abs() < 1e-3, "{lighting} {submit}");
    assert!((us(lighting, "dur") - pass.ms * 1e3).abs() < 1e-3, "{lighting}");
}
