//! The GPU's material path against the f64 truth (src/reference: textures sampled as Vulkan
//! specifies, the material equations of src/scene/surface.rs evaluated at the exact surface point):
//! textured planes for every filter and wrap mode and with a KHR_texture_transform, a normal-mapped
//! plane, an alpha-masked plane over a second plane, emission (factor and texture on planes, ke on a
//! sphere) and vertex colours.
//!
//! Errors are measured in the 8-bit sRGB-encoded levels the default PNG output stores
//! (`Levels::Srgb8`): the requirement is |GPU − truth| ≤ 2 levels on ≥ 99.9 % of covered pixels, a
//! NaN or infinite pixel counting as an infinite error. Every texture is drawn magnified (several
//! pixels per texel), so Vulkan selects the magnification filter on level 0 and the GPU's LOD
//! selection does not enter. What remains is f32 arithmetic, the GPU's sub-texel precision in
//! bilinear weights (Vulkan's `subTexelPrecisionBits`, at least 4; 8 on lavapipe), its sRGB decode,
//! and — for NEAREST and the mask — pixels whose centre lies within rounding of a texel edge, where
//! the two may pick different texels (a thin line: far fewer than 0.1 % of pixels).

mod common;

use glam::{DMat3, DVec2, DVec3, DVec4};
use illume::camera::{look_at, View};
use illume::compare::{compare_in, pixel_error_in, ErrorStats, Levels};
use illume::options::{Shading, ShadingMethod};
use illume::reference::{render_truth, sphere_color, Surface, TruthImage};
use illume::scene::builtin::{hash01, uv_sphere};
use illume::scene::surface::{ColorSpace, Filter, Sampler, Wrap};
use illume::scene::{
    AlphaMode, Attenuation, Camera, Light, LightKind, Material, Scene, SceneBuilder, SurfaceVertex, Texture, TextureRef,
};
use illume::{Context, GpuScene, RenderOptions};

const W: u32 = 256;
const H: u32 = 256;
/// The pass mark: the fraction of covered pixels within 2 output levels.
const WITHIN: f64 = 0.999;

/// Looking down at the plane z = 0 from slightly off its axis (perspective: uv interpolation must be
/// perspective-correct to match).
fn camera() -> Camera {
    look_at(DVec3::new(0.3, -0.8, 2.5), DVec3::ZERO, DVec3::Z, 0.9, 0.1)
}

/// The plane [−3, 3]², larger than the view, facing +Z.
const PLANE: (DVec3, DVec3, DVec3) = (DVec3::new(-3.0, -3.0, 0.0), DVec3::new(6.0, 0.0, 0.0), DVec3::new(0.0, 6.0, 0.0));

/// uv over the plane from −1 to 2 in both directions (three periods, so wrapping shows), the image
/// upright seen from +Z: u grows along +X, v along −Y.
const UV: [DVec2; 3] = [DVec2::new(-1.0, 2.0), DVec2::new(2.0, 2.0), DVec2::new(-1.0, -1.0)];

fn material(kd: DVec3) -> Material {
    Material {
        name: None,
        ka: kd,
        kd,
        ks: DVec3::splat(0.2),
        shininess: 20.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    }
}

fn point_light() -> Light {
    Light {
        name: None,
        kind: LightKind::Point,
        position: DVec3::new(-0.4, 0.3, 1.5),
        direction: DVec3::NEG_Z,
        intensity: DVec3::new(2.0, 1.9, 1.8),
        attenuation: Attenuation::Khr { range: None },
    }
}

fn builder() -> SceneBuilder {
    SceneBuilder::new().ambient(DVec3::splat(0.15)).background(DVec3::new(0.0, 0.0, 0.2))
}

/// An 8 × 8 texture of random texels (seeded by `k`; levels 40 to 255 so lit texels are not so dark
/// that a sub-level linear difference becomes several sRGB levels).
fn random_texture(k: u32, color_space: ColorSpace, sampler: Sampler) -> Texture {
    let pixels = (0..64 * 4).map(|i| if i % 4 == 3 { 255 } else { 40 + (hash01(i, k) * 215.0) as u8 }).collect();
    Texture { name: format!("random {k}"), width: 8, height: 8, pixels, color_space, sampler }
}

fn sampler(filter: Filter, wrap_s: Wrap, wrap_t: Wrap) -> Sampler {
    Sampler { wrap_s, wrap_t, mag: filter, min: filter, mipmap: None }
}

