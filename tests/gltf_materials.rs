//! What the loader reads from a real material: factors, alpha modes, emission, textures (decoded,
//! deduplicated by colour space, with their samplers and KHR_texture_transform), and the per-vertex
//! inputs they need (TEXCOORD_0/1, COLOR_0, TANGENT, MikkTSpace tangents). Each on a small file
//! written here; load only, no Vulkan.

#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use glam::{DMat3, DVec2, DVec3, DVec4, Vec3};
use gltf_writer::{encode, png, Container, GltfWriter, U16, U8};
use illume::scene::surface::{ColorSpace, Filter, Sampler, Wrap};
use illume::scene::{self, AlphaMode, ImagePolicy, LoadOptions, Scene};
use serde_json::{json, Value};

/// A unit square in the z = 0 plane facing +z: positions, normals, uv (x, 1 − y: v down, as glTF's).
const QUAD: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
const QUAD_UV: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
const QUAD_INDICES: [u32; 6] = [0, 1, 2, 0, 2, 3];

/// A 2 × 2 RGBA PNG: red, green / blue, white (rows from the top).
fn png_2x2() -> Vec<u8> {
    png(2, 2, &[255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128])
}

/// A quad primitive (POSITION, NORMAL, TEXCOORD_0, indices) with material `material`.
fn quad(w: &mut GltfWriter, material: Option<usize>) -> Value {
    let mut p = w.primitive(&QUAD, Some(&[[0.0, 0.0, 1.0]; 4]), Some(&QUAD_INDICES));
    p["attributes"]["TEXCOORD_0"] = json!(w.floats(&QUAD_UV));
    if let Some(m) = material {
        p["material"] = json!(m);
    }
    p
}

/// A file with one node drawing `primitives`.
fn scene_of(w: &mut GltfWriter, primitives: Vec<Value>) {
    let mesh = w.mesh(primitives);
    w.root(json!({"mesh": mesh}));
}

fn load_with(w: &GltfWriter, options: &LoadOptions) -> Result<Scene, String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "scene", Container::Glb);
    scene::load_with(&path, options).map_err(|e| e.to_string())
}

