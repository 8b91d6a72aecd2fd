//! The output formats a dataset reads, end to end through `illume batch` and `illume render`: EXR
//! compression (compressed AOV files decode to the uncompressed files' samples, bit for bit), the
//! depth AOV as a 16-bit PNG (round(depth × scale), clamped, 0 where nothing is hit) and as a
//! float32 `.npy` (the EXR layer's values), and a bad compression name as a one-line usage error.

use exr::prelude::{FlatSamples, ReadChannels, ReadLayers};
use std::path::{Path, PathBuf};
use std::process::Command;

fn illume() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
    c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c
}

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf")
}

/// Every channel of an EXR file: (layer name, channel name, samples as bit patterns).
type Channels = Vec<(String, String, Vec<u32>)>;

/// Every channel of an EXR file, and each layer's compression.
fn layers(path: &Path) -> (Channels, Vec<exr::compression::Compression>) {
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = Vec::new();
    for l in &image.layer_data {
        let layer = l.attributes.layer_name.as_ref().map_or(String::new(), |n| n.to_string());
        for c in &l.channel_data.list {
            let bits = match &c.sample_data {
                FlatSamples::F32(v) => v.iter().map(|f| f.to_bits()).collect(),
                FlatSamples::U32(v) => v.clone(),
                FlatSamples::F16(_) => panic!("f16"),
            };
            out.push((layer.clone(), c.name.to_string(), bits));
        }
    }
    (out, image.layer_data.iter().map(|l| l.encoding.compression).collect())
}

fn batch(dir: &Path, extra: &[&str]) -> std::process::Output {
    let out = illume()
        .current_dir(dir)
        .arg("batch")
        .arg(scene())
        .args(["--width", "96", "--height", "72", "--aov", "depth,normal,position,albedo,mesh", "--json"])
        .args(extra)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    out
}

#[test]
fn compressed_aov_files_decode_to_the_uncompressed_files_samples() {
    use exr::compression::Compression as C;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    batch(d, &["-o", "none.exr", "--exr-compression", "none"]);
    batch(d, &["-o", "default.exr"]);
    let (plain, kinds) = layers(&d.join("none.exr"));
    assert!(kinds.iter().all(|k| *k == C::Uncompressed), "{kinds:?}");
    let names: Vec<String> = plain.iter().map(|(l, c, _)| format!("{l}.{c}")).collect();
    assert_eq!(names.len(), 3 + 1 + 3 + 3 + 3 + 1, "{names:?}");
    for (name, kind) in [("zip", C::ZIP16), ("piz", C::PIZ), ("rle", C::RLE), ("zips", C::ZIP1), ("default", C::ZIP16)] {
        let file = format!("{name}.exr");
        if name != "default" {
            batch(d, &["-o", &file, "--exr-compression", name]);
        }
        let (decoded, kinds) = layers(&d.join(&file));
        assert!(kinds.iter().all(|k| *k == kind), "{name}: {kinds:?}");
        assert_eq!(decoded.len(), plain.len(), "{name}");
        for (a, b) in decoded.iter().zip(&plain) {
            assert!(a == b, "{name}: {}.{} differs from the uncompressed file's", a.0, a.1);
        }
        let (size, stored) =
            (std::fs::metadata(d.join(&file)).unwrap().len(), std::fs::metadata(d.join("none.exr")).unwrap().len());
        assert!(size < stored, "{name}: {size} bytes, uncompressed {stored}");
        if name == "zip" {
            assert!(size * 3 < stored, "{name}: {size} bytes, uncompressed {stored}");
        }
    }
    // The colour image of `illume render` too.
    for (name, kind) in [("none", C::Uncompressed), ("zip", C::ZIP16)] {
        let out = d.join(format!("render-{name}.exr"));
        let run = illume()
            .arg("render")
            .arg(scene())
            .arg("-o")
            .arg(&out)
            .args(["--width", "64", "--height", "48", "--exr-compression", name])
            .output()
            .unwrap();
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        assert!(layers(&out).1 == [kind], "render {name}");
    }
    assert!(layers(&d.join("render-none.exr")).0 == layers(&d.join("render-zip.exr")).0, "render: zip differs from none");
}

/// The depth layer of an AOV file.
fn depth_layer(path: &Path) -> Vec<f32> {
    let (layers, _) = layers(path);
    let (_, _, bits) = layers.into_iter().find(|(l, c, _)| l == "depth" && c == "Z").expect("a depth layer");
    bits.into_iter().map(f32::from_bits).collect()
}

