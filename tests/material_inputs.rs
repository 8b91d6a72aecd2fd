//! The GPU's material inputs against hand-computed answers, in every shading method where they
//! apply: a 2 × 2 nearest-filtered texture on a plane seen square-on under a light from straight
//! above (each quadrant's colour is its texel's linear value × kd), emission with no light at all,
//! COLOR_0, an alpha mask that shows the background in flat, Gouraud, Phong and forward alike, and
//! meshes of different materials each sampling its own material's textures.
//! The orthographic camera looks down −Z at the plane z = 0 over [−1, 1]², so the image's four
//! quadrants are the texture's four texels (uv (0, 0) at the top-left, as glTF has it).

mod common;

use glam::{DVec3, DVec4};
use illume::aov::{self, Aov, Samples};
use illume::camera::{camera_to_world, View};
use illume::options::{Shading, ShadingMethod};
use illume::scene::surface::{ColorSpace, Filter, Sampler, Wrap};
use illume::scene::{
    AlphaMode, Attenuation, Camera, Light, LightKind, Material, Projection, Scene, SceneBuilder, SurfaceVertex, Texture,
    TextureRef,
};
use illume::{GpuScene, RenderOptions};

const SIDE: u32 = 64;

/// sRGB codes of the four texels: red-ish, green-ish, blue-ish, grey; alphas 255, 255, 0, 255.
const TEXELS: [[u8; 4]; 4] = [[200, 40, 10, 255], [30, 180, 60, 255], [20, 50, 220, 0], [128, 128, 128, 255]];

fn srgb(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn material(inputs: illume::scene::MaterialInputs, emissive: DVec3) -> Material {
    Material {
        name: None,
        ka: DVec3::ZERO,
        kd: DVec3::new(0.9, 0.8, 1.0),
        ks: DVec3::ZERO,
        shininess: 1.0,
        two_sided: false,
        emissive,
        inputs,
    }
}

/// A directional light of intensity 1 straight down −Z (N·L = 1 on the plane).
fn overhead_light() -> Light {
    Light {
        name: None,
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: DVec3::NEG_Z,
        intensity: DVec3::ONE,
        attenuation: Attenuation::Khr { range: None },
    }
}

/// The plane with `m`, lit from straight above with intensity 1 (N·L = 1), or not lit; the
/// surface vertices give uv (0, 0) at the top-left corner (−1, 1) and `color` everywhere.
fn scene(m: Material, lit: bool, color: [f32; 4], textured: bool) -> Scene {
    let texture = Texture {
        name: "texture 0".into(),
        width: 2,
        height: 2,
        pixels: TEXELS.concat(),
        color_space: ColorSpace::Srgb,
        sampler: Sampler {
            wrap_s: Wrap::ClampToEdge,
            wrap_t: Wrap::ClampToEdge,
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmap: None,
        },
    };
    scene_with(m, lit, color, if textured { vec![texture] } else { vec![] })
}

/// [`scene`] with `textures`.
fn scene_with(m: Material, lit: bool, color: [f32; 4], textures: Vec<Texture>) -> Scene {
    let textured = !textures.is_empty();
    let mut b = SceneBuilder::new().background(DVec3::new(0.0, 0.0, 0.5));
    let id = b.material(m);
    b.quad(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), id);
    if lit {
        b.light(overhead_light());
    }
    for texture in textures {
        b.texture(texture);
    }
    let mut scene = b.build().expect("valid scene");
    if textured || color != [1.0; 4] {
        // The quad's corners in SceneBuilder::quad's order: origin, +a, +a+b, +b.
        let uv = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        scene.surface = uv.iter().map(|&uv| SurfaceVertex { uv: [uv, uv], color, tangent: [1.0, 0.0, 0.0, 1.0] }).collect();
    }
    scene
}

/// Straight down −Z at the plane, orthographic over [−1, 1]².
fn view() -> View {
    let camera = Camera {
        name: None,
        camera_to_world: camera_to_world(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y),
        projection: Projection::Orthographic { ymag: 1.0, znear: 0.1, zfar: 10.0 },
    };
    View::new(&camera, SIDE, SIDE)
}

fn render(scene: &Scene, method: ShadingMethod) -> Vec<[f32; 4]> {
    let ctx = common::gpu::context();
    let gpu = GpuScene::new(&ctx, scene).expect("upload");
    let view = view();
    let options = RenderOptions { shading: Shading::All(method), ..Default::default() };
    let image = ctx.render(scene, &gpu, &view, &options).expect("render");
    common::gpu::assert_clean(&ctx, &format!("material inputs, {method:?}"));
    image.pixels
}