fn load(w: &GltfWriter) -> Scene {
    load_with(w, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn strict() -> LoadOptions {
    LoadOptions { images: ImagePolicy::Strict, ..LoadOptions::default() }
}

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance
}

#[test]
fn factors_alpha_modes_and_emission_are_read() {
    let mut w = GltfWriter::new();
    let opaque = w.material(json!({"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 0.125, 0.75]},
        "emissiveFactor": [1.0, 0.5, 0.0],
        "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}}));
    let mask = w.material(json!({"alphaMode": "MASK", "extras": {"ka": [0.1, 0.1, 0.1]}}));
    let cut = w.material(json!({"alphaMode": "MASK", "alphaCutoff": 0.25, "emissiveFactor": [0.5, 0.5, 0.5]}));
    let glass = w.material(json!({"name": "glass", "alphaMode": "BLEND"}));
    w.uses_extension("KHR_materials_emissive_strength");
    let prims = [opaque, mask, cut, glass].map(|m| quad(&mut w, Some(m)));
    scene_of(&mut w, prims.to_vec());
    let s = load(&w);
    let m = &s.materials;
    assert_eq!(m[0].inputs.base_color_factor, DVec4::new(0.5, 0.25, 0.125, 0.75));
    assert_eq!(m[0].emissive, DVec3::new(4.0, 2.0, 0.0), "emissiveFactor × emissiveStrength");
    assert_eq!(m[2].emissive, DVec3::splat(0.5), "no strength: 1");
    assert_eq!(m[1].emissive, DVec3::ZERO);
    assert_eq!(m[0].inputs.alpha_mode, AlphaMode::Opaque);
    assert_eq!(m[1].inputs.alpha_mode, AlphaMode::Mask { cutoff: 0.5 }, "the default cutoff");
    assert_eq!(m[2].inputs.alpha_mode, AlphaMode::Mask { cutoff: 0.25 });
    assert_eq!(m[3].inputs.alpha_mode, AlphaMode::Blend);
    assert!(m[0].inputs.ka_follows_kd && !m[1].inputs.ka_follows_kd, "ka extra given for material 1 only");
    // BLEND is drawn (blended), so it is not a warning.
    assert!(s.warnings.iter().all(|l| !l.contains("BLEND")), "{:?}", s.warnings);
    // MASK needs the per-vertex inputs (the alpha test), so the scene has them.
    assert_eq!(s.surface.len(), s.vertices.len());
    // Bad values are one-line errors naming the material.
    for (material, what) in [
        (
            json!({"emissiveFactor": [1, 1, 1], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": -1}}}),
            "emissiveStrength",
        ),
        (json!({"alphaMode": "MASK", "alphaCutoff": -0.5}), "alphaCutoff"),
    ] {
        let mut w = GltfWriter::new();
        let m = w.material(material);
        let p = quad(&mut w, Some(m));
        scene_of(&mut w, vec![p]);
        let err = load_with(&w, &LoadOptions::default()).unwrap_err();
        assert!(err.contains("material 0") && err.contains(what) && !err.contains('\n'), "{err}");
    }
}

#[test]
fn a_scene_of_factors_alone_has_no_surface_inputs() {
    let mut w = GltfWriter::new();
    let m = w.material(json!({"pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}, "emissiveFactor": [1, 1, 1]}));
    let p = quad(&mut w, Some(m));
    scene_of(&mut w, vec![p]);
    // A MASK material and a textured one that no primitive uses change nothing.
    let image = w.image_in_view(&png_2x2(), "image/png");
    let t = w.texture(image, None);
    w.material(json!({"alphaMode": "MASK", "pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}));
    let s = load(&w);
    assert!(s.surface.is_empty() && s.textures.is_empty() && !s.has_surface_inputs());
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

#[test]
fn textures_decode_with_their_colour_space_sampler_and_transform() {
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png_2x2(), "image/png");
    let t = w.texture(image, Some(json!({"wrapS": 33071, "wrapT": 33648, "magFilter": 9728, "minFilter": 9985})));
    let transform = json!({"offset": [0.5, 0.25], "rotation": 0.5, "scale": [2.0, 3.0], "texCoord": 1});
    let m = w.material(json!({
        "pbrMetallicRoughness": {"baseColorTexture": {"index": t, "extensions": {"KHR_texture_transform": transform}}},
        "emissiveTexture": {"index": t},
        "normalTexture": {"index": t, "scale": 0.5, "texCoord": 1}}));
    w.uses_extension("KHR_texture_transform");
    let p = quad(&mut w, Some(m));
    scene_of(&mut w, vec![p]);
    let s = load(&w);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // One texture read as sRGB (base colour, emissive) and as linear (normal map): two entries.
    assert_eq!(s.textures.len(), 2, "{:?}", s.textures.iter().map(|t| (&t.name, t.color_space)).collect::<Vec<_>>());
    let inputs = &s.materials[0].inputs;
    let (base, emissive, (normal, scale)) = (inputs.base_color.unwrap(), inputs.emissive.unwrap(), inputs.normal.unwrap());
    assert_eq!(base.texture, emissive.texture, "same texture, same colour space: one entry");
    assert_ne!(base.texture, normal.texture);
    let (srgb, linear) = (&s.textures[base.texture as usize], &s.textures[normal.texture as usize]);
    assert_eq!((srgb.color_space, linear.color_space), (ColorSpace::Srgb, ColorSpace::Linear));
    assert_eq!(scale, 0.5);
    for t in [srgb, linear] {
        assert_eq!((t.width, t.height), (2, 2));
        assert_eq!(t.name, "texture 0");
        // Rows from the top, RGBA8, as the PNG holds them.
        assert_eq!(t.pixels, [255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128]);
        let expected = Sampler {
            wrap_s: Wrap::ClampToEdge,
            wrap_t: Wrap::MirroredRepeat,
            mag: Filter::Nearest,
            min: Filter::Linear,
            mipmap: Some(Filter::Nearest),
        };
        assert_eq!(t.sampler, expected, "LINEAR_MIPMAP_NEAREST");
    }
    // texCoord: the transform's override for the base colour, the slot's own for the normal map.
    assert_eq!((base.tex_coord, emissive.tex_coord, normal.tex_coord), (1, 0, 1));
    assert_eq!(emissive.transform, DMat3::IDENTITY);
    // uv' = T·R·S·uv by hand: (1, 0) → (2, 0) → (2 cos 0.5, −2 sin 0.5) → + (0.5, 0.25).
    let p = base.transformed(DVec2::X);
    assert!(close(p.x, 0.5 + 2.0 * 0.5f64.cos(), 1e-6) && close(p.y, 0.25 - 2.0 * 0.5f64.sin(), 1e-6), "{p}");
    let p = base.transformed(DVec2::Y);
    assert!(close(p.x, 0.5 + 3.0 * 0.5f64.sin(), 1e-6) && close(p.y, 0.25 + 3.0 * 0.5f64.cos(), 1e-6), "{p}");
}

#[test]
fn samplers_map_to_filters_and_wraps() {
    let d = Sampler::default();
    let cases = [
        (None, d),
        (Some(json!({})), d),
        (Some(json!({"magFilter": 9728})), Sampler { mag: Filter::Nearest, ..d }),
        (Some(json!({"minFilter": 9728})), Sampler { min: Filter::Nearest, mipmap: None, ..d }),
        (Some(json!({"minFilter": 9729})), Sampler { min: Filter::Linear, mipmap: None, ..d }),
        (Some(json!({"minFilter": 9984})), Sampler { min: Filter::Nearest, mipmap: Some(Filter::Nearest), ..d }),
        (Some(json!({"minFilter": 9986})), Sampler { min: Filter::Nearest, mipmap: Some(Filter::Linear), ..d }),
        (Some(json!({"minFilter": 9987, "wrapS": 10497, "wrapT": 33071})), Sampler { wrap_t: Wrap::ClampToEdge, ..d }),
    ];
    for (sampler, expected) in cases {
        let mut w = GltfWriter::new();
        let image = w.image_data_uri(&png_2x2(), "image/png");
        let t = w.texture(image, sampler.clone());
        let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}));
        let p = quad(&mut w, Some(m));
        scene_of(&mut w, vec![p]);
        assert_eq!(load(&w).textures[0].sampler, expected, "{sampler:?}");
    }
    assert_eq!((d.mag, d.min, d.mipmap), (Filter::Linear, Filter::Linear, Some(Filter::Linear)), "trilinear by default");
}

#[test]
fn each_image_colour_space_and_sampler_is_one_texture() {
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png_2x2(), "image/png");
    let a = w.texture(image, None);
    let b = w.texture(image, None);
    let m0 = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": a}}}));
    let m1 = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": a}}, "normalTexture": {"index": a}}));
    let m2 = w.material(json!({"emissiveTexture": {"index": b}}));
    let prims = [m0, m1, m2].map(|m| quad(&mut w, Some(m)));
    scene_of(&mut w, prims.to_vec());
    let s = load(&w);
    let spaces: Vec<(&str, ColorSpace)> = s.textures.iter().map(|t| (t.name.as_str(), t.color_space)).collect();
    // Texture 1 reads the image as texture 0 does (sRGB, the same sampler): it is texture 0's.
    assert_eq!(spaces, [("texture 0", ColorSpace::Srgb), ("texture 0", ColorSpace::Linear)]);
    let base = |m: usize| s.materials[m].inputs.base_color.map(|r| r.texture);
    assert_eq!((base(0), base(1)), (Some(0), Some(0)));
    assert_eq!(s.materials[1].inputs.normal.map(|(r, _)| r.texture), Some(1));
    assert_eq!(s.materials[2].inputs.emissive.map(|r| r.texture), Some(0));
}

#[test]
fn textures_beyond_what_a_scene_binds_keep_their_factors_with_one_warning() {
    let mut w = GltfWriter::new();
    // 17 materials, each with its own glTF texture of its own image: one too many, and one more.
    let materials: Vec<usize> = (0..17)
        .map(|i| {
            let image = w.image_in_view(&png(1, 1, &[i as u8, 0, 0, 255]), "image/png");
            let t = w.texture(image, None);
            w.material(json!({"name": format!("m{i}"), "pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}))
        })
        .collect();
    let prims: Vec<Value> = materials.iter().map(|&m| quad(&mut w, Some(m))).collect();
    scene_of(&mut w, prims);
    let s = load(&w);
    assert_eq!(s.textures.len(), illume::scene::MAX_SCENE_TEXTURES);
    let bound: Vec<bool> = s.materials.iter().take(17).map(|m| m.inputs.base_color.is_some()).collect();
    assert_eq!(bound, [[true; 15].as_slice(), &[false; 2]].concat());
    let over: Vec<&String> = s.warnings.iter().filter(|l| l.contains("not bound")).collect();
    assert_eq!(
        over,
        ["texture 15 (baseColorTexture of material 15 'm15') and 1 more: not bound (a scene binds at most 15 textures): the materials' factors are used"]
    );
    let e = load_with(&w, &strict()).expect_err("--strict refuses an unbound texture");
    assert!(e.contains("material 15 'm15'") && e.contains("--strict"), "{e}");
}

#[test]
fn grey_16_bit_and_jpeg_images_become_rgba8() {
    let grey = encode(
        image::DynamicImage::ImageLuma8(image::GrayImage::from_raw(2, 1, vec![10, 200]).unwrap()),
        image::ImageFormat::Png,
    );
    let grey_alpha = encode(
        image::DynamicImage::ImageLumaA8(image::GrayAlphaImage::from_raw(1, 1, vec![7, 99]).unwrap()),
        image::ImageFormat::Png,
    );
    let rgb16 = image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(1, 1, vec![65535u16, 0, 32896]).unwrap();
    let rgb16 = encode(image::DynamicImage::ImageRgb16(rgb16), image::ImageFormat::Png);
    // A flat colour survives JPEG's compression to within a few levels.
    let jpeg = encode(
        image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(16, 8, image::Rgb([200, 100, 50]))),
        image::ImageFormat::Jpeg,
    );
    assert!(jpeg.starts_with(&[0xFF, 0xD8]), "a JPEG");
    let mut w = GltfWriter::new();
    let images = [
        w.image_in_view(&grey, "image/png"),
        w.image_in_view(&grey_alpha, "image/png"),
        w.image_data_uri(&rgb16, "image/png"),
        w.image_in_view(&jpeg, "image/jpeg"),
    ];
    let materials = images.map(|i| {
        let t = w.texture(i, None);
        w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}))
    });
    let prims = materials.map(|m| quad(&mut w, Some(m)));
    scene_of(&mut w, prims.to_vec());
    let s = load(&w);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.textures[0].pixels, [10, 10, 10, 255, 200, 200, 200, 255], "grey: replicated, opaque");
    assert_eq!(s.textures[1].pixels, [7, 7, 7, 99], "grey + alpha");
    assert_eq!(s.textures[2].pixels, [255, 0, 128, 255], "16-bit: converted to 8 bits");
    let j = &s.textures[3];
    assert_eq!((j.width, j.height, j.pixels.len()), (16, 8, 16 * 8 * 4));
    for px in j.pixels.chunks_exact(4) {
        let d = px.iter().zip([200, 100, 50, 255]).map(|(&a, b): (&u8, i32)| (i32::from(a) - b).abs()).max().unwrap();
        assert!(d <= 4, "{px:?}");
    }
}

#[test]
fn an_external_png_is_read_under_the_path_policy() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("wood.png"), png_2x2()).unwrap();
    let mut w = GltfWriter::new();
    let image = w.push("images", json!({"uri": "wood.png"}));
    let t = w.texture(image, None);
    let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}));
    let p = quad(&mut w, Some(m));
    scene_of(&mut w, vec![p]);
    let path = w.write(dir.path(), "scene", Container::Embedded);
    let s = scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((s.textures.len(), s.textures[0].width), (1, 2));
    // Outside the scene's folder: refused by the path policy, so a warning and the factors.
    w.json["images"][0]["uri"] = json!("../wood.png");
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let path = w.write(&sub, "scene", Container::Embedded);
    let s = scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.textures.is_empty() && s.materials[0].inputs.base_color.is_none());
    assert!(s.warnings.iter().any(|l| l.contains("texture 0") && l.contains("factors are used")), "{:?}", s.warnings);
}

