//! The report of one profile: what was rendered how (as the renderer chose it), the first frame,
//! a [`Summary`] per pass, per frame and per host phase, shares that add up to 100 %, notes on
//! timestamps that cannot be right, and every measured frame.

use super::{culling_used, light_loop_name, FrameSample, Frames, LavapipeThreads, BUILD_COMMIT};
use crate::stats::Summary;
use illume::options::{Named, RenderOptions};
use serde::{Deserialize, Serialize};

/// A pass is reported implausible when its GPU time is below this fraction of the host time its
/// share of the frame's shader invocations accounts for (see [`ProfileReport::new`]). Measured on
/// lavapipe: passes timed right sit at 0.13 (a G-buffer pass, cheap fragments) to 40 (tile culling,
/// few invocations) of their part; a Gouraud pass whose timestamps missed its work read 0.036.
pub const IMPLAUSIBLE_FRACTION: f64 = 0.05;

/// The name of the row that holds the GPU time between passes.
pub const BETWEEN_PASSES: &str = "between passes";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneReport {
    /// The file, or "default scene".
    pub scene: String,
    pub width: u32,
    pub height: u32,
    pub triangles: usize,
    pub lights: usize,
}

/// The options, and what the renderer did with them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptionsReport {
    /// `--shading` as given (phong, gouraud, flat, forward, auto).
    pub shading: String,
    /// Meshes per method the frame used (auto decides per mesh).
    pub meshes_per_method: Vec<(String, usize)>,
    pub specular: String,
    pub gbuffer_position: String,
    pub gbuffer_normal: String,
    /// The G-buffer's Vulkan formats: position, normal, material, depth.
    pub gbuffer_formats: [String; 4],
    pub gbuffer_bytes_per_pixel: u64,
    /// `--no-culling` / `--culling-in-pass`: what culling the frame may use…
    pub culling_allowed: String,
    /// …and what it did ("off" where the loop is unrolled or runs every light).
    pub culling_used: String,
    /// unrolled, all, tiled or tiled-shared; None without a deferred half.
    pub light_loop: Option<String>,
    /// The pixels the lighting pass ran over, [x0, y0, x1, y1].
    pub lit_rect: Option<[u32; 4]>,
    pub lighting_workgroup: Option<[u32; 2]>,
    /// uniform or storage.
    pub material_fetch: Option<String>,
    /// The specialisations allowed (all four by default; `--no-specialize` none).
    pub specialization: Vec<String>,
}