/// The colour at the centre of quadrant (qx, qy) (0, 0 = top-left).
fn quadrant(pixels: &[[f32; 4]], qx: usize, qy: usize) -> DVec3 {
    let (x, y) = (SIDE as usize / 4 + qx * SIDE as usize / 2, SIDE as usize / 4 + qy * SIDE as usize / 2);
    let p = pixels[y * SIDE as usize + x];
    assert!(p.iter().all(|c| c.is_finite()), "non-finite pixel {p:?}");
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

fn assert_near(what: &str, got: DVec3, want: DVec3) {
    // RGBA16F keeps the tint to 2^-11 relative; the texel decode itself is exact.
    assert!((got - want).abs().max_element() < 2e-3, "{what}: got {got}, want {want}");
}

#[test]
fn a_base_color_texture_multiplies_kd_texel_by_texel() {
    let inputs = illume::scene::MaterialInputs { base_color: Some(TextureRef::new(0)), ..Default::default() };
    let m = material(inputs, DVec3::ZERO);
    let kd = m.kd;
    let pixels = render(&scene(m, true, [1.0; 4], true), ShadingMethod::Phong);
    for (i, texel) in TEXELS.iter().enumerate() {
        let want = kd * DVec3::new(srgb(texel[0]), srgb(texel[1]), srgb(texel[2]));
        assert_near(&format!("texel {i}"), quadrant(&pixels, i % 2, i / 2), want);
    }
}

/// A texture larger than what the upload stages at once (64 MiB) arrives whole: a 4096 × 2048
/// texture staged first leaves room for 2048 rows of the 4096 × 4096 one drawn (the four texels
/// as 2048 × 2048 blocks), so its top half is copied in the first submission and its bottom half
/// in a second, from the start of the staging buffer again.
#[test]
fn a_texture_larger_than_the_staging_buffer_is_copied_in_parts_that_meet() {
    let side = 4096usize;
    let sampler = Sampler {
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
        mag: Filter::Nearest,
        min: Filter::Nearest,
        mipmap: None,
    };
    let blocks = (0..side * side).flat_map(|i| TEXELS[(i % side) / (side / 2) + 2 * ((i / side) / (side / 2))]).collect();
    let first = Texture {
        name: "texture 0".into(),
        width: side as u32,
        height: side as u32 / 2,
        pixels: vec![255; side * side / 2 * 4],
        color_space: ColorSpace::Srgb,
        sampler,
    };
    let drawn = Texture {
        name: "texture 1".into(),
        width: side as u32,
        height: side as u32,
        pixels: blocks,
        color_space: ColorSpace::Srgb,
        sampler,
    };
    let inputs = illume::scene::MaterialInputs { base_color: Some(TextureRef::new(1)), ..Default::default() };
    let m = material(inputs, DVec3::ZERO);
    let kd = m.kd;
    let pixels = render(&scene_with(m, true, [1.0; 4], vec![first, drawn]), ShadingMethod::Phong);
    for (i, texel) in TEXELS.iter().enumerate() {
        let want = kd * DVec3::new(srgb(texel[0]), srgb(texel[1]), srgb(texel[2]));
        assert_near(&format!("block {i}"), quadrant(&pixels, i % 2, i / 2), want);
    }
}

#[test]
fn the_albedo_aov_is_kd_times_the_texel() {
    let inputs = illume::scene::MaterialInputs { base_color: Some(TextureRef::new(0)), ..Default::default() };
    let m = material(inputs, DVec3::ZERO);
    let kd = m.kd;
    let scene = scene(m, true, [1.0; 4], true);
    let ctx = common::gpu::context();
    let gpu = GpuScene::new(&ctx, &scene).expect("upload");
    let view = view();
    let options = aov::frame_options(&RenderOptions::default(), &[Aov::Albedo]);
    let out = ctx.render(&scene, &gpu, &view, &options).expect("render");
    common::gpu::assert_clean(&ctx, "albedo AOV of a textured plane");
    let layers = aov::layers(&[Aov::Albedo], out.gbuffer.as_ref().expect("G-buffer read back"), &view, &scene).unwrap();
    let rgb: Vec<&[f32]> = layers[0]
        .channels
        .iter()
        .map(|(_, samples)| match samples {
            Samples::F32(v) => v.as_slice(),
            Samples::U32(_) => panic!("albedo is f32"),
        })
        .collect();
    let pixels: Vec<[f32; 4]> = (0..rgb[0].len()).map(|i| [rgb[0][i], rgb[1][i], rgb[2][i], 1.0]).collect();
    for (i, texel) in TEXELS.iter().enumerate() {
        let want = kd * DVec3::new(srgb(texel[0]), srgb(texel[1]), srgb(texel[2]));
        assert_near(&format!("albedo of texel {i}"), quadrant(&pixels, i % 2, i / 2), want);
    }
}

/// The level of detail on small triangles: the 2 × 2 texture with mipmaps (level 1 is the mean of
/// the four texels), magnified over a plane tessellated as a 16 × 16 grid of quads, so that most
/// pixel quads straddle a triangle edge and run helper invocations. Magnified, every pixel reads
/// level 0: its quadrant's texel. A level of detail computed from texture coordinates that differ
/// in the helper invocations reads level 1 instead, the mean, which is off by far more than the
/// tolerance for every texel.
#[test]
fn mipmapped_textures_on_small_triangles_keep_their_level_of_detail() {
    let sampler = Sampler {
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::ClampToEdge,
        mag: Filter::Nearest,
        min: Filter::Nearest,
        mipmap: Some(Filter::Nearest),
    };
    let texture =
        Texture { name: "2 × 2".into(), width: 2, height: 2, pixels: TEXELS.concat(), color_space: ColorSpace::Srgb, sampler };
    let white = Texture { name: "white".into(), width: 1, height: 1, pixels: vec![255; 4], ..texture.clone() };
    // Texture 2 of three, so that its index is not 0.
    let inputs = illume::scene::MaterialInputs { base_color: Some(TextureRef::new(2)), ..Default::default() };
    let m = material(inputs, DVec3::ZERO);
    let kd = m.kd;
    let mut b = SceneBuilder::new().background(DVec3::new(0.0, 0.0, 0.5));
    let id = b.material(m);
    let k = 16u32;
    let at = |i: u32, j: u32| DVec3::new(-1.0 + 2.0 * i as f64 / k as f64, -1.0 + 2.0 * j as f64 / k as f64, 0.0);
    let positions: Vec<DVec3> = (0..=k).flat_map(|j| (0..=k).map(move |i| at(i, j))).collect();
    let corner = |i: u32, j: u32| j * (k + 1) + i;
    let cell = |i: u32, j: u32| {
        [corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j), corner(i + 1, j + 1), corner(i, j + 1)]
    };
    let indices: Vec<u32> = (0..k).flat_map(|j| (0..k).flat_map(move |i| cell(i, j))).collect();
    b.mesh(&positions, &vec![DVec3::Z; positions.len()], &indices, id);
    b.light(overhead_light());
    for t in [white.clone(), white, texture] {
        b.texture(t);
    }
    let mut scene = b.build().expect("valid scene");
    scene.surface = positions
        .iter()
        .map(|p| {
            let uv = [((p.x + 1.0) / 2.0) as f32, ((1.0 - p.y) / 2.0) as f32];
            SurfaceVertex { uv: [uv, uv], color: [1.0; 4], tangent: [1.0, 0.0, 0.0, 1.0] }
        })
        .collect();
    let half = SIDE as usize / 2;
    for method in [ShadingMethod::Phong, ShadingMethod::Forward] {
        let pixels = render(&scene, method);
        let mut off = Vec::new();
        for (i, p) in pixels.iter().enumerate() {
            let (x, y) = (i % SIDE as usize, i / SIDE as usize);
            // Pixels beside the texel boundary may round to either texel.
            if x.abs_diff(half) <= 1 || y.abs_diff(half) <= 1 {
                continue;
            }
            let t = TEXELS[(y / half) * 2 + x / half];
            let want = kd * DVec3::new(srgb(t[0]), srgb(t[1]), srgb(t[2]));
            let got = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            let e = (got - want).abs().max_element();
            if e.is_nan() || e >= 2e-3 {
                off.push((x, y, got, want));
            }
        }
        assert!(off.is_empty(), "{method:?}: {} pixels off their texel, e.g. {:?}", off.len(), off.first());
    }
}

