//! A scene's memory is counted before it is spent: the pixels its textures decode to (from the
//! images' headers) against the texture budget, the triangles its mesh instances expand to (from
//! the node tree) against the triangle budget; an image read by many textures is decoded and held
//! once. The bombs are forged headers and small meshes under small budgets, so a regression fails
//! the assertion instead of exhausting the machine. Load only, no Vulkan.

#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use gltf_writer::{encode, png, Container, GltfWriter};
use illume::scene::inspect::inspect;
use illume::scene::{self, ImagePolicy, LoadOptions, Scene};
use serde_json::{json, Value};

const QUAD: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
const QUAD_UV: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
const QUAD_INDICES: [u32; 6] = [0, 1, 2, 0, 2, 3];

/// A textured quad primitive with material `material`.
fn quad(w: &mut GltfWriter, material: usize) -> Value {
    let mut p = w.primitive(&QUAD, Some(&[[0.0, 0.0, 1.0]; 4]), Some(&QUAD_INDICES));
    p["attributes"]["TEXCOORD_0"] = json!(w.floats(&QUAD_UV));
    p["material"] = json!(material);
    p
}

/// One node drawing a quad per material, each material's base colour texture `textures[i]`.
fn textured(w: &mut GltfWriter, textures: &[usize]) {
    let prims: Vec<Value> = textures
        .iter()
        .map(|&t| {
            let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t}}}));
            quad(w, m)
        })
        .collect();
    let mesh = w.mesh(prims);
    w.root(json!({"mesh": mesh}));
}

fn load_with(w: &GltfWriter, options: &LoadOptions) -> Result<Scene, String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "scene", Container::Glb);
    scene::load_with(&path, options).map_err(|e| e.to_string())
}

/// A grey PNG of `side`² whose header is then rewritten to declare `width` × `height`: the file
/// is a few hundred bytes, and its pixel data is far too short for the size it declares.
fn forged_png(width: u32, height: u32) -> Vec<u8> {
    let mut png = encode(image::DynamicImage::ImageLuma8(image::GrayImage::new(4, 4)), image::ImageFormat::Png);
    // Signature (8), IHDR length (4), "IHDR" (4), width and height at 16..24, CRC of 12..29 at 29..33.
    png[16..20].copy_from_slice(&width.to_be_bytes());
    png[20..24].copy_from_slice(&height.to_be_bytes());
    let mut c = !0u32;
    for &b in &png[12..29] {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    png[29..33].copy_from_slice(&(!c).to_be_bytes());
    png
}

#[test]
fn a_texture_bomb_is_refused_from_its_header_before_any_pixel_is_decoded() {
    // 2048² declared in a 100-byte file, under a budget of 1 M pixels: decoding it would fail on
    // the short data only after allocating its 16 MiB, and load with the factors and a warning.
    let bomb = forged_png(2048, 2048);
    assert!(bomb.len() < 200, "{} bytes", bomb.len());
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&bomb, "image/png");
    w.json["images"][image]["name"] = json!("bomb\u{1b}[2J");
    let t = w.texture(image, None);
    textured(&mut w, &[t]);
    let budget = LoadOptions { max_texture_pixels: 1 << 20, ..LoadOptions::default() };
    let err = load_with(&w, &budget).expect_err("over the texture budget");
    assert!(
        err.contains(
            "the scene's textures decode to 4,194,304 pixels (image 0 'bomb\\u{1b}[2J' 2048 × 2048), more than the texture budget of 1,048,576 pixels (4 MiB of RGBA8)"
        ),
        "{err}"
    );
    assert!(!err.contains('\n') && !err.contains('\u{1b}'), "{err}");
    // Under --strict as without: a budget is not a texture's fallback.
    let strict = LoadOptions { images: ImagePolicy::Strict, ..budget.clone() };
    let strict_err = load_with(&w, &strict).expect_err("over the budget");
    assert_eq!(strict_err.split_once(": the scene's").map(|x| x.1), err.split_once(": the scene's").map(|x| x.1));
    // Raised to fit, the image is decoded (and its short data is the texture's warning).
    let raised = LoadOptions { max_texture_pixels: 2048 * 2048, ..LoadOptions::default() };
    let s = load_with(&w, &raised).expect("within the budget");
    assert!(s.warnings.iter().any(|l| l.contains("texture 0") && l.contains("image 0")), "{:?}", s.warnings);
}

