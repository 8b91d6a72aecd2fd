//! The profile's tables as text.

use illume_lab::profile::compare::{Comparison, Design, Ratio};
use illume_lab::profile::{FrameSample, ProfileReport};
use illume_lab::stats::{Summary, BOOTSTRAP_RESAMPLES};
use std::fmt::Write as _;

fn ci(c: Option<[f64; 2]>, digits: usize) -> String {
    c.map_or("—".into(), |[lo, hi]| format!("[{lo:.digits$}, {hi:.digits$}]"))
}

fn count(c: Option<u64>) -> String {
    c.map_or("-".into(), |c| c.to_string())
}

fn header() -> String {
    format!("{:>8} {:>21} {:>8} {:>8} {:>8} {:>8}", "median", "95 % CI of median", "p10", "p90", "min", "max")
}

fn summary(s: &Summary) -> String {
    format!("{:>8.3} {:>21} {:>8.3} {:>8.3} {:>8.3} {:>8.3}", s.median, ci(s.median_ci95, 3), s.p10, s.p90, s.min, s.max)
}

/// One frame in a line: host time and its phases, GPU span.
pub fn frame_line(s: &FrameSample) -> String {
    format!(
        "host {:.1} ms (prepare {:.1}, record {:.2}, submit+wait {:.1}, readback {:.2}), GPU span {:.1} ms",
        s.host_ms, s.prepare_ms, s.record_ms, s.submit_wait_ms, s.readback_ms, s.gpu_ms
    )
}

/// The options as the renderer used them, on two lines.
fn options(r: &ProfileReport) -> String {
    let o = &r.options;
    let meshes: Vec<String> = o.meshes_per_method.iter().map(|(m, n)| format!("{n} {m}")).collect();
    let [pf, nf, mf, df] = &o.gbuffer_formats;
    let lighting = match (&o.light_loop, o.lit_rect, o.lighting_workgroup, &o.material_fetch) {
        (Some(l), Some([x0, y0, x1, y1]), Some([wx, wy]), Some(fetch)) => format!(
            "light loop {l}, culling {} (allowed: {}), lit rect {}×{} at ({x0}, {y0}), workgroup {wx}×{wy}, materials from a {fetch} buffer",
            o.culling_used,
            o.culling_allowed,
            x1 - x0,
            y1 - y0
        ),
        _ => "no deferred lighting pass (no Phong meshes)".into(),
    };
    format!(
        "shading {} (meshes: {}), specular {}, G-buffer {} {pf} + {} {nf} + material {mf} + depth {df} ({} B/pixel), \
         specialised: {}\n{lighting}\n",
        o.shading,
        meshes.join(", "),
        o.specular,
        o.gbuffer_position,
        o.gbuffer_normal,
        o.gbuffer_bytes_per_pixel,
        if o.specialization.is_empty() { "nothing".into() } else { o.specialization.join(", ") }
    )
}

pub fn report(r: &ProfileReport) -> String {
    let mut out = String::new();
    let s = &r.scene;
    let _ = writeln!(out, "{} — {}×{}, {} triangles, {} lights", s.scene, s.width, s.height, s.triangles, s.lights);
    out += &options(r);
    let _ = writeln!(
        out,
        "device: {}{}; build {}",
        r.device,
        r.lavapipe_threads.map(|t| format!(", lavapipe threads {t}")).unwrap_or_default(),
        r.commit
    );
    let u = &r.setup;
    let _ = writeln!(
        out,
        "setup: load {:.1} ms, context {:.1} ms, upload {:.1} ms, targets {:.1} ms",
        u.load_ms, u.context_ms, u.upload_ms, u.targets_ms
    );
    let _ = writeln!(out, "first frame (pipelines + JIT): {}", frame_line(&r.first_frame));
    let _ = writeln!(
        out,
        "{} measured frames after {} warm-up; ms; 95 % CI: bootstrap of the median, {BOOTSTRAP_RESAMPLES} resamples",
        r.frames, r.warmup_frames
    );
    let _ = writeln!(
        out,
        "{:<22} {}  {:>6} {:>12} {:>11} {:>11}",
        "GPU (timestamps)",
        header(),
        "share",
        "vertex inv.",
        "frag. inv.",
        "compute inv."
    );
    for p in &r.passes {
        let _ = writeln!(
            out,
            "{:<22} {}  {:>5.1}% {:>12} {:>11} {:>11}{}",
            p.pass,
            summary(&p.gpu_ms),
            100.0 * p.share,
            count(p.vertex_invocations),
            count(p.fragment_invocations),
            count(p.compute_invocations),
            if p.implausible.is_some() { "  ← implausible: timestamps miss this pass's work (see notes)" } else { "" }
        );
    }
    let _ = writeln!(out, "{:<22} {}  100.0%", "frame (GPU span)", summary(&r.frame_gpu_ms));
    let _ = writeln!(out, "{:<22} {}  {:>6}", "host (wall clock)", header(), "share");
    for p in &r.host_phases {
        let _ = writeln!(out, "{:<22} {}  {:>5.1}%", p.phase, summary(&p.ms), 100.0 * p.share);
    }
    let _ = writeln!(out, "{:<22} {}  100.0%", "frame (host wall)", summary(&r.frame_host_ms));
    for n in &r.notes {
        let _ = writeln!(out, "note: {n}");
    }
    out
}