#[test]
fn a_texture_transform_moves_the_texels() {
    // uv' = uv + (0.5, 0): the left half of the plane shows the texture's right column, and the
    // right half (uv' beyond 1, clamped) too.
    let mut r = TextureRef::new(0);
    r.transform = glam::DMat3::from_translation(glam::DVec2::new(0.5, 0.0));
    let inputs = illume::scene::MaterialInputs { base_color: Some(r), ..Default::default() };
    let m = material(inputs, DVec3::ZERO);
    let kd = m.kd;
    let pixels = render(&scene(m, true, [1.0; 4], true), ShadingMethod::Phong);
    for (qx, qy, texel) in [(0, 0, 1), (1, 0, 1), (0, 1, 3), (1, 1, 3)] {
        let t = TEXELS[texel];
        assert_near(
            &format!("quadrant {qx},{qy}"),
            quadrant(&pixels, qx, qy),
            kd * DVec3::new(srgb(t[0]), srgb(t[1]), srgb(t[2])),
        );
    }
}

#[test]
fn emission_shows_without_light_and_scales_by_its_texture() {
    let ke = DVec3::new(0.5, 0.25, 0.125);
    // Factors alone: the untextured pipelines, with ke as the constant term.
    let plain = render(&scene(material(Default::default(), ke), false, [1.0; 4], false), ShadingMethod::Phong);
    assert_near("plain emission", quadrant(&plain, 0, 0), ke);
    for method in [ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Forward] {
        let pixels = render(&scene(material(Default::default(), ke), false, [1.0; 4], false), method);
        assert_near(&format!("{method:?} emission"), quadrant(&pixels, 1, 1), ke);
    }
    let inputs = illume::scene::MaterialInputs { emissive: Some(TextureRef::new(0)), ..Default::default() };
    let pixels = render(&scene(material(inputs, ke), false, [1.0; 4], true), ShadingMethod::Phong);
    let t = TEXELS[1];
    assert_near("textured emission", quadrant(&pixels, 1, 0), ke * DVec3::new(srgb(t[0]), srgb(t[1]), srgb(t[2])));
}