#[test]
fn an_image_read_by_many_textures_is_decoded_and_held_once() {
    // 15 glTF textures (the most a scene binds) of one 64² image: one scene texture, and the
    // budget of exactly one image's pixels holds.
    let rgba: Vec<u8> = (0..64 * 64 * 4).map(|i| (i % 251) as u8).collect();
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png(64, 64, &rgba), "image/png");
    let textures: Vec<usize> = (0..15).map(|_| w.texture(image, None)).collect();
    textured(&mut w, &textures);
    let one_image = LoadOptions { max_texture_pixels: 64 * 64, ..LoadOptions::default() };
    let s = load_with(&w, &one_image).expect("one image's pixels");
    assert_eq!(s.textures.len(), 1, "{:?}", s.textures.iter().map(|t| &t.name).collect::<Vec<_>>());
    assert_eq!(s.textures[0].pixels, rgba);
    assert!(s.materials.iter().take(15).all(|m| m.inputs.base_color.map(|r| r.texture) == Some(0)));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // Read through a second sampler, the image is a second GPU texture: its pixels count twice.
    let nearest = w.texture(image, Some(json!({"magFilter": 9728})));
    let mut two = w;
    let m = two.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": nearest}}}));
    let p = quad(&mut two, m);
    two.json["meshes"][0]["primitives"].as_array_mut().unwrap().push(p);
    let err = load_with(&two, &one_image).expect_err("two copies of the image");
    assert!(err.contains("decode to 8,192 pixels (image 0 64 × 64, held 2 times)"), "{err}");
    let s = load_with(&two, &LoadOptions { max_texture_pixels: 2 * 64 * 64, ..LoadOptions::default() }).expect("two copies");
    assert_eq!(s.textures.len(), 2);
    assert!(s.textures.iter().all(|t| t.pixels == rgba));
}

/// A two-triangle quad mesh (with normals) drawn by `nodes` root nodes.
fn instanced(nodes: usize) -> GltfWriter {
    let mut w = GltfWriter::new();
    let p = w.primitive(&QUAD, Some(&[[0.0, 0.0, 1.0]; 4]), Some(&QUAD_INDICES));
    let mesh = w.mesh(vec![p]);
    w.json["meshes"][mesh]["name"] = json!("tile");
    for i in 0..nodes {
        w.root(json!({"mesh": mesh, "translation": [i as f32, 0.0, 0.0]}));
    }
    w
}