/// A plane textured over `UV` with `colors` at its corners, and its truth surface.
fn textured_plane(b: &mut SceneBuilder, material: u32, color: [DVec4; 3]) -> Surface {
    let (origin, a, bb) = PLANE;
    b.textured_quad(origin, a, bb, UV, color, material);
    Surface::TexturedQuad { origin, a, b: bb, material, uv: UV, color }
}

/// Renders `scene` on the GPU and the truth of `surfaces`, and compares them in sRGB levels over
/// the truth's covered pixels.
fn measure(ctx: &Context, scene: &Scene, surfaces: &[Surface], what: &str) -> (ErrorStats, Vec<[f32; 4]>, TruthImage) {
    measure_with(ctx, scene, surfaces, what, &RenderOptions::default())
}

/// [`measure`] with the GPU rendering under `options` (a shading method).
fn measure_with(
    ctx: &Context,
    scene: &Scene,
    surfaces: &[Surface],
    what: &str,
    options: &RenderOptions,
) -> (ErrorStats, Vec<[f32; 4]>, TruthImage) {
    let view = View::new(&camera(), W, H);
    let gpu_scene = GpuScene::new(ctx, scene).expect("upload");
    let image = ctx.render(scene, &gpu_scene, &view, options).expect("render");
    common::gpu::assert_clean(ctx, what);
    let truth = render_truth(scene, surfaces, &view, options.specular);
    let stats = compare_in(&image.pixels, &truth, scene.background, Levels::Srgb8);
    println!(
        "{what:60} covered {:6} (left as background {:3}), max {:6.2}/255, p99.9 {:5.2}/255, within 2/255 {:8.4} %",
        stats.covered,
        stats.missed,
        stats.max * 255.0,
        stats.p999 * 255.0,
        100.0 * stats.within_2_255
    );
    (stats, image.pixels, truth)
}

fn assert_within(stats: &ErrorStats, what: &str, min_covered: usize) {
    assert!(stats.covered >= min_covered, "{what}: the truth covers only {} pixels", stats.covered);
    assert!(
        stats.within_2_255 >= WITHIN,
        "{what}: only {:.3} % of covered pixels within 2/255 sRGB levels (max error {:.1}/255)",
        100.0 * stats.within_2_255,
        stats.max * 255.0
    );
}

/// (a) Base-colour textures (sRGB) on a lit plane: both filters, every wrap mode on both axes (and
/// a mixed pair), and a KHR_texture_transform (offset, rotation, scale). Tolerance: 2 levels on
/// 99.9 % (see the file's comment; bilinear weights at 8 sub-texel bits err by ≤ 1/512 of a texel
/// difference, under 1 level at the lit texels' brightness).
#[test]
fn textured_planes_match_the_truth_for_every_filter_wrap_mode_and_transform() {
    let ctx = common::gpu::context();
    let mut cases: Vec<(String, Sampler, DMat3)> = Vec::new();
    for filter in [Filter::Nearest, Filter::Linear] {
        for (s, t) in [
            (Wrap::Repeat, Wrap::Repeat),
            (Wrap::MirroredRepeat, Wrap::MirroredRepeat),
            (Wrap::ClampToEdge, Wrap::ClampToEdge),
            (Wrap::Repeat, Wrap::ClampToEdge),
        ] {
            cases.push((format!("{filter:?}, wrap {s:?}/{t:?}"), sampler(filter, s, t), DMat3::IDENTITY));
        }
    }
    // KHR_texture_transform: uv' = T · R · S · uv, offset (0.3, −0.2), rotation 0.4 rad, scale (1.5, 0.75).
    let transform =
        DMat3::from_translation(DVec2::new(0.3, -0.2)) * DMat3::from_angle(0.4) * DMat3::from_scale(DVec2::new(1.5, 0.75));
    for filter in [Filter::Nearest, Filter::Linear] {
        cases.push((
            format!("{filter:?}, KHR_texture_transform"),
            sampler(filter, Wrap::Repeat, Wrap::MirroredRepeat),
            transform,
        ));
    }
    let mut worst = 0.0f64;
    for (name, sampler, transform) in cases {
        let mut b = builder();
        let texture = b.texture(random_texture(1, ColorSpace::Srgb, sampler));
        let mut m = material(DVec3::new(0.9, 0.85, 0.8));
        m.inputs.base_color = Some(TextureRef { texture, tex_coord: 0, transform });
        let m = b.material(m);
        let surface = textured_plane(&mut b, m, [DVec4::ONE; 3]);
        b.light(point_light());
        let scene = b.build().expect("valid scene");
        let what = format!("textured plane, {name}");
        let (stats, _, _) = measure(&ctx, &scene, &[surface], &what);
        worst = worst.max(stats.max);
        assert_within(&stats, &what, (W * H) as usize);
    }
    println!("textured planes: worst max error {:.1}/255", worst * 255.0);
}