#[test]
fn vertex_colours_multiply_kd_in_every_method() {
    let m = material(Default::default(), DVec3::ZERO);
    let kd = m.kd;
    for method in [ShadingMethod::Phong, ShadingMethod::Forward, ShadingMethod::Gouraud, ShadingMethod::Flat] {
        let pixels = render(&scene(m.clone(), true, [0.5, 0.25, 1.0, 1.0], false), method);
        assert_near(&format!("{method:?}: COLOR_0"), quadrant(&pixels, 0, 1), kd * DVec3::new(0.5, 0.25, 1.0));
    }
    // Colours varying along x (left edge `left`, right edge `right`), under light that is the same
    // everywhere: per pixel and per vertex, kd × the colour interpolated at the pixel (the colour is
    // affine, so per-triangle interpolation is exact); flat, kd × the mean of the triangle's corners.
    let (left, right) = (DVec3::new(0.2, 0.9, 0.4), DVec3::new(1.0, 0.3, 0.6));
    let mut coloured = scene(m, true, [1.0; 4], false);
    // SceneBuilder::quad's corners: (−1, −1), (1, −1), (1, 1), (−1, 1); triangles 0 1 2 and 0 2 3.
    let corners = [left, right, right, left];
    coloured.surface = corners
        .iter()
        .map(|c| SurfaceVertex { color: [c.x as f32, c.y as f32, c.z as f32, 1.0], ..SurfaceVertex::default() })
        .collect();
    for method in [ShadingMethod::Phong, ShadingMethod::Forward, ShadingMethod::Gouraud, ShadingMethod::Flat] {
        let pixels = render(&coloured, method);
        for (qx, qy) in [(0, 0), (1, 1)] {
            let (px, py) = (SIDE as usize / 4 + qx * SIDE as usize / 2, SIDE as usize / 4 + qy * SIDE as usize / 2);
            let (x, y) = (-1.0 + 2.0 * (px as f64 + 0.5) / SIDE as f64, 1.0 - 2.0 * (py as f64 + 0.5) / SIDE as f64);
            let want = match method {
                // Below the diagonal y = x: triangle 0 1 2 (left, right, right), else 0 2 3.
                ShadingMethod::Flat if y < x => kd * (left + 2.0 * right) / 3.0,
                ShadingMethod::Flat => kd * (2.0 * left + right) / 3.0,
                _ => kd * (left + (right - left) * (x + 1.0) / 2.0),
            };
            assert_near(&format!("{method:?}: varying COLOR_0 at ({qx}, {qy})"), quadrant(&pixels, qx, qy), want);
        }
    }
}

