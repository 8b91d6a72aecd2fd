//! EXR compression of AOV files: every choice decodes to the very samples it was given, bit for bit
//! (read back with the exr crate, every layer and channel), and says in its header which it is;
//! the same layers give the same bytes every time; compressed files are still found complete and
//! of their size by a resumed batch.

mod common;

use exr::prelude::{FlatSamples, ReadChannels, ReadLayers};
use glam::DVec3;
use illume::aov::{self, Aov, Layer, Samples};
use illume::camera::{look_at, View};
use illume::options::Named;
use illume::output::ExrCompression;
use illume::scene::builtin::{material, uv_sphere};
use illume::scene::SceneBuilder;
use illume::{FrameTargets, GpuScene, RenderOptions};

const W: u32 = 96;
const H: u32 = 72;

/// Every AOV of a sphere on a ground, and the lit image: the kind of content a dataset's files hold
/// (flat background, smooth surfaces, ids).
fn frame() -> (Vec<[f32; 4]>, Vec<Layer>) {
    let ctx = common::gpu::context();
    let mut builder = SceneBuilder::new();
    let ground = builder.material(material(0.1, DVec3::new(0.2, 0.6, 0.2), 0.0, 1.0));
    let ball = builder.material(material(0.1, DVec3::new(0.9, 0.1, 0.1), 0.5, 40.0));
    builder.quad(DVec3::new(-4.0, 0.0, 4.0), DVec3::new(8.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -8.0), ground);
    uv_sphere(&mut builder, DVec3::new(0.0, 1.0, 0.0), 1.0, 24, ball);
    builder.light(illume::scene::builtin::directional_light(DVec3::new(-0.3, -1.0, -0.5), 2.0));
    let scene = builder.build().unwrap();
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let view = View::new(&look_at(DVec3::new(0.5, 2.5, 5.0), DVec3::new(0.0, 0.7, 0.0), DVec3::Y, 0.8, 0.1), W, H);
    let options = aov::frame_options(&RenderOptions::default(), Aov::ALL);
    let targets = FrameTargets::new(&ctx, W, H, options.layout).unwrap().with_mesh_ids(&ctx).unwrap();
    let out = ctx.render_into(&scene, &gpu, &view, &options, &targets).unwrap();
    common::gpu::assert_clean(&ctx, "AOV frame");
    let layers = aov::layers(Aov::ALL, out.gbuffer.as_ref().unwrap(), &view, &scene).unwrap();
    (out.pixels, layers)
}

/// A decoded file: per layer (part) its name, its compression and its channels as (name, sample
/// bit patterns).
type Decoded = Vec<(String, exr::compression::Compression, Channels)>;

/// A layer's channels: (name, sample bit patterns).
type Channels = Vec<(String, Vec<u32>)>;

fn decode(bytes: &[u8]) -> Decoded {
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .unwrap();
    image
        .layer_data
        .iter()
        .map(|l| {
            let channels = l
                .channel_data
                .list
                .iter()
                .map(|c| {
                    let bits = match &c.sample_data {
                        FlatSamples::F32(v) => v.iter().map(|f| f.to_bits()).collect(),
                        FlatSamples::U32(v) => v.clone(),
                        FlatSamples::F16(_) => panic!("f16 samples"),
                    };
                    (c.name.to_string(), bits)
                })
                .collect();
            (l.attributes.layer_name.as_ref().map_or(String::new(), |n| n.to_string()), l.encoding.compression, channels)
        })
        .collect()
}

/// The layers as given, in the decoded form (channels sorted by name, as EXR stores them).
fn given(pixels: &[[f32; 4]], layers: &[Layer]) -> Vec<(String, Channels)> {
    let mut beauty: Channels = ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(c, n)| (n.to_string(), pixels.iter().map(|p| p[c].to_bits()).collect()))
        .collect();
    beauty.sort();
    let mut out = vec![("beauty".to_string(), beauty)];
    for l in layers {
        let mut channels: Channels = l
            .channels
            .iter()
            .map(|(n, s)| {
                let bits = match s {
                    Samples::F32(v) => v.iter().map(|f| f.to_bits()).collect(),
                    Samples::U32(v) => v.clone(),
                };
                (n.to_string(), bits)
            })
            .collect();
        channels.sort();
        out.push((l.name.to_string(), channels));
    }
    out
}