impl OptionsReport {
    pub fn new(shading: &str, options: &RenderOptions, plan: &illume::renderer::FramePlan) -> Self {
        let l = plan.lighting.as_ref();
        let mut per_method: Vec<(String, usize)> = Vec::new();
        for m in &plan.methods {
            match per_method.iter_mut().find(|(n, _)| n == m.name()) {
                Some((_, c)) => *c += 1,
                None => per_method.push((m.name().to_string(), 1)),
            }
        }
        let s = options.specialization;
        let specialization = [
            (s.scene_features, "scene-features"),
            (s.unrolled_lights, "unrolled-lights"),
            (s.lit_rect, "lit-rect"),
            (s.uniform_materials, "uniform-materials"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| n.to_string())
        .collect();
        let layout = options.layout;
        OptionsReport {
            shading: shading.to_string(),
            meshes_per_method: per_method,
            specular: options.specular.name().to_string(),
            gbuffer_position: layout.position.name().to_string(),
            gbuffer_normal: layout.normal.name().to_string(),
            gbuffer_formats: plan.gbuffer_formats.map(|f| format!("{f:?}")),
            gbuffer_bytes_per_pixel: layout.bytes_per_pixel(),
            culling_allowed: options.culling.name().to_string(),
            culling_used: l.map_or("off", |l| culling_used(l.light_loop)).to_string(),
            light_loop: l.map(|l| light_loop_name(l.light_loop).to_string()),
            lit_rect: l.map(|l| l.rect),
            lighting_workgroup: l.map(|l| [l.workgroup.0, l.workgroup.1]),
            material_fetch: l.map(|l| format!("{:?}", l.fetch).to_lowercase()),
            specialization,
        }
    }
}

/// Host time before the first frame, ms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SetupTimes {
    pub load_ms: f64,
    pub context_ms: f64,
    pub upload_ms: f64,
    pub targets_ms: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PassRow {
    pub pass: String,
    pub gpu_ms: Summary,
    /// Mean pass time ÷ mean GPU span: the passes and the time between them add up to 1.
    pub share: f64,
    /// Of the last measured frame (the same in every frame).
    pub vertex_invocations: Option<u64>,
    pub fragment_invocations: Option<u64>,
    pub compute_invocations: Option<u64>,
    /// Why the time cannot be right, when it cannot (see [`IMPLAUSIBLE_FRACTION`]).
    pub implausible: Option<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseRow {
    pub phase: String,
    pub ms: Summary,
    /// Mean phase time ÷ mean host frame time (the phases add up to 1 but for the profiler's own
    /// few µs around `render_into`).
    pub share: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileReport {
    pub commit: String,
    pub device: String,
    /// None on a device other than lavapipe.
    pub lavapipe_threads: Option<LavapipeThreads>,
    pub scene: SceneReport,
    pub options: OptionsReport,
    pub setup: SetupTimes,
    /// The first frame: pipelines created, shaders compiled ("first frame (pipelines + JIT)").
    pub first_frame: FrameSample,
    pub warmup_frames: usize,
    /// Measured frames (the statistics are over these).
    pub frames: usize,
    /// The GPU span per frame: the frame as this report defines it.
    pub frame_gpu_ms: Summary,
    /// Host wall time per frame (`Context::render_into`).
    pub frame_host_ms: Summary,
    /// One row per pass in recording order, then [`BETWEEN_PASSES`].
    pub passes: Vec<PassRow>,
    pub host_phases: Vec<PhaseRow>,
    /// What the numbers cannot show, one sentence each.
    pub notes: Vec<String>,
    /// Every measured frame.
    pub samples: Vec<FrameSample>,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    sum / n as f64
}

impl ProfileReport {
    /// The report of `frames`.
    ///
    /// Shares: the frame is the GPU span, first timestamp to last; each pass's share is its mean
    /// time over the mean span, and the rest (barriers between the passes) has its own row, so the
    /// shares add up to 100 %. (Ratios of medians do not add up: a median of sums is not the sum of
    /// medians.)
    ///
    /// Plausibility: the host's submit+wait time holds all of the frame's GPU work. Share it out by
    /// each pass's part of the frame's shader invocations (vertex + fragment + compute); a pass
    /// whose median GPU time is under [`IMPLAUSIBLE_FRACTION`] of its part ran outside its
    /// timestamps. Passes without invocations (copies) and devices without pipeline statistics are
    /// not judged.
    pub fn new(
        device: &str,
        lavapipe_threads: Option<LavapipeThreads>,
        scene: SceneReport,
        options: OptionsReport,
        setup: SetupTimes,
        frames: Frames,
    ) -> Self {
        let samples = frames.measured;
        let column = |f: &dyn Fn(&FrameSample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
        let frame_gpu = column(&|s| s.gpu_ms);
        let mean_span = mean(frame_gpu.iter().copied());
        let submit_wait = Summary::of(&column(&|s| s.submit_wait_ms));
        let mut names: Vec<&str> = Vec::new();
        for p in samples.iter().flat_map(|s| &s.passes) {
            if !names.contains(&p.name.as_str()) {
                names.push(&p.name);
            }
        }
        let last = samples.last();
        let frame_invocations: Option<u64> = last.and_then(|s| s.passes.iter().map(|p| p.invocations()).sum());
        let mut notes = Vec::new();
        let mut passes: Vec<PassRow> = names
            .iter()
            .map(|&name| {
                let ms: Vec<f64> = samples.iter().filter_map(|s| s.pass(name)).map(|p| p.gpu_ms).collect();
                let gpu_ms = Summary::of(&ms);
                let in_last = last.and_then(|s| s.pass(name));
                let implausible = match (in_last.and_then(|p| p.invocations()), frame_invocations) {
                    (Some(inv), Some(total)) if inv > 0 && total > 0 => {
                        let part = submit_wait.median * inv as f64 / total as f64;
                        (gpu_ms.median < IMPLAUSIBLE_FRACTION * part).then(|| {
                            format!(
                                "{name}: {:.3} ms for {inv} shader invocations is under {:.0} % of the {part:.1} ms of host \
                                 submit+wait that its {:.1} % of the frame's invocations stands for; the driver's timestamps \
                                 miss this pass's work (lavapipe does for the surface-lighting passes)",
                                gpu_ms.median,
                                100.0 * IMPLAUSIBLE_FRACTION,
                                100.0 * inv as f64 / total as f64
                            )
                        })
                    }
                    _ => None,
                };
                notes.extend(implausible.clone());
                PassRow {
                    pass: name.to_string(),
                    share: mean(samples.iter().map(|s| s.pass(name).map_or(0.0, |p| p.gpu_ms))) / mean_span,
                    gpu_ms,
                    vertex_invocations: in_last.and_then(|p| p.vertex_invocations),
                    fragment_invocations: in_last.and_then(|p| p.fragment_invocations),
                    compute_invocations: in_last.and_then(|p| p.compute_invocations),
                    implausible,
                }
            })
            .collect();
        let between = column(&|s| s.between_passes_ms());
        passes.push(PassRow {
            pass: BETWEEN_PASSES.into(),
            gpu_ms: Summary::of(&between),
            share: mean(between.iter().copied()) / mean_span,
            vertex_invocations: None,
            fragment_invocations: None,
            compute_invocations: None,
            implausible: None,
        });
        let host = column(&|s| s.host_ms);
        let mean_host = mean(host.iter().copied());
        type Phase = (&'static str, fn(&FrameSample) -> f64);
        let phases: [Phase; 4] = [
            ("prepare", |s| s.prepare_ms),
            ("record", |s| s.record_ms),
            ("submit+wait", |s| s.submit_wait_ms),
            ("readback", |s| s.readback_ms),
        ];
        let host_phases = phases
            .iter()
            .map(|(phase, f)| {
                let ms = column(f);
                PhaseRow { phase: phase.to_string(), share: mean(ms.iter().copied()) / mean_host, ms: Summary::of(&ms) }
            })
            .collect();
        let outside = Summary::of(&column(&|s| s.submit_wait_ms - s.gpu_ms));
        if outside.median > 1.0 && outside.median > 0.1 * submit_wait.median {
            notes.push(format!(
                "the host waited {:.1} ms per frame ({:.0} % of submit+wait) beyond the GPU span: work outside the \
                 timestamps, or the driver's queue starting late",
                outside.median,
                100.0 * outside.median / submit_wait.median
            ));
        }
        ProfileReport {
            commit: BUILD_COMMIT.to_string(),
            device: device.to_string(),
            lavapipe_threads,
            scene,
            options,
            setup,
            first_frame: frames.first,
            warmup_frames: frames.warmup.len(),
            frames: samples.len(),
            frame_gpu_ms: Summary::of(&frame_gpu),
            frame_host_ms: Summary::of(&host),
            passes,
            host_phases,
            notes,
            samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::PassSample;
    use super::*;

    fn pass(name: &str, start_ms: f64, gpu_ms: f64, invocations: u64) -> PassSample {
        PassSample {
            name: name.into(),
            gpu_ms,
            start_ms,
            vertex_invocations: Some(0),
            fragment_invocations: Some(0),
            compute_invocations: Some(invocations),
        }
    }

    /// Gouraud as lavapipe has timed it at high tessellation (docs/chart.md): the vertex lighting
    /// pass's 130 000 invocations read 0.012 ms, while the host waits 14 ms more than the GPU span.
    fn frame(i: usize) -> FrameSample {
        // One slow frame: its mean and median differ, as real runs' do.
        let jitter = if i == 0 { 20.0 } else { i as f64 * 0.1 };
        let passes = vec![
            pass("vertex lighting", 0.0, 0.012, 130_000),
            pass("raster", 0.5, 10.6 + jitter, 1_600_000),
            pass("readback", 11.5 + jitter, 0.3, 0),
        ];
        FrameSample {
            at_ms: i as f64 * 30.0,
            host_ms: 27.0 + jitter,
            gpu_ms: 11.8 + jitter,
            prepare_ms: 0.1,
            record_ms: 0.05,
            submit_wait_ms: 26.0 + jitter,
            readback_ms: 0.8,
            passes,
        }
    }

    fn report(frames: Vec<FrameSample>) -> ProfileReport {
        let options = RenderOptions::default();
        let plan = illume::renderer::FramePlan {
            methods: vec![illume::options::ShadingMethod::Gouraud],
            lighting: None,
            ..Default::default()
        };
        let scene = SceneReport { scene: "s".into(), width: 1, height: 1, triangles: 1, lights: 1 };
        let frames = Frames { first: frames[0].clone(), warmup: Vec::new(), measured: frames, plan: plan.clone() };
        ProfileReport::new("dev", None, scene, OptionsReport::new("gouraud", &options, &plan), SetupTimes::default(), frames)
    }

    #[test]
    fn shares_of_the_gpu_span_add_up_and_a_missed_pass_is_flagged() {
        let r = report((0..9).map(frame).collect());
        let names: Vec<&str> = r.passes.iter().map(|p| p.pass.as_str()).collect();
        assert_eq!(names, ["vertex lighting", "raster", "readback", BETWEEN_PASSES]);
        let total: f64 = r.passes.iter().map(|p| p.share).sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        let host: f64 = r.host_phases.iter().map(|p| p.share).sum();
        assert!(host <= 1.0 + 1e-12 && host > 0.9, "{host}");
        // 26.4 ms × 130 000 / 1 730 000 ≈ 2 ms stands for the pass; 0.012 ms is under 5 % of it.
        assert!(r.passes[0].implausible.as_deref().is_some_and(|t| t.contains("vertex lighting")), "{:?}", r.passes[0]);
        assert!(r.passes[1..].iter().all(|p| p.implausible.is_none()), "{:?}", r.passes);
        assert_eq!(r.notes.len(), 2, "the pass and the host's wait beyond the span: {:?}", r.notes);
        assert_eq!((r.frames, r.options.culling_used.as_str(), r.options.light_loop.as_deref()), (9, "off", None));
    }

    /// A frame of `passes` (name, GPU ms, vertex, fragment, compute invocations) one after another,
    /// the host waiting `submit_wait_ms` for it.
    fn measured(passes: &[(&str, f64, u64, u64, u64)], submit_wait_ms: f64) -> FrameSample {
        let mut start = 0.0;
        let passes: Vec<PassSample> = passes
            .iter()
            .map(|&(name, gpu_ms, v, f, c)| {
                let p = PassSample {
                    name: name.into(),
                    gpu_ms,
                    start_ms: start,
                    vertex_invocations: Some(v),
                    fragment_invocations: Some(f),
                    compute_invocations: Some(c),
                };
                start += gpu_ms;
                p
            })
            .collect();
        FrameSample {
            at_ms: 0.0,
            host_ms: submit_wait_ms + 1.0,
            gpu_ms: start,
            prepare_ms: 0.05,
            record_ms: 0.03,
            submit_wait_ms,
            readback_ms: 0.9,
            passes,
        }
    }

    #[test]
    fn measured_frames_are_judged_as_they_were_timed() {
        // A 162 432-triangle sphere, Gouraud, 1920×1080 (docs/profiling.md): an older build's
        // timestamps read 0.046 ms for the vertex lighting pass, which this build times at 5.2 ms.
        let missed =
            [("vertex lighting", 0.046, 0, 0, 81_792), ("raster", 72.188, 163_948, 5_275_280, 0), ("readback", 5.137, 0, 0, 0)];
        let r = report(vec![measured(&missed, 87.165); 5]);
        assert!(r.passes[0].implausible.is_some() && r.passes[1].implausible.is_none(), "{:?}", r.passes);
        let mut timed = missed;
        timed[0].1 = 5.208;
        let r = report(vec![measured(&timed, 87.165); 5]);
        assert!(r.passes.iter().all(|p| p.implausible.is_none()), "{:?}", r.passes);
        // The lowest ratio seen in a pass timed right: the G-buffer pass beside 16 lights' lighting
        // at 1280×720 (fragments cheap next to the lighting's compute invocations).
        let deferred =
            [("gbuffer", 20.384, 8_724, 1_566_432, 0), ("lighting", 192.023, 0, 0, 921_600), ("readback", 0.032, 0, 0, 0)];
        let r = report(vec![measured(&deferred, 214.415); 5]);
        assert!(r.notes.is_empty(), "{:?}", r.notes);
    }

    #[test]
    fn a_plausible_frame_has_no_notes() {
        let fine: Vec<FrameSample> = (0..5)
            .map(|i| {
                let mut f = frame(i);
                f.passes[0].gpu_ms = 1.5;
                f.submit_wait_ms = f.gpu_ms + 0.2;
                f
            })
            .collect();
        let r = report(fine);
        assert!(r.notes.is_empty(), "{:?}", r.notes);
    }
}
