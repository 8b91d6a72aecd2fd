//! `illume profile` and `illume info` end to end on lavapipe, with validation on: the outputs'
//! structure (JSON report, per-frame CSV, Chrome trace), the A/B modes, the thread sweep, and bad
//! input. Times are only checked to be finite and consistent, never against a speed.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

const SMALL: [&str; 4] = ["--width", "64", "--height", "48"];

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn illume(args: &[&str], env: &[(&str, &str)]) -> Run {
    // With validation: a run that draws a validation message fails.
    let out = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(args)
        .env("ILLUME_VALIDATION", "1")
        // The profiler's per-pass times need timestamps: the device as it is, whatever
        // ILLUME_DEVICE_PROFILE says.
        .env_remove("ILLUME_DEVICE_PROFILE")
        .envs(env.iter().copied())
        .output()
        .expect("run illume");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs a command that must succeed without a validation message, and returns its run.
fn ok(args: &[&str]) -> Run {
    let r = illume(args, &[]);
    assert_eq!(r.code, 0, "illume {}: {}", args.join(" "), r.stderr);
    assert!(!r.stderr.contains("vulkan ") && !r.stderr.contains("panicked"), "illume {}:\n{}", args.join(" "), r.stderr);
    r
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}):\n{text}"))
}

fn f(v: &Value) -> f64 {
    let x = v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"));
    assert!(x.is_finite(), "{v}");
    x
}

#[test]
fn a_profile_writes_its_report_samples_and_trace() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, trace) = (dir.path().join("frames.csv"), dir.path().join("trace.json"));
    let mut args = vec!["profile", "--frames", "5", "--warmup", "1", "--json", "-", "--validation"];
    args.extend(SMALL);
    args.extend(["--csv", csv.to_str().unwrap(), "--trace", trace.to_str().unwrap()]);
    let r = ok(&args);
    // `--json -`: the report on stdout, the table on stderr, no file named `-`.
    let report = json(&r.stdout);
    assert!(!Path::new("-").exists(), "--json - wrote a file named -");
    assert!(r.stderr.contains("first frame (pipelines + JIT)") && r.stderr.contains("frame (GPU span)"), "{}", r.stderr);
    assert_eq!((report["frames"].as_u64(), report["warmup_frames"].as_u64()), (Some(5), Some(1)));
    assert_eq!(report["samples"].as_array().unwrap().len(), 5);
    assert!(f(&report["first_frame"]["host_ms"]) > 0.0);
    let o = &report["options"];
    // The default scene has 4 lights: the unrolled loop, no culling, whatever culling allows.
    assert_eq!(
        (o["light_loop"].as_str(), o["culling_used"].as_str(), o["culling_allowed"].as_str()),
        (Some("unrolled"), Some("off"), Some("tile-pass"))
    );
    assert_eq!(o["gbuffer_formats"][0], "R32_SFLOAT");
    assert_eq!(report["lavapipe_threads"]["count"].as_u64(), Some(std::thread::available_parallelism().unwrap().get() as u64));
    let shares: f64 = report["passes"].as_array().unwrap().iter().map(|p| f(&p["share"])).sum();
    assert!((shares - 1.0).abs() < 1e-9, "{shares}");
    let median = &report["frame_gpu_ms"];
    let ci = median["median_ci95"].as_array().expect("5 frames give an interval");
    assert!(f(&ci[0]) <= f(&median["median"]) && f(&median["median"]) <= f(&ci[1]), "{median}");

    // One CSV line per frame: the first, the warm-up one, the five measured.
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 1 + 1 + 5, "{text}");
    assert!(
        lines[0].starts_with("side,kind,index,at_ms,host_ms,gpu_span_ms") && lines[0].ends_with("lighting ms,readback ms"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with(",first,0,") && lines[2].starts_with(",warmup,0,") && lines[7].starts_with(",measured,4,"),
        "{text}"
    );

    // The trace: Chrome trace-event JSON, host phases and GPU passes on their own tracks.
    let t = json(&std::fs::read_to_string(&trace).unwrap());
    let events = t["traceEvents"].as_array().expect("traceEvents");
    let track = |name: &str| {
        events
            .iter()
            .find(|e| e["ph"] == "M" && e["name"] == "thread_name" && e["args"]["name"] == name)
            .map(|e| e["tid"].clone())
    };
    let (host, gpu) = (track("host").expect("a host track"), track("GPU").expect("a GPU track"));
    assert_ne!(host, gpu);
    let complete: Vec<&Value> = events.iter().filter(|e| e["ph"] == "X").collect();
    for e in &complete {
        assert!(e["name"].is_string() && e["pid"].is_u64() && e["tid"].is_u64(), "{e}");
        assert!(f(&e["ts"]) >= 0.0 && f(&e["dur"]) >= 0.0, "{e}");
    }
    let named = |tid: &Value, name: &str| complete.iter().filter(|e| &e["tid"] == tid && e["name"] == name).count();
    for phase in ["load", "context", "upload", "targets"] {
        assert_eq!(named(&host, phase), 1, "{phase}");
    }
    // Seven frames, each with its four phases on the host track and its passes on the GPU track.
    for phase in ["prepare", "record", "submit+wait", "readback"] {
        assert_eq!(named(&host, phase), 7, "{phase}");
    }
    for pass in ["gbuffer", "lighting", "readback"] {
        assert_eq!(named(&gpu, pass), 7, "{pass}");
    }
    assert_eq!(named(&host, "first frame (pipelines + JIT)"), 1);
    // A frame's span holds its phases.
    let frame = complete.iter().find(|e| e["name"] == "measured frame 2").expect("measured frame 2");
    let (start, end) = (f(&frame["ts"]), f(&frame["ts"]) + f(&frame["dur"]));
    let inside = complete
        .iter()
        .filter(|e| e["tid"] == host && f(&e["ts"]) >= start - 1e-6 && f(&e["ts"]) + f(&e["dur"]) <= end + 1e-3)
        .count();
    assert_eq!(inside, 5, "the frame and its four phases");
}