#[test]
fn every_compression_decodes_to_the_samples_given_bit_for_bit() {
    use exr::compression::Compression as C;
    let (pixels, layers) = frame();
    let refs: Vec<&Layer> = layers.iter().collect();
    let expected = given(&pixels, &layers);
    let mut sizes = Vec::new();
    for &compression in ExrCompression::ALL {
        let bytes = aov::encode_exr(W, H, Some(&pixels), &refs, compression).unwrap();
        let decoded = decode(&bytes);
        let header = match compression {
            ExrCompression::None => C::Uncompressed,
            ExrCompression::Rle => C::RLE,
            ExrCompression::Zips => C::ZIP1,
            ExrCompression::Zip => C::ZIP16,
            ExrCompression::Piz => C::PIZ,
        };
        assert_eq!(decoded.len(), expected.len(), "{}: layers", compression.name());
        for ((name, c, channels), (want_name, want)) in decoded.iter().zip(&expected) {
            assert_eq!(name, want_name, "{}", compression.name());
            assert_eq!(*c, header, "{}: layer {name} says it is {c:?}", compression.name());
            for ((n, bits), (wn, wbits)) in channels.iter().zip(want) {
                assert_eq!(n, wn, "{}: {name}", compression.name());
                let differ = bits.iter().zip(wbits).filter(|(a, b)| a != b).count();
                assert!(bits.len() == wbits.len() && differ == 0, "{}: {name}.{n}: {differ} samples differ", compression.name());
            }
        }
        sizes.push((compression, bytes.len()));
    }
    // What the samples take stored as they are: a file without compression holds that, its headers
    // and per scan line of each part an offset and a chunk header (20 bytes); ZIP and PIZ hold less.
    let samples: usize = expected.iter().map(|(_, c)| c.len()).sum::<usize>() * (W * H) as usize * 4;
    let framing = expected.len() * H as usize * 20;
    let size = |c| sizes.iter().find(|(k, _)| *k == c).unwrap().1;
    let none = size(ExrCompression::None);
    assert!(none >= samples + framing && none < samples + framing + 8192, "{samples} + {framing}: {sizes:?}");
    for c in [ExrCompression::Zip, ExrCompression::Zips, ExrCompression::Piz] {
        assert!(size(c) < samples / 2, "{}: {} bytes of {samples}: {sizes:?}", c.name(), size(c));
    }
}

#[test]
fn every_compression_writes_the_same_bytes_every_time() {
    // Blocks compressed in parallel are written in the order of their lines, not as they finish: a
    // dataset's files can be compared by hash across runs.
    let (pixels, layers) = frame();
    let refs: Vec<&Layer> = layers.iter().collect();
    for &compression in ExrCompression::ALL {
        let first = aov::encode_exr(W, H, Some(&pixels), &refs, compression).unwrap();
        for _ in 0..32 {
            let again = aov::encode_exr(W, H, Some(&pixels), &refs, compression).unwrap();
            assert!(again == first, "{}: two encodings of the same layers differ", compression.name());
        }
    }
}

#[test]
fn compressed_files_are_complete_and_of_their_size() {
    let (pixels, layers) = frame();
    let refs: Vec<&Layer> = layers.iter().collect();
    let dir = tempfile::tempdir().unwrap();
    for &compression in ExrCompression::ALL {
        let path = dir.path().join(format!("{}.exr", compression.name()));
        std::fs::write(&path, aov::encode_exr(W, H, Some(&pixels), &refs, compression).unwrap()).unwrap();
        assert!(illume::output::is_complete_of_size(&path, W, H), "{}", compression.name());
        assert!(!illume::output::is_complete_of_size(&path, W, H + 1), "{}", compression.name());
    }
}

#[test]
fn an_uncompressed_file_fits_the_buffer_reserved_for_it() {
    // The largest file there is, tall (a chunk per scan line per part): if its bytes outgrow the
    // buffer reserved for them, the buffer doubles, and the memory `aov::host_bytes` counts on with it.
    let (w, h) = (8u32, 4096u32);
    let n = (w * h) as usize;
    let ramp = |k: usize| Samples::F32((0..n).map(|i| (i * k) as f32 * 0.25).collect());
    let layers: Vec<Layer> = Aov::ALL
        .iter()
        .enumerate()
        .map(|(k, a)| Layer { name: a.name(), channels: vec![("X", ramp(k)), ("Y", ramp(k + 1)), ("Z", ramp(k + 2))] })
        .collect();
    let refs: Vec<&Layer> = layers.iter().collect();
    let pixels = vec![[0.5f32, 0.25, 0.125, 1.0]; n];
    let bytes = aov::encode_exr(w, h, Some(&pixels), &refs, ExrCompression::None).unwrap();
    assert!(bytes.capacity() < bytes.len() + bytes.len() / 4, "{} bytes in a buffer of {}", bytes.len(), bytes.capacity());
}