/// A 32 × 32 normal map of the smooth periodic bump field h = 0.5·sin(2πu)·sin(2πv) (linear
/// texels: (n + 1)/2 × 255 rounded, n the unit normal of h in tangent space, +Y towards the image
/// top).
fn bump_normal_map() -> Texture {
    let n = 32u32;
    let mut pixels = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (u, v) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            let tau = std::f64::consts::TAU;
            let dh_du = 0.5 * tau * (tau * u).cos() * (tau * v).sin();
            let dh_dv = 0.5 * tau * (tau * u).sin() * (tau * v).cos();
            // +Y is up the image, where v falls: ∂h/∂y = −∂h/∂v.
            let normal = DVec3::new(-dh_du, dh_dv, 1.0).normalize();
            let t = (normal + DVec3::ONE) * 0.5 * 255.0;
            pixels.extend([t.x.round() as u8, t.y.round() as u8, t.z.round() as u8, 255]);
        }
    }
    let sampler = sampler(Filter::Linear, Wrap::Repeat, Wrap::Repeat);
    Texture { name: "bumps".into(), width: n, height: n, pixels, color_space: ColorSpace::Linear, sampler }
}

/// (b) A normal-mapped plane: the truth perturbs the exact normal by the bilinearly sampled texel,
/// N′ = normalize(T·x + B·y + N·z), in f64. Tolerance: 2 levels on 99.9 % (a smooth map: neighbouring
/// texels differ little, so sub-texel weight rounding moves N′ by far under a level). Both methods
/// that light per pixel: deferred Phong (the G-buffer pass perturbs the normal) and forward.
#[test]
fn a_normal_mapped_plane_matches_the_analytic_perturbed_normal() {
    let ctx = common::gpu::context();
    let mut worst = 0.0f64;
    for (scale, method) in [(1.0, ShadingMethod::Phong), (0.6, ShadingMethod::Phong), (1.0, ShadingMethod::Forward)] {
        let mut b = builder();
        let texture = b.texture(bump_normal_map());
        let mut m = material(DVec3::new(0.7, 0.7, 0.7));
        m.ks = DVec3::splat(0.4);
        m.inputs.normal = Some((TextureRef::new(texture), scale));
        let m = b.material(m);
        let surface = textured_plane(&mut b, m, [DVec4::ONE; 3]);
        b.light(point_light());
        let scene = b.build().expect("valid scene");
        let what = format!("normal-mapped plane, scale {scale}, {method:?}");
        let options = RenderOptions { shading: Shading::All(method), ..RenderOptions::default() };
        let (stats, _, truth) = measure_with(&ctx, &scene, &[surface], &what, &options);
        // The map must change the image: against the flat plane's truth it is far off.
        let plain = Surface::Quad { origin: PLANE.0, a: PLANE.1, b: PLANE.2, material: m };
        let flat = render_truth(&scene, &[plain], &View::new(&camera(), W, H), RenderOptions::default().specular);
        let changed = truth
            .pixels
            .iter()
            .zip(&flat.pixels)
            .filter(|(a, b)| pixel_error_in(a.unwrap(), b.unwrap(), Levels::Srgb8) > 4.0 / 255.0)
            .count();
        assert!(changed > (W * H) as usize / 4, "{what}: the normal map changes only {changed} pixels of the truth");
        worst = worst.max(stats.max);
        assert_within(&stats, &what, (W * H) as usize);
    }
    println!("normal-mapped planes: worst max error {:.1}/255", worst * 255.0);
}