#[test]
fn depth_as_a_16_bit_png_is_the_exr_depth_times_the_scale() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1000: millimetres. 10000 puts the farther surfaces of the scene (about 8 to 11 units away)
    // beyond 65535, to see the clamp.
    for (scale, name) in [(1000.0, "mm"), (10000.0, "clamped")] {
        let out = batch(d, &["-o", &format!("{name}.png"), "--depth-png16", &scale.to_string()]);
        let depth = depth_layer(&d.join(format!("{name}.aov.exr")));
        let png = image::open(d.join(format!("{name}.depth.png"))).unwrap();
        let image::DynamicImage::ImageLuma16(png) = png else { panic!("{name}: not a 16-bit greyscale PNG: {:?}", png.color()) };
        assert_eq!(png.dimensions(), (96, 72));
        let (mut empty, mut clamped) = (0, 0);
        for (i, (&v, &z)) in png.as_raw().iter().zip(&depth).enumerate() {
            let want = if z.is_infinite() {
                empty += 1;
                0
            } else if f64::from(z) * scale >= 65535.0 {
                clamped += 1;
                65535
            } else {
                (f64::from(z) * scale).round() as u16
            };
            assert_eq!(v, want, "{name}: pixel {i}: depth {z}");
        }
        assert!(empty > 0 && empty < depth.len(), "{name}: {empty} empty pixels");
        assert_eq!(clamped > 0, name == "clamped", "{name}: {clamped} clamped");
        let line: serde_json::Value = String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .find(|v: &serde_json::Value| v.get("index").is_some())
            .unwrap();
        assert_eq!(line["depth_png16_scale"], scale, "{line}");
    }
}

#[test]
fn depth_as_npy_is_the_exr_depth_layer_and_a_resumed_run_keeps_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    batch(d, &["-o", "a.exr", "--depth-npy"]);
    let npy = std::fs::read(d.join("a.depth.npy")).unwrap();
    // NumPy's format 1.0, parsed here: magic, version, header length, the dict, the samples.
    assert_eq!(&npy[..8], b"\x93NUMPY\x01\x00");
    let len = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "the data is aligned as NumPy aligns it");
    let header = std::str::from_utf8(&npy[10..10 + len]).unwrap();
    assert_eq!(header.trim_end(), "{'descr': '<f4', 'fortran_order': False, 'shape': (72, 96), }");
    let values: Vec<f32> = npy[10 + len..].chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
    let depth = depth_layer(&d.join("a.exr"));
    assert!(values.iter().map(|v| v.to_bits()).eq(depth.iter().map(|v| v.to_bits())), "the .npy differs from the EXR depth");
    // NumPy itself, where it is installed.
    if Command::new("python3").args(["-c", "import numpy"]).status().is_ok_and(|s| s.success()) {
        let script = "import numpy, sys; a = numpy.load(sys.argv[1]); print(a.dtype, a.shape, repr(float(a[36, 48])))";
        let out = Command::new("python3").args(["-c", script]).arg(d.join("a.depth.npy")).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let expected = format!("float32 (72, 96) {:?}", f64::from(depth[36 * 96 + 48]));
        assert_eq!(text.trim(), expected, "{}", String::from_utf8_lossy(&out.stderr));
    }
    // Resumed: every file complete, the image is skipped.
    let again = batch(d, &["-o", "a.exr", "--depth-npy", "--skip-existing"]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("\"skipped\":1"), "{}", String::from_utf8_lossy(&again.stdout));
    // A truncated .npy is not complete: the image renders again.
    std::fs::write(d.join("a.depth.npy"), &npy[..npy.len() - 4]).unwrap();
    let again = batch(d, &["-o", "a.exr", "--depth-npy", "--skip-existing"]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("\"ok\":1"), "{}", String::from_utf8_lossy(&again.stdout));
    assert_eq!(std::fs::read(d.join("a.depth.npy")).unwrap(), npy);
}

#[test]
fn an_unknown_compression_is_a_one_line_usage_error_listing_the_choices() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for command in ["render", "batch"] {
        let out = illume()
            .current_dir(d)
            .arg(command)
            .arg(scene())
            .args(["-o", "x.exr", "--exr-compression", "lzma"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{command}: {stderr}");
        assert!(stderr.contains("'lzma'") && stderr.contains("none, rle, zips, zip, piz"), "{command}: {stderr}");
    }
    let jobs = d.join("jobs.jsonl");
    std::fs::write(&jobs, serde_json::json!({"scene": scene(), "output": "x.exr", "exr-compression": "lzma"}).to_string())
        .unwrap();
    let out = illume().current_dir(d).arg("batch").arg(&jobs).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("line 1: `exr-compression` 'lzma' is not one of none, rle, zips, zip, piz"), "{stderr}");
    assert!(std::fs::read_dir(d).unwrap().count() == 1, "something was written");
}