/// Adds a texture to a file and returns its index.
type AddTexture = fn(&mut GltfWriter) -> usize;

#[test]
fn unusable_images_warn_and_use_the_factors_or_with_strict_are_errors() {
    // (what the texture is, a word the warning must contain)
    let cases: [(AddTexture, &str); 4] = [
        (
            |w| {
                w.uses_extension("KHR_texture_basisu");
                let image = w.push("images", json!({"uri": "t.ktx2"}));
                w.push("textures", json!({"extensions": {"KHR_texture_basisu": {"source": image}}}))
            },
            "KTX2",
        ),
        (
            |w| {
                let image = w.push("images", json!({"uri": "absent.png"}));
                w.texture(image, None)
            },
            "absent.png",
        ),
        (
            |w| {
                let image = w.image_in_view(b"RIFF\x10\x00\x00\x00WEBPVP8 ", "image/webp");
                w.texture(image, None)
            },
            "WEBP",
        ),
        (
            |w| {
                let mut bytes = png_2x2();
                bytes.truncate(bytes.len() / 2);
                let image = w.image_in_view(&bytes, "image/png");
                w.texture(image, None)
            },
            "cannot decode",
        ),
    ];
    for (texture, why) in cases {
        let mut w = GltfWriter::new();
        let t = texture(&mut w);
        let m = w.material(json!({"name": "M", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1, 1], "baseColorTexture": {"index": t}}}));
        let p = quad(&mut w, Some(m));
        scene_of(&mut w, vec![p]);
        let s = load(&w);
        let named: Vec<&String> =
            s.warnings.iter().filter(|l| l.contains("texture 0 (baseColorTexture of material 0 'M')")).collect();
        assert_eq!(named.len(), 1, "{why}: {:?}", s.warnings);
        assert!(named[0].contains(why) && named[0].ends_with("the material's factors are used"), "{why}: {}", named[0]);
        assert!(!s.warnings.iter().any(|l| l.contains("not applied")), "{:?}", s.warnings);
        assert!(s.materials[0].inputs.base_color.is_none() && s.textures.is_empty(), "{why}");
        assert_eq!(s.materials[0].kd.to_array(), [0.5, 0.25, 1.0], "{why}: the factors");
        assert!(s.surface.is_empty(), "{why}: nothing else needs surface inputs");
        let err = load_with(&w, &strict()).unwrap_err();
        assert!(
            err.contains("texture 0 (baseColorTexture of material 0 'M')") && err.contains(why) && err.contains("--strict"),
            "{err}"
        );
        assert!(!err.contains('\n'), "{err}");
    }
}