/// (c) An alpha-masked plane (an 8 × 8 checker of alpha 0 and 1, cutoff 0.5) at z = 0.3 over a second
/// plane of another colour: the GPU must show the front plane exactly where the truth does, except
/// within a pixel of a texel edge (where f32 rounding and sub-texel weights may move the cut by a
/// fraction of a pixel); every other pixel within 2 levels on 99.9 %.
#[test]
fn an_alpha_masked_plane_covers_what_the_truth_covers() {
    let ctx = common::gpu::context();
    for filter in [Filter::Nearest, Filter::Linear] {
        let mut b = builder();
        let pixels = (0..64).flat_map(|i| [255, 255, 255, if (i % 8 + i / 8) % 2 == 0 { 255 } else { 0 }]).collect();
        let texture = b.texture(Texture {
            name: "checker alpha".into(),
            width: 8,
            height: 8,
            pixels,
            color_space: ColorSpace::Srgb,
            sampler: sampler(filter, Wrap::Repeat, Wrap::Repeat),
        });
        let mut front = material(DVec3::new(0.9, 0.15, 0.1));
        front.inputs.base_color = Some(TextureRef::new(texture));
        front.inputs.alpha_mode = AlphaMode::Mask { cutoff: 0.5 };
        let front = b.material(front);
        let back = b.material(material(DVec3::new(0.1, 0.8, 0.2)));
        let (origin, a, bb) = PLANE;
        let lifted = origin + DVec3::new(0.0, 0.0, 0.3);
        b.quad(origin, a, bb, back);
        b.textured_quad(lifted, a, bb, UV, [DVec4::ONE; 3], front);
        b.light(point_light());
        let scene = b.build().expect("valid scene");
        let surfaces = [
            Surface::Quad { origin, a, b: bb, material: back },
            Surface::TexturedQuad { origin: lifted, a, b: bb, material: front, uv: UV, color: [DVec4::ONE; 3] },
        ];
        let what = format!("alpha-masked plane over a plane, {filter:?}");
        let (_, gpu, truth) = measure(&ctx, &scene, &surfaces, &what);
        // Which plane a pixel shows: the front is red, the back green (NaN is neither: infinite error below).
        let front_of = |c: DVec3| c.x > c.y;
        let truth_front: Vec<bool> = truth.pixels.iter().map(|p| front_of(p.expect("the planes fill the view"))).collect();
        let gpu_rgb = |i: usize| DVec3::new(gpu[i][0] as f64, gpu[i][1] as f64, gpu[i][2] as f64);
        let near_edge = |i: usize| {
            let (x, y) = ((i as u32 % W) as i64, (i as u32 / W) as i64);
            (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (x + dx, y + dy))).any(|(nx, ny)| {
                (0..W as i64).contains(&nx)
                    && (0..H as i64).contains(&ny)
                    && truth_front[(ny * W as i64 + nx) as usize] != truth_front[i]
            })
        };
        let (mut edge_pixels, mut edge_mismatches, mut errors) = (0, 0, Vec::new());
        let front_pixels = truth_front.iter().filter(|&&f| f).count();
        for (i, &shows_front) in truth_front.iter().enumerate() {
            let mismatch = front_of(gpu_rgb(i)) != shows_front;
            if near_edge(i) {
                edge_pixels += 1;
                edge_mismatches += mismatch as usize;
            } else {
                assert!(
                    !mismatch,
                    "{what}: pixel ({}, {}) shows the other plane, away from any texel edge",
                    i as u32 % W,
                    i as u32 / W
                );
                errors.push(pixel_error_in(gpu_rgb(i), truth.pixels[i].unwrap(), Levels::Srgb8));
            }
        }
        let within = errors.iter().filter(|&&e| e <= 2.0 / 255.0).count() as f64 / errors.len() as f64;
        // pixel_error_in is +Inf for a non-finite pixel, never NaN, so max keeps it.
        let max = errors.iter().fold(0.0f64, |m, &e| m.max(e));
        println!(
            "{what}: front {front_pixels} of {} pixels; {edge_mismatches} of {edge_pixels} edge pixels differ in coverage; \
             away from edges max {:.1}/255, within 2/255 {:.4} %",
            gpu.len(),
            max * 255.0,
            100.0 * within
        );
        assert!(
            front_pixels > gpu.len() / 4 && front_pixels < 3 * gpu.len() / 4,
            "{what}: the checker shows {front_pixels} front pixels"
        );
        assert!(
            within >= WITHIN,
            "{what}: only {:.3} % of pixels away from edges within 2/255 (max {:.1}/255)",
            100.0 * within,
            max * 255.0
        );
    }
}