#[test]
fn an_alpha_mask_cuts_out_in_every_method() {
    let inputs = illume::scene::MaterialInputs {
        base_color: Some(TextureRef::new(0)),
        alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
        base_color_factor: DVec4::ONE,
        ..Default::default()
    };
    let background = DVec3::new(0.0, 0.0, 0.5);
    for method in [ShadingMethod::Phong, ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Forward] {
        let pixels = render(&scene(material(inputs.clone(), DVec3::ZERO), true, [1.0; 4], true), method);
        // Texel 2 (bottom-left) has alpha 0: the background shows; the others are drawn.
        assert_near(&format!("{method:?}: masked quadrant"), quadrant(&pixels, 0, 1), background);
        for (qx, qy) in [(0, 0), (1, 0), (1, 1)] {
            let p = quadrant(&pixels, qx, qy);
            assert!((p - background).length() > 0.05, "{method:?}: quadrant {qx},{qy} was cut out: {p}");
        }
    }
}

#[test]
fn shading_auto_keeps_textured_and_vertex_coloured_meshes_per_pixel() {
    // A flat, evenly lit plane: without inputs flat shading is exact and auto picks it.
    let camera = Camera {
        name: None,
        camera_to_world: camera_to_world(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y),
        projection: Projection::Orthographic { ymag: 1.0, znear: 0.1, zfar: 10.0 },
    };
    let view = View::new(&camera, SIDE, SIDE);
    let choose = |scene: &Scene| illume::auto::choose(scene, &scene.meshes, &view, illume::SpecularModel::BlinnPhong, 1.0);
    let plain = scene(material(Default::default(), DVec3::ZERO), true, [1.0; 4], false);
    assert_eq!(choose(&plain)[0].method, ShadingMethod::Flat, "{}", choose(&plain)[0].reason);
    let inputs = illume::scene::MaterialInputs { base_color: Some(TextureRef::new(0)), ..Default::default() };
    let textured = scene(material(inputs, DVec3::ZERO), true, [1.0; 4], true);
    let c = &choose(&textured)[0];
    assert_eq!(c.method, ShadingMethod::Phong, "{}", c.reason);
    assert!(c.reason.contains("textures"), "{}", c.reason);
    let coloured = scene(material(Default::default(), DVec3::ZERO), true, [0.5, 0.5, 0.5, 1.0], false);
    assert_eq!(choose(&coloured)[0].method, ShadingMethod::Phong, "{}", choose(&coloured)[0].reason);
    // Asked for explicitly, flat and Gouraud draw textured meshes without their textures, and say
    // so (vertex colours they apply).
    let warning = |scene: &Scene, shading: Shading| illume::auto::unapplied_inputs(scene, &shading);
    let w = warning(&textured, Shading::All(ShadingMethod::Flat)).expect("a warning for flat shading of a textured mesh");
    assert!(w.contains("'mesh 0' (its material has textures)") && w.contains("flat shading"), "{w}");
    let w = warning(&textured, Shading::Plan(vec![ShadingMethod::Gouraud])).expect("a warning for Gouraud");
    assert!(w.contains("gouraud shading"), "{w}");
    for (scene, shading) in [
        (&plain, Shading::All(ShadingMethod::Flat)),
        (&coloured, Shading::All(ShadingMethod::Gouraud)),
        (&textured, Shading::All(ShadingMethod::Phong)),
        (&textured, Shading::All(ShadingMethod::Forward)),
        (&textured, Shading::Auto { tolerance: 1.0 }),
    ] {
        assert_eq!(warning(scene, shading.clone()), None, "{shading:?}");
    }
}