#[test]
fn a_texture_coordinate_set_above_1_is_not_used() {
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png_2x2(), "image/png");
    let t = w.texture(image, None);
    let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t, "texCoord": 2}}}));
    let p = quad(&mut w, Some(m));
    scene_of(&mut w, vec![p]);
    let s = load(&w);
    assert!(s.materials[0].inputs.base_color.is_none());
    assert!(s.warnings.iter().any(|l| l.contains("texture 0") && l.contains("texCoord 2")), "{:?}", s.warnings);
}

#[test]
fn texture_coordinates_and_colours_are_normalised() {
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png_2x2(), "image/png");
    let t = w.texture(image, None);
    let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}));
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut p = w.primitive(&tri, Some(&[[0.0, 0.0, 1.0]; 3]), None);
    p["attributes"]["TEXCOORD_0"] = json!(w.accessor(&[0, 255, 51, 0, 255, 102], U8, "VEC2", 3, true));
    let uv1: Vec<u8> = [0u16, 65535, 13107, 0, 65535, 65535].iter().flat_map(|x| x.to_le_bytes()).collect();
    p["attributes"]["TEXCOORD_1"] = json!(w.accessor(&uv1, U16, "VEC2", 3, true));
    let rgb: Vec<u8> = [255u8, 0, 51, 0, 255, 0, 0, 0, 255, 0, 0, 0].to_vec(); // 3 elements, padded to 4 bytes each
    let view = w.view(&rgb, Some(4));
    p["attributes"]["COLOR_0"] = json!(
        w.push("accessors", json!({"bufferView": view, "componentType": U8, "normalized": true, "count": 3, "type": "VEC3"}))
    );
    p["material"] = json!(m);
    // A second primitive with COLOR_0 as u16 RGBA and no texture coordinates: defaults.
    let mut q = w.primitive(&tri, Some(&[[0.0, 0.0, 1.0]; 3]), None);
    let rgba: Vec<u8> =
        [65535u16, 0, 0, 32768, 0, 65535, 0, 65535, 0, 0, 65535, 0].iter().flat_map(|x| x.to_le_bytes()).collect();
    q["attributes"]["COLOR_0"] = json!(w.accessor(&rgba, U16, "VEC4", 3, true));
    // A third without either: defaults (uv 0, colour 1, tangent 0).
    let r = w.primitive(&tri, Some(&[[0.0, 0.0, 1.0]; 3]), None);
    scene_of(&mut w, vec![p, q, r]);
    let s = load(&w);
    assert_eq!(s.surface.len(), 9);
    let uv0: Vec<[f32; 2]> = s.surface[..3].iter().map(|v| v.uv[0]).collect();
    assert_eq!(uv0, [[0.0, 1.0], [0.2, 0.0], [1.0, 0.4]]);
    let uv1: Vec<[f32; 2]> = s.surface[..3].iter().map(|v| v.uv[1]).collect();
    assert_eq!(uv1, [[0.0, 1.0], [0.2, 0.0], [1.0, 1.0]]);
    assert_eq!(s.surface[0].color, [1.0, 0.0, 0.2, 1.0], "VEC3: alpha 1");
    assert_eq!(s.surface[3].color, [1.0, 0.0, 0.0, 32768.0 / 65535.0]);
    assert_eq!(s.surface[4].uv, [[0.0; 2]; 2], "no TEXCOORD: 0");
    assert_eq!(s.surface[6], illume::scene::SurfaceVertex::default());
}