#[test]
fn repeat_is_an_alias_of_frames_and_the_table_goes_to_stdout() {
    let mut args = vec!["profile", "--repeat", "3", "--warmup", "0"];
    args.extend(SMALL);
    let r = ok(&args);
    assert!(r.stdout.contains("3 measured frames after 0 warm-up"), "{}", r.stdout);
    assert!(r.stdout.lines().any(|l| l.starts_with("lighting ")), "{}", r.stdout);
}

#[test]
fn compare_alternates_two_option_sets_and_saved_runs_compare_unpaired() {
    let mut args = vec!["profile", "--frames", "5", "--warmup", "0", "--json", "-", "--validation"];
    args.extend(SMALL);
    args.extend(["--compare", "--shading phong", "--shading gouraud --width 32"]);
    let r = ok(&args);
    let c = json(&r.stdout);
    let cmp = &c["comparison"];
    assert_eq!((cmp["design"].as_str(), cmp["a_frames"].as_u64()), (Some("paired"), Some(5)));
    assert!(cmp["only_in_a"].as_array().unwrap().contains(&Value::from("lighting")), "{cmp}");
    assert!(cmp["only_in_b"].as_array().unwrap().contains(&Value::from("vertex lighting")), "{cmp}");
    let frame = &cmp["rows"][0];
    assert_eq!(frame["name"], "frame (GPU span)");
    let p = &frame["ratio"]["paired"];
    assert_eq!(p["a_faster"].as_u64().unwrap() + p["b_faster"].as_u64().unwrap() + p["ties"].as_u64().unwrap(), 5);
    assert!(f(&p["median"]) > 0.0);
    // B's --width replaced the profile's own; its height is the profile's.
    assert!(c["b"]["flags"].as_array().unwrap().contains(&Value::from("--width=32")), "{}", c["b"]);
    assert!(c["b"]["flags"].as_array().unwrap().contains(&Value::from("--height=48")), "{}", c["b"]);
    assert!(r.stderr.contains("B/A"), "{}", r.stderr);

    let dir = tempfile::tempdir().unwrap();
    let saved: Vec<String> = ["a.json", "b.json"]
        .iter()
        .map(|name| {
            let path = dir.path().join(name);
            let mut args = vec!["profile", "--frames", "5", "--warmup", "0", "--json", path.to_str().unwrap()];
            args.extend(SMALL);
            ok(&args);
            path.to_str().unwrap().to_string()
        })
        .collect();
    let r = ok(&["profile", "--compare-json", &saved[0], &saved[1], "--json", "-"]);
    let u = json(&r.stdout);
    assert_eq!(u["design"], "unpaired");
    assert!(f(&u["rows"][0]["ratio"]["unpaired"]["ratio"]) > 0.0, "{u}");
    assert!(r.stderr.contains("unpaired"), "{}", r.stderr);
}

#[test]
fn compare_binary_runs_two_builds_in_lock_step() {
    let this = env!("CARGO_BIN_EXE_illume");
    let mut args = vec!["profile", "--frames", "4", "--warmup", "1", "--json", "-", "--compare-binary", this];
    args.extend(SMALL);
    let r = ok(&args);
    let c = json(&r.stdout);
    assert_eq!(c["comparison"]["a_frames"].as_u64(), Some(4));
    assert_eq!(c["a"]["samples"].as_array().unwrap().len(), 4);
    assert_eq!(c["b"]["warmup_frames"].as_u64(), Some(1));
    assert!(c["comparison"]["only_in_a"].as_array().unwrap().is_empty(), "the same build has the same passes");
    assert!(r.stderr.contains("lock-step"), "{}", r.stderr);
}

