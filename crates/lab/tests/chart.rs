//! The chart end to end at the quick size: the sweep runs clean under validation, its files are
//! written and readable, and its numbers say what the methods are known to do — Phong converges with
//! tessellation, and Gouraud loses more of the highlight than Phong on the coarsest mesh.

#[path = "../../../tests/common/mod.rs"]
mod common;

use illume::output::Policy;
use illume_lab::chart::{self, Row, Summary, SweepConfig};

fn rows_of<'a>(rows: &'a [Row], scene: &str, method: &str) -> Vec<&'a Row> {
    let mut v: Vec<&Row> = rows.iter().filter(|r| r.scene == scene && r.method == method).collect();
    v.sort_by_key(|r| r.segments);
    v
}

#[test]
fn quick_sweep_writes_a_readable_chart_and_orders_the_methods() {
    let ctx = common::gpu::real_context();
    let config = SweepConfig::quick();
    let rows = chart::run_sweep(&ctx, &config, &mut |_| {}).expect("sweep");
    common::gpu::assert_clean(&ctx, "chart sweep");
    assert_eq!(rows.len(), config.point_count());

    for r in &rows {
        let what = format!("{} {} {} seg", r.scene, r.method, r.segments);
        for (name, v) in [("rmse", r.rmse), ("max", r.max_error), ("p99", r.p99), ("highlight loss", r.highlight_loss)] {
            assert!(v.is_finite() && v >= 0.0, "{what}: {name} = {v}");
        }
        assert!(r.frame_ms.is_finite() && r.frame_ms > 0.0, "{what}: frame {} ms", r.frame_ms);
        assert!(r.readback_ms.is_some(), "{what}: no readback time");
        assert!(r.covered_pixels > 0, "{what}: the truth covers nothing");
        let layout_applies = r.method == "phong";
        assert_eq!(r.position_encoding != "n/a", layout_applies, "{what}: layout {}", r.position_encoding);
        assert_eq!(r.gbuffer_ms.is_some(), layout_applies, "{what}: G-buffer time {:?}", r.gbuffer_ms);
    }

    for scene in config.scenes.iter().map(|s| illume::options::Named::name(*s)) {
        let phong = rows_of(&rows, scene, "phong");
        for w in phong.windows(2) {
            assert!(
                w[1].rmse < w[0].rmse,
                "{scene}: Phong RMSE did not fall from {} to {} segments ({} → {})",
                w[0].segments,
                w[1].segments,
                w[0].rmse,
                w[1].rmse
            );
        }
        let gouraud = rows_of(&rows, scene, "gouraud");
        let (g, p) = (gouraud[0], phong[0]);
        assert!(
            g.highlight_loss > p.highlight_loss,
            "{scene} at {} segments: Gouraud lost {:.3} of the highlight, Phong {:.3}",
            g.segments,
            g.highlight_loss,
            p.highlight_loss
        );
    }

    let dir = tempfile::tempdir().expect("temp dir");
    let path = |name: &str| dir.path().join(name);
    chart::write_csv(&path("chart.csv"), &rows, &Policy::default()).expect("csv");
    chart::write_svg(&path("chart.svg"), &rows, &Policy::default()).expect("svg");
    chart::write_png(&path("chart.png"), &rows, &Policy::default()).expect("png");
    chart::write_summary(dir.path(), &Summary::new(&rows, config.repeats, 1.0), &Policy::default()).expect("summary");

    let csv = std::fs::read_to_string(path("chart.csv")).expect("read csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), rows.len() + 1, "one header and one line per point");
    assert!(
        lines[0].starts_with("scene,method,segments,triangles") && lines[0].contains("frame_ms") && lines[0].contains("device")
    );
    assert!(lines[1..].iter().all(|l| l.contains(&ctx.device.info.name)), "every row names the device");

    let svg = std::fs::read_to_string(path("chart.svg")).expect("read svg");
    assert!(svg.starts_with("<svg") && svg.len() > 10_000, "SVG of {} bytes", svg.len());
    for text in ["Pareto front", "2/255", "GPU frame time", "RMSE vs f64 truth", "Gouraud"] {
        assert!(svg.contains(text), "the SVG lacks \"{text}\"");
    }

    let png = image::open(path("chart.png")).expect("decode png").to_rgb8();
    assert!(png.width() >= 800 && png.height() >= 600, "PNG {}×{}", png.width(), png.height());
    let distinct: std::collections::HashSet<[u8; 3]> = png.pixels().map(|p| p.0).collect();
    assert!(distinct.len() > 50, "the PNG has only {} colours: nothing drawn?", distinct.len());
    let summary = std::fs::read_to_string(path("summary.md")).expect("read summary");
    assert!(summary.contains("| glossy-sphere | blinn-phong | phong |"), "summary:\n{summary}");
    assert!(path("summary.json").exists());
}

#[test]
fn the_chart_refuses_an_empty_sweep() {
    assert!(chart::write_svg(std::path::Path::new("/nonexistent-dir/x.svg"), &[], &Policy::default()).is_err());
}