#[test]
fn vertex_colours_alone_fill_the_surface_inputs() {
    let mut w = GltfWriter::new();
    let mut p = w.primitive(&QUAD[..3], None, None);
    p["attributes"]["COLOR_0"] = json!(w.floats(&[[1.0f32, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.5]]));
    let plain = w.primitive(&QUAD[..3], None, None);
    scene_of(&mut w, vec![p, plain]);
    let s = load(&w);
    // No NORMAL: a vertex per corner (face normals), the colours follow the corners.
    assert_eq!((s.vertices.len(), s.surface.len()), (6, 6));
    let colors: Vec<[f32; 4]> = s.surface.iter().map(|v| v.color).collect();
    assert_eq!(colors[..3], [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.5]]);
    assert_eq!(colors[3..], [[1.0; 4]; 3]);
}

#[test]
fn tangents_are_transformed_to_world_space_and_flip_under_mirroring() {
    for (node, tangent_world, w_sign) in [
        // Rotated 90° about z: +x → +y.
        (json!({"rotation": [0.0, 0.0, std::f32::consts::FRAC_1_SQRT_2, std::f32::consts::FRAC_1_SQRT_2]}), Vec3::Y, 1.0),
        // Non-uniform scale: still unit length.
        (json!({"scale": [3.0, 1.0, 1.0]}), Vec3::X, 1.0),
        // Mirrored in x: the tangent points along −x and the bitangent sign flips.
        (json!({"scale": [-1.0, 1.0, 1.0]}), Vec3::NEG_X, -1.0),
    ] {
        let mut w = GltfWriter::new();
        let image = w.image_in_view(&png_2x2(), "image/png");
        let t = w.texture(image, None);
        let m = w.material(json!({"normalTexture": {"index": t}}));
        let mut p = quad(&mut w, Some(m));
        p["attributes"]["TANGENT"] = json!(w.floats(&[[1.0f32, 0.0, 0.0, 1.0]; 4]));
        let mesh = w.mesh(vec![p]);
        let mut n = node.clone();
        n["mesh"] = json!(mesh);
        w.root(n);
        let s = load(&w);
        assert_eq!(s.surface.len(), 4, "the file's tangents: no split");
        for v in &s.surface {
            let t = Vec3::from_slice(&v.tangent[..3]);
            assert!((t - tangent_world).length() < 1e-6, "{node}: {:?}", v.tangent);
            assert_eq!(v.tangent[3], w_sign, "{node}");
        }
    }
}