#[test]
fn blended_surfaces_are_drawn_over_the_opaque_image_back_to_front() {
    // Unlit, emission only: an opaque blue plane at z = 0, then half-transparent planes at z = 0.5
    // (green) and z = 1 (red, nearest the camera), listed nearest first so that only sorting puts
    // them in order: c = ½·red + ½·(½·green + ½·blue) = (0.5, 0.25, 0.25) with any method asked for.
    for method in [ShadingMethod::Phong, ShadingMethod::Gouraud] {
        let mut b = SceneBuilder::new().background(DVec3::ZERO);
        let blend = |ke: DVec3| {
            let inputs = illume::scene::MaterialInputs {
                base_color_factor: DVec4::new(1.0, 1.0, 1.0, 0.5),
                alpha_mode: AlphaMode::Blend,
                ..Default::default()
            };
            Material { kd: DVec3::ZERO, ..material(inputs, ke) }
        };
        let (red, green) = (b.material(blend(DVec3::X)), b.material(blend(DVec3::Y)));
        let blue = b.material(Material { kd: DVec3::ZERO, ..material(Default::default(), DVec3::Z) });
        for (z, m) in [(1.0, red), (0.5, green), (0.0, blue)] {
            b.quad(DVec3::new(-1.0, -1.0, z), DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), m);
        }
        let mut scene = b.build().expect("valid scene");
        scene.surface = vec![SurfaceVertex::default(); scene.vertices.len()];
        let pixels = render(&scene, method);
        assert_near(&format!("{method:?}: blended"), quadrant(&pixels, 0, 0), DVec3::new(0.5, 0.25, 0.25));
    }
}

#[test]
fn each_mesh_samples_its_own_materials_textures() {
    // Four quads, one per image quadrant, each with its own material: base colour textures 0, 1
    // and 2 (1 × 1 texels, so the uv does not matter) in scene order reversed, the third also
    // glowing through texture 0, the fourth without textures (the white texel). Each draw binds
    // its material's textures: a quadrant showing another mesh's texel is a wrong binding. In the
    // G-buffer of one draw and of two (a device with 4 colour attachments: the second draw samples
    // too) and forward.
    let one = |texel: [u8; 4]| Texture {
        name: format!("{texel:?}"),
        width: 1,
        height: 1,
        pixels: texel.to_vec(),
        color_space: ColorSpace::Srgb,
        sampler: Sampler { mipmap: None, ..Sampler::default() },
    };
    let linear = |t: [u8; 4]| DVec3::new(srgb(t[0]), srgb(t[1]), srgb(t[2]));
    let ke = DVec3::splat(0.25);
    let base = |t: u32| Some(TextureRef::new(t));
    let quads = [
        (illume::scene::MaterialInputs { base_color: base(2), ..Default::default() }, DVec3::ZERO),
        (illume::scene::MaterialInputs { base_color: base(1), ..Default::default() }, DVec3::ZERO),
        (illume::scene::MaterialInputs { base_color: base(0), emissive: base(2), ..Default::default() }, ke),
        (illume::scene::MaterialInputs::default(), DVec3::ZERO),
    ];
    let kd = material(Default::default(), DVec3::ZERO).kd;
    let want = [kd * linear(TEXELS[2]), kd * linear(TEXELS[1]), kd * linear(TEXELS[0]) + ke * linear(TEXELS[2]), kd];
    let mut b = SceneBuilder::new().background(DVec3::new(0.0, 0.0, 0.5));
    for (i, (inputs, emissive)) in quads.into_iter().enumerate() {
        let id = b.material(material(inputs, emissive));
        let (qx, qy) = ((i % 2) as f64, (i / 2) as f64);
        b.quad(DVec3::new(-1.0 + qx, -qy, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0), id);
    }
    b.light(overhead_light());
    for t in [TEXELS[0], TEXELS[1], [20, 50, 220, 255]] {
        b.texture(one(t));
    }
    let mut scene = b.build().expect("valid scene");
    scene.surface = vec![SurfaceVertex { uv: [[0.5; 2]; 2], color: [1.0; 4], tangent: [1.0, 0.0, 0.0, 1.0] }; 16];
    let two_draws = common::gpu::restricted(|c| c.limits.max_color_attachments = 4);
    for (ctx, method, what) in [
        (common::gpu::context(), ShadingMethod::Phong, "G-buffer in one draw"),
        (two_draws, ShadingMethod::Phong, "G-buffer in two draws"),
        (common::gpu::context(), ShadingMethod::Forward, "forward"),
    ] {
        let gpu = GpuScene::new(&ctx, &scene).expect("upload");
        let options = RenderOptions { shading: Shading::All(method), ..Default::default() };
        let pixels = ctx.render(&scene, &gpu, &view(), &options).expect("render").pixels;
        common::gpu::assert_clean(&ctx, what);
        for (i, want) in want.iter().enumerate() {
            assert_near(&format!("{what}: quad {i}"), quadrant(&pixels, i % 2, i / 2), *want);
        }
    }
}