/// (d) Emission: a plane with an emissive factor, a plane whose emissive texture (sRGB) scales it,
/// both lit as well; and ke on a sphere (128 segments; the truth is the exact sphere). Tolerance: 2
/// levels on 99.9 % of covered pixels (for the sphere, the tessellated silhouette lies inside the
/// true one by under 0.03 pixels, and its interpolated normals are within a fraction of a level).
#[test]
fn emission_from_factors_textures_and_on_a_sphere_matches_the_truth() {
    let ctx = common::gpu::context();
    // Factor only.
    {
        let mut b = builder();
        let mut m = material(DVec3::new(0.3, 0.3, 0.4));
        m.emissive = DVec3::new(0.4, 0.2, 0.05);
        let m = b.material(m);
        let surface = textured_plane(&mut b, m, [DVec4::ONE; 3]);
        b.light(point_light());
        let scene = b.build().expect("valid scene");
        let (stats, _, _) = measure(&ctx, &scene, &[surface], "emissive factor on a plane");
        assert_within(&stats, "emissive factor on a plane", (W * H) as usize);
    }
    // Factor × texture.
    {
        let mut b = builder();
        let texture = b.texture(random_texture(2, ColorSpace::Srgb, sampler(Filter::Linear, Wrap::Repeat, Wrap::Repeat)));
        let mut m = material(DVec3::new(0.2, 0.2, 0.2));
        m.emissive = DVec3::new(0.8, 0.7, 0.6);
        m.inputs.emissive = Some(TextureRef::new(texture));
        let m = b.material(m);
        let surface = textured_plane(&mut b, m, [DVec4::ONE; 3]);
        b.light(point_light());
        let scene = b.build().expect("valid scene");
        let (stats, _, _) = measure(&ctx, &scene, &[surface], "emissive texture on a plane");
        assert_within(&stats, "emissive texture on a plane", (W * H) as usize);
    }
    // ke on a sphere over the background.
    {
        let mut b = builder();
        let mut m = material(DVec3::new(0.3, 0.25, 0.2));
        m.emissive = DVec3::new(0.3, 0.1, 0.4);
        let m = b.material(m);
        let surface = uv_sphere(&mut b, DVec3::new(0.0, 0.0, 0.5), 0.5, 128, m);
        b.light(point_light());
        let scene = b.build().expect("valid scene");
        let (stats, _, _) = measure(&ctx, &scene, &[surface], "ke on a sphere");
        assert_within(&stats, "ke on a sphere", (W * H) as usize / 10);
    }
}

/// (e) Vertex colours (COLOR_0, affine over the plane so per-triangle interpolation equals the
/// truth's) multiplying kd and ka, with no texture; and on a 128-segment sphere, a colour smooth
/// over it (`sphere_color` of the normal) at the mesh's vertices against the truth's colour at the
/// exact hit. Tolerance: 2 levels on 99.9 %.
#[test]
fn vertex_colours_on_a_plane_and_a_sphere_match_the_truth() {
    let ctx = common::gpu::context();
    let mut b = builder();
    let m = b.material(material(DVec3::new(0.9, 0.9, 0.9)));
    // The fourth corner gets c₁ + c₂ − c₀ = (1, 0.3, 1).
    let color = [DVec4::new(0.3, 0.3, 0.3, 1.0), DVec4::new(1.0, 0.3, 0.3, 1.0), DVec4::new(0.3, 0.3, 1.0, 1.0)];
    let surface = textured_plane(&mut b, m, color);
    b.light(point_light());
    let scene = b.build().expect("valid scene");
    let (stats, _, truth) = measure(&ctx, &scene, &[surface], "vertex colours on a plane");
    // The colours must show: the truth's corners differ in hue.
    let (first, last) = (truth.pixels[0].unwrap(), truth.pixels[truth.pixels.len() - 1].unwrap());
    assert!(pixel_error_in(first, last, Levels::Srgb8) > 20.0 / 255.0, "the colours hardly change the truth: {first} vs {last}");
    assert_within(&stats, "vertex colours on a plane", (W * H) as usize);

    let mut b = builder();
    let m = b.material(material(DVec3::new(0.9, 0.9, 0.9)));
    let (center, radius) = (DVec3::new(0.0, 0.0, 0.5), 0.5);
    let color = [
        DVec4::new(0.55, 0.55, 0.55, 1.0),
        DVec4::new(0.4, -0.2, 0.0, 0.0),
        DVec4::new(0.0, 0.35, -0.2, 0.0),
        DVec4::new(-0.1, 0.0, 0.4, 0.0),
    ];
    uv_sphere(&mut b, center, radius, 128, m);
    b.light(point_light());
    let mut scene = b.build().expect("valid scene");
    scene.surface = scene
        .vertices
        .iter()
        .map(|v| {
            let c = sphere_color(&color, DVec3::from(v.normal.map(f64::from)));
            SurfaceVertex { color: c.as_vec4().to_array(), ..SurfaceVertex::default() }
        })
        .collect();
    let surface = Surface::ColouredSphere { center, radius, material: m, color };
    let (stats, _, _) = measure(&ctx, &scene, &[surface], "vertex colours on a sphere");
    assert_within(&stats, "vertex colours on a sphere", (W * H) as usize / 10);
}