#[test]
fn mikktspace_tangents_for_a_normal_mapped_plane_without_tangent() {
    // Indexed with normals, and without NORMAL (face normals, a vertex per corner).
    for with_normals in [true, false] {
        let mut w = GltfWriter::new();
        let image = w.image_in_view(&png_2x2(), "image/png");
        let t = w.texture(image, None);
        let m = w.material(json!({"normalTexture": {"index": t}}));
        let mut p = quad(&mut w, Some(m));
        if !with_normals {
            p["attributes"].as_object_mut().unwrap().remove("NORMAL");
        }
        // Rotated so that the plane is not axis aligned in every component: 30° about y.
        let (s30, c30) = (15f32.to_radians().sin(), 15f32.to_radians().cos());
        let mesh = w.mesh(vec![p]);
        w.root(json!({"mesh": mesh, "rotation": [0.0, s30, 0.0, c30]}));
        let s = load(&w);
        assert_eq!(s.surface.len(), s.vertices.len());
        assert_eq!(s.vertices.len(), if with_normals { 4 } else { 6 });
        // The plane's u axis (+x) rotated 30° about y.
        let expected = Vec3::new(30f32.to_radians().cos(), 0.0, -(30f32.to_radians().sin()));
        for (v, sv) in s.vertices.iter().zip(&s.surface) {
            let n = Vec3::from(v.normal);
            let t = Vec3::from_slice(&sv.tangent[..3]);
            assert!((t.length() - 1.0).abs() < 1e-5, "{with_normals}: unit {t}");
            assert!(t.dot(n).abs() < 1e-5, "{with_normals}: orthogonal to N: {t} · {n}");
            assert!((t - expected).length() < 1e-4, "{with_normals}: {t} vs {expected}");
            // v runs along −y, cross(N, T) along +y: sign −1 (B = cross(N, T)·w).
            assert_eq!(sv.tangent[3], -1.0, "{with_normals}");
        }
    }
}