fn verdict(r: &Ratio) -> &'static str {
    match r.ci95() {
        None => "no interval (too few samples, or a zero time)",
        Some([lo, _]) if lo > 1.0 => "B slower",
        Some([_, hi]) if hi < 1.0 => "B faster",
        Some(_) => "no difference detected",
    }
}

pub fn comparison(c: &Comparison, how: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "A: {}\nB: {}", c.a, c.b);
    match c.design {
        Design::Paired => {
            let _ = writeln!(
                out,
                "paired: {} pairs ({} frames), order AB, BA, AB, …; {how}; B/A: median of per-pair ratios, 95 % CI: bootstrap \
                 of that median over pairs ({BOOTSTRAP_RESAMPLES} resamples)",
                c.a_frames,
                2 * c.a_frames
            );
        }
        Design::Unpaired => {
            let _ = writeln!(
                out,
                "unpaired: {} frames of A, {} of B, measured apart; {how}; B/A: ratio of medians, 95 % CI: bootstrap of A and \
                 B independently ({BOOTSTRAP_RESAMPLES} resamples), which cannot see drift between the two runs",
                c.a_frames, c.b_frames
            );
        }
    }
    let counts_header = if c.design == Design::Paired { "  pairs B faster / A faster" } else { "" };
    let _ = writeln!(out, "{:<22} {:>10} {:>10} {:>8} {:>18}  {:<24}{counts_header}", "", "A ms", "B ms", "B/A", "95 % CI", "");
    for r in &c.rows {
        let counts = match r.ratio {
            Ratio::Paired(p) => format!("  {:>5} / {}", p.b_faster, p.a_faster),
            Ratio::Unpaired(_) => String::new(),
        };
        let _ = writeln!(
            out,
            "{:<22} {:>10.3} {:>10.3} {:>8.4} {:>18}  {:<24}{counts}",
            r.name,
            r.a_median_ms,
            r.b_median_ms,
            r.ratio.value(),
            ci(r.ratio.ci95(), 4),
            verdict(&r.ratio)
        );
    }
    if !c.only_in_a.is_empty() {
        let _ = writeln!(out, "only in A: {}", c.only_in_a.join(", "));
    }
    if !c.only_in_b.is_empty() {
        let _ = writeln!(out, "only in B: {}", c.only_in_b.join(", "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use illume::options::{RenderOptions, ShadingMethod};
    use illume::renderer::FramePlan;
    use illume_lab::profile::{Frames, OptionsReport, PassSample, SceneReport, SetupTimes};

    #[test]
    fn an_implausible_pass_is_marked_on_its_line() {
        let pass = |name: &str, start_ms, gpu_ms, v, f, c| PassSample {
            name: name.into(),
            gpu_ms,
            start_ms,
            vertex_invocations: Some(v),
            fragment_invocations: Some(f),
            compute_invocations: Some(c),
        };
        // Timestamps that missed the vertex lighting's work (0.046 ms for 81 792 invocations).
        let frame = FrameSample {
            at_ms: 0.0,
            host_ms: 88.0,
            gpu_ms: 77.4,
            prepare_ms: 0.05,
            record_ms: 0.03,
            submit_wait_ms: 87.2,
            readback_ms: 0.7,
            passes: vec![
                pass("vertex lighting", 0.0, 0.046, 0, 0, 81_792),
                pass("raster", 0.1, 72.2, 163_948, 5_275_280, 0),
                pass("readback", 72.3, 5.1, 0, 0, 0),
            ],
        };
        let plan = FramePlan { methods: vec![ShadingMethod::Gouraud], lighting: None, ..Default::default() };
        let frames = Frames { first: frame.clone(), warmup: Vec::new(), measured: vec![frame; 5], plan: plan.clone() };
        let r = ProfileReport::new(
            "dev",
            None,
            SceneReport { scene: "sphere".into(), width: 1920, height: 1080, triangles: 162_432, lights: 1 },
            OptionsReport::new("gouraud", &RenderOptions::default(), &plan),
            SetupTimes::default(),
            frames,
        );
        let text = report(&r);
        let line = |name: &str| text.lines().find(|l| l.starts_with(name)).unwrap_or_else(|| panic!("no {name} line:\n{text}"));
        assert!(line("vertex lighting ").contains("← implausible"), "{text}");
        assert!(!line("raster ").contains("implausible"), "{text}");
        assert!(text.lines().any(|l| l.starts_with("note: vertex lighting: 0.046 ms")), "{text}");
    }
}