#[test]
fn the_triangle_budget_is_checked_from_the_node_tree_before_meshes_are_copied() {
    // 1000 instances of 2 triangles over 4 vertices: 2000 triangles, 4000 vertices.
    let w = instanced(1000);
    let small = LoadOptions { max_triangles: 1999, ..LoadOptions::default() };
    let err = load_with(&w, &small).expect_err("2000 triangles over a budget of 1999");
    assert!(
        err.contains(
            "the scene's mesh instances expand to 2,000 triangles and 4,000 vertices (the most from mesh 0 'tile' drawn by \
             1,000 nodes, 2 triangles each), more than the triangle budget of 1,999 (triangles, and as many vertices)"
        ),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
    let err = load_with(&w, &LoadOptions { max_triangles: 3999, ..LoadOptions::default() }).expect_err("4000 vertices");
    assert!(err.contains("4,000 vertices") && err.contains("budget of 3,999"), "{err}");
    let s = load_with(&w, &LoadOptions { max_triangles: 4000, ..LoadOptions::default() }).expect("at the budget");
    assert_eq!((s.triangle_count(), s.vertices.len()), (2000, 4000));
    // Vertices count alone: one triangle over 3000 vertices, drawn by 2 nodes, is 6000 vertices.
    let mut w = GltfWriter::new();
    let many: Vec<[f32; 3]> = (0..3000).map(|i| [i as f32, (i % 2) as f32, 0.0]).collect();
    let p = w.primitive(&many, Some(&vec![[0.0, 0.0, 1.0]; 3000]), Some(&[0, 1, 2]));
    let mesh = w.mesh(vec![p]);
    w.root(json!({"mesh": mesh}));
    w.root(json!({"mesh": mesh}));
    let err = load_with(&w, &LoadOptions { max_triangles: 5999, ..LoadOptions::default() }).expect_err("6000 vertices");
    assert!(err.contains("expand to 2 triangles and 6,000 vertices") && err.contains("budget of 5,999"), "{err}");
    assert!(load_with(&w, &LoadOptions { max_triangles: 6000, ..LoadOptions::default() }).is_ok());
}

#[test]
fn inspect_reports_the_budget_verdict_and_counts_from_the_tree() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = instanced(1000).write(dir.path(), "scene", Container::Glb);
    let i = inspect(&path, &LoadOptions { max_triangles: 100, ..LoadOptions::default() }).expect("inspected");
    assert!(!i.render.loads);
    assert!(i.render.error.as_deref().unwrap_or_default().contains("more than the triangle budget of 100"), "{:?}", i.render);
    assert_eq!((i.meshes[0].triangles, i.meshes[0].instances), (2, 1000));
    // The texture bomb: refused from its header, the texture described as present, not decoded.
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&forged_png(2048, 2048), "image/png");
    let t = w.texture(image, None);
    textured(&mut w, &[t]);
    let path = w.write(dir.path(), "bomb", Container::Glb);
    let i = inspect(&path, &LoadOptions { max_texture_pixels: 1 << 20, ..LoadOptions::default() }).expect("inspected");
    assert!(i.render.error.as_deref().unwrap_or_default().contains("more than the texture budget"), "{:?}", i.render);
    assert!(i.textures[0].decoded.is_none(), "{:?}", i.textures[0]);
}

#[test]
fn strict_makes_an_unread_texture_coordinate_set_an_error() {
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&png(1, 1, &[255, 0, 0, 255]), "image/png");
    let t = w.texture(image, None);
    let m = w.material(json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": t, "texCoord": 7}}}));
    let p = quad(&mut w, m);
    let mesh = w.mesh(vec![p]);
    w.root(json!({"mesh": mesh}));
    let s = load_with(&w, &LoadOptions::default()).expect("a warning without --strict");
    assert!(s.warnings.iter().any(|l| l.contains("texCoord 7 is not read")), "{:?}", s.warnings);
    let err = load_with(&w, &LoadOptions { images: ImagePolicy::Strict, ..LoadOptions::default() })
        .expect_err("an error under --strict");
    assert!(err.contains("texture 0 (baseColorTexture of material 0): texCoord 7 is not read"), "{err}");
    assert!(!err.contains('\n'), "{err}");
}

#[test]
fn a_truncated_jpeg_is_a_one_line_warning() {
    let rgb = image::RgbImage::from_fn(64, 64, |x, y| image::Rgb([(x * 4) as u8, (y * 4) as u8, 128]));
    let mut jpeg = encode(image::DynamicImage::ImageRgb8(rgb), image::ImageFormat::Jpeg);
    jpeg.truncate(jpeg.len() / 2);
    let mut w = GltfWriter::new();
    let image = w.image_in_view(&jpeg, "image/jpeg");
    let t = w.texture(image, None);
    textured(&mut w, &[t]);
    let s = load_with(&w, &LoadOptions::default()).expect("the factors are used");
    let lines: Vec<&String> = s.warnings.iter().filter(|l| l.contains("image 0")).collect();
    assert_eq!(lines.len(), 1, "{:?}", s.warnings);
    assert!(!lines[0].contains('\n') && lines[0].ends_with("the material's factors are used"), "{:?}", lines[0]);
    eprintln!("{}", lines[0]);
}