#[test]
fn inspect_says_which_inputs_each_material_uses_and_what_each_texture_decoded_to() {
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png_2x2(), "image/png");
    let t = w.texture(image, Some(json!({"magFilter": 9728, "wrapS": 33071})));
    let orm = w.texture(image, None);
    let m = w.material(json!({"name": "Wood", "alphaMode": "MASK", "emissiveFactor": [1, 1, 1],
        "pbrMetallicRoughness": {"baseColorTexture": {"index": t}, "metallicRoughnessTexture": {"index": orm}},
        "normalTexture": {"index": t, "scale": 2}, "occlusionTexture": {"index": orm}}));
    let mut p = quad(&mut w, Some(m));
    p["attributes"]["COLOR_0"] = json!(w.floats(&[[1.0f32, 1.0, 1.0]; 4]));
    scene_of(&mut w, vec![p]);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "scene", Container::Glb);
    let i = scene::inspect::inspect(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(i.render.loads, "{:?}", i.render);
    let used = &i.materials[0].used;
    for expected in [
        "baseColorTexture (texture 0, TEXCOORD_0) → kd, ka, alpha",
        "normalTexture (texture 0, TEXCOORD_0) (scale 2) → the Phong-path normal",
        "emissiveFactor → ke",
        "COLOR_0 (vertex colours) → kd, ka, alpha",
        "alphaMode MASK (cutoff 0.5)",
    ] {
        assert!(used.iter().any(|u| u == expected), "{expected:?} not in {used:?}");
    }
    let ignored = &i.materials[0].ignored;
    assert!(ignored.iter().any(|x| x.starts_with("occlusionTexture (texture 1; not used")), "{ignored:?}");
    use scene::inspect::TextureStatus;
    assert_eq!(i.textures.iter().map(|t| t.status).collect::<Vec<_>>(), [TextureStatus::Decoded, TextureStatus::Present]);
    let d = i.textures[0].decoded.as_ref().expect("decoded");
    assert_eq!((d.width, d.height, d.color_spaces.as_slice()), (2, 2, ["sRGB", "linear"].as_slice()));
    assert_eq!(d.sampler, "wrap CLAMP_TO_EDGE/REPEAT, mag NEAREST, min LINEAR, mipmaps LINEAR");
    assert!(i.textures[0].detail.contains("2×2, sRGB and linear"), "{}", i.textures[0].detail);
    let features: Vec<(&str, &str)> = i.ignored.iter().map(|x| (x.feature.as_str(), x.instead.as_str())).collect();
    assert!(
        features.contains(&("metallicRoughnessTexture and occlusionTexture", "not used (Blinn-Phong has no such term)")),
        "{features:?}"
    );
    assert!(!features.iter().any(|(f, _)| f.contains("vertex attributes")), "TEXCOORD_0 and COLOR_0 are used: {features:?}");
    let v = serde_json::to_value(&i).unwrap();
    assert_eq!(v["textures"][0]["status"], "decoded");
    assert_eq!(v["textures"][0]["decoded"]["width"], 2);
}