#[test]
fn threads_profiles_each_count_in_its_own_process() {
    let mut args = vec!["profile", "--threads", "1,2", "--frames", "2", "--warmup", "0", "--json", "-"];
    args.extend(SMALL);
    let r = ok(&args);
    let all = json(&r.stdout);
    let runs = all["threads"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for (run, n) in runs.iter().zip([1, 2]) {
        assert_eq!(run["lp_num_threads"].as_u64(), Some(n));
        assert_eq!(run["report"]["lavapipe_threads"]["count"].as_u64(), Some(n));
        assert_eq!(run["report"]["lavapipe_threads"]["source"], "lp-num-threads");
        assert_eq!(run["report"]["frames"].as_u64(), Some(2));
    }
    assert!(r.stderr.lines().any(|l| l.trim_start().starts_with("2 ")), "a row per count:\n{}", r.stderr);
}

/// A failure: non-zero, one line naming `words`, no file left in `dir`.
fn fails(args: &[&str], words: &[&str], dir: &Path) {
    let r = illume(args, &[]);
    let what = format!("illume {}", args.join(" "));
    assert_ne!(r.code, 0, "{what} succeeded");
    assert!(!r.stderr.contains("panicked"), "{what}: {}", r.stderr);
    let lines: Vec<&str> = r.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{what}: {}", r.stderr);
    for w in words {
        assert!(lines[0].contains(w), "{what}: '{}' does not mention {w}", lines[0]);
    }
    assert!(r.stdout.is_empty(), "{what} printed: {}", r.stdout);
    assert_eq!(std::fs::read_dir(dir).unwrap().count(), 0, "{what} left files behind");
}

#[test]
fn bad_profile_input_fails_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("r.json");
    let out = out.to_str().unwrap();
    fails(&["profile", "--frames", "0", "--json", out], &["--frames 0"], d);
    fails(&["profile", "--frames", "3", "--duration", "1", "--json", out], &["--duration"], d);
    fails(&["profile", "--duration=-2", "--json", out], &["--duration"], d);
    fails(&["profile", "--compare", "--shadng phong", "", "--json", out], &["--compare A", "--shadng"], d);
    fails(&["profile", "--compare", "", "--width 'open", "--json", out], &["--compare B", "quotes"], d);
    fails(&["profile", "--compare", "", "", "--threads", "1", "--json", out], &["--threads and --compare"], d);
    fails(&["profile", "--threads", "0", "--json", out], &["--threads"], d);
    fails(&["profile", "--compare-json", "missing-a.json", "missing-b.json"], &["missing-a.json"], d);
    fails(&["profile", "--compare-binary", "/no/such/illume", "--json", out], &["/no/such/illume"], d);
    fails(&["profile", "--json", "/no/such/dir/r.json"], &["/no/such/dir"], d);
    fails(&["profile", "--csv", "-"], &["standard output"], d);
    let not_a_report = d.join("x.json");
    std::fs::write(&not_a_report, "{\"a\": 1}").unwrap();
    let r = illume(&["profile", "--compare-json", not_a_report.to_str().unwrap(), not_a_report.to_str().unwrap()], &[]);
    assert!(
        r.code != 0 && r.stderr.lines().count() == 1 && r.stderr.contains("not an `illume profile --json` report"),
        "{}",
        r.stderr
    );
}

#[test]
fn info_reports_the_loader_layers_drivers_memory_and_queues() {
    let r = ok(&["info", "--json"]);
    let info = json(&r.stdout);
    assert!(info["loader_version"].as_str().is_some_and(|v| v.starts_with("1.")), "{info}");
    assert_eq!(info["validation_layer"], true, "the tests run with the validation layer installed");
    assert!(info["layers"].as_array().unwrap().iter().any(|l| l["name"] == "VK_LAYER_KHRONOS_validation"));
    let drivers = &info["drivers"];
    assert!(drivers["source"].is_string() && !drivers["manifests"].as_array().unwrap().is_empty(), "{drivers}");
    let lavapipe =
        info["devices"].as_array().unwrap().iter().find(|d| d["name"].as_str().unwrap().contains("llvmpipe")).expect("lavapipe");
    let in_use = &lavapipe["driver_in_use"];
    assert!(in_use["library"].as_str().is_some_and(|l| l.contains("lvp")), "{in_use}");
    assert!(in_use["manifest"].as_str().is_some_and(|m| m.ends_with(".json")), "{in_use}");
    assert!(lavapipe["memory_heaps"].as_array().unwrap().iter().all(|h| h["size_bytes"].as_u64().unwrap() > 0));
    assert!(!lavapipe["memory_types"].as_array().unwrap().is_empty());
    let q = &lavapipe["queue_families"][0];
    assert!(
        q["timestamp_valid_bits"].as_u64().unwrap() > 0 && q["flags"].as_array().unwrap().contains(&Value::from("COMPUTE")),
        "{q}"
    );
    // The manifest list follows VK_DRIVER_FILES when it is set.
    let manifest = in_use["manifest"].as_str().unwrap();
    let r = illume(&["info", "--json"], &[("VK_DRIVER_FILES", manifest)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let only = json(&r.stdout);
    assert_eq!(only["drivers"]["source"], "VK_DRIVER_FILES");
    assert_eq!(only["drivers"]["manifests"].as_array().unwrap().len(), 1);
    let text = ok(&["info"]).stdout;
    assert!(text.contains("Vulkan loader") && text.contains("timestampValidBits") && text.contains("driver in use"), "{text}");
}