#[test]
fn images_the_gltf_crate_would_panic_on_leave_their_textures_without_an_image_and_say_why() {
    // An image in a buffer view without its mimeType, and one with neither a uri nor a buffer view:
    // the gltf crate's Image::source unwraps both. Each leaves its texture's factor drawn, with a
    // warning (an error under the strict policy), in load and in inspect; an unused one is harmless.
    type Make = fn(&mut GltfWriter) -> usize;
    let cases: [(Make, &str); 2] = [
        (
            |w| {
                let image = w.image_in_view(&png_2x2(), "image/png");
                w.json["images"][image].as_object_mut().unwrap().remove("mimeType");
                image
            },
            "is in buffer view 0 and has no mimeType",
        ),
        (|w| w.push("images", json!({"name": "nowhere"})), "has neither a uri nor a bufferView"),
    ];
    for (make, words) in cases {
        let mut w = GltfWriter::new();
        let image = make(&mut w);
        let t = w.texture(image, None);
        let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}));
        let prims = vec![quad(&mut w, Some(m))];
        scene_of(&mut w, prims);
        let s = load(&w);
        assert!(s.warnings.iter().any(|l| l.contains(words) && !l.contains('\n')), "{words}: {:?}", s.warnings);
        let e = load_with(&w, &strict()).expect_err("the strict policy refuses a texture without its image");
        assert!(e.contains(words) && !e.contains('\n'), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let path = w.write(dir.path(), "scene", Container::Glb);
        let report = scene::inspect::inspect(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let text = serde_json::to_string(&report).unwrap();
        assert!(text.contains(words), "inspect: {text}");
        // The same image, used by no texture.
        let mut w = GltfWriter::new();
        make(&mut w);
        let prims = vec![quad(&mut w, None)];
        scene_of(&mut w, prims);
        load(&w);
        let path = w.write(dir.path(), "unused", Container::Glb);
        scene::inspect::inspect(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    }
}
