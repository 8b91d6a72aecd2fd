//! AOVs against the f64 truth: every pixel-centre ray traced in f64 against the very triangles the
//! GPU rasterises (their f32 vertices), on a tilted plane and a tessellated sphere over a ground —
//! depth along the camera axis and world-space normals within 1e-5 relative, positions likewise,
//! mesh and material ids and coverage exactly, except on pixels whose ray passes within a hair of
//! a silhouette (where the rasteriser's and the f64 test's coverage decisions may differ).

mod common;

use exr::prelude::{ReadChannels, ReadLayers};
use glam::DVec3;
use illume::aov::{self, Aov, Layer, Samples};
use illume::camera::{look_at, View};
use illume::options::Named;
use illume::scene::builtin::{material, uv_sphere};
use illume::scene::{Material, SceneBuilder};
use illume::{FrameTargets, GpuScene, RenderOptions, Scene};

/// The nearest front-facing (or two-sided) triangle hit: (t, interpolated unit normal as shaded,
/// mesh index, material, the smallest barycentric coordinate — how far inside the triangle).
fn trace(scene: &Scene, o: DVec3, d: DVec3) -> Option<(f64, DVec3, u32, u32, f64)> {
    let v = |i: u32| {
        let v = &scene.vertices[i as usize];
        (DVec3::from(v.position.map(f64::from)), DVec3::from(v.normal.map(f64::from)), v.material)
    };
    let mut best: Option<(f64, DVec3, u32, u32, f64)> = None;
    for (mesh, range) in scene.meshes.iter().enumerate() {
        let first = range.first_index as usize;
        for tri in scene.indices[first..first + range.index_count as usize].chunks_exact(3) {
            let ((a, na, m), (b, nb, _), (c, nc, _)) = (v(tri[0]), v(tri[1]), v(tri[2]));
            let (e1, e2) = (b - a, c - a);
            let face = e1.cross(e2);
            let denom = face.dot(d);
            if denom == 0.0 {
                continue;
            }
            let t = face.dot(a - o) / denom;
            let p = o + t * d;
            let area = face.dot(face);
            let (u, w) = ((p - a).cross(e2).dot(face) / area, e1.cross(p - a).dot(face) / area);
            let bary = [1.0 - u - w, u, w];
            let inside = bary.iter().copied().fold(f64::INFINITY, f64::min);
            let front = denom < 0.0 || scene.materials[m as usize].two_sided;
            if t <= 0.0 || inside < 0.0 || !front || best.is_some_and(|b| b.0 <= t) {
                continue;
            }
            let n = (bary[0] * na + bary[1] * nb + bary[2] * nc).normalize();
            let n = if denom > 0.0 { -n } else { n };
            best = Some((t, n, mesh as u32, m, inside));
        }
    }
    best
}

fn f32s<'a>(layers: &'a [Layer], name: &str) -> Vec<&'a [f32]> {
    let layer = layers.iter().find(|l| l.name == name).unwrap_or_else(|| panic!("no {name} layer"));
    layer
        .channels
        .iter()
        .map(|(_, s)| match s {
            Samples::F32(v) => v.as_slice(),
            Samples::U32(_) => panic!("{name}: u32 samples"),
        })
        .collect()
}

fn u32s<'a>(layers: &'a [Layer], name: &str) -> &'a [u32] {
    match &layers.iter().find(|l| l.name == name).unwrap_or_else(|| panic!("no {name} layer")).channels[..] {
        [(_, Samples::U32(v))] => v,
        _ => panic!("{name}: not one u32 channel"),
    }
}

/// Renders every AOV of `scene` through `view` and checks each pixel against [`trace`].
fn check(name: &str, scene: &Scene, view: &View) {
    let ctx = common::gpu::context();
    let gpu = GpuScene::new(&ctx, scene).unwrap();
    let options = aov::frame_options(&RenderOptions::default(), Aov::ALL);
    let targets = FrameTargets::new(&ctx, view.width, view.height, options.layout).unwrap().with_mesh_ids(&ctx).unwrap();
    let out = ctx.render_into(scene, &gpu, view, &options, &targets).unwrap();
    common::gpu::assert_clean(&ctx, name);
    let layers = aov::layers(Aov::ALL, out.gbuffer.as_ref().expect("G-buffer read back"), view, scene).unwrap();
    let (depth, normal, position) = (f32s(&layers, "depth"), f32s(&layers, "normal"), f32s(&layers, "position"));
    let (albedo, coverage) = (f32s(&layers, "albedo"), f32s(&layers, "coverage"));
    let (mesh, material_ids) = (u32s(&layers, "mesh"), u32s(&layers, "material"));
    let forward = view.camera_to_world.transform_vector3(DVec3::NEG_Z).normalize();
    let eye = view.eye();
    let (mut covered, mut edge, mut worst_depth, mut worst_normal, mut worst_position) = (0, 0, 0.0f64, 0.0f64, 0.0f64);
    for y in 0..view.height {
        for x in 0..view.width {
            let i = (y * view.width + x) as usize;
            let (o, d) = view.pixel_ray(x, y);
            let hit = trace(scene, o, d);
            let gpu_covered = coverage[0][i] == 1.0;
            assert!(coverage[0][i] == 0.0 || gpu_covered, "{name}: coverage {} at ({x}, {y})", coverage[0][i]);
            // A ray within 1e-4 (barycentric) of a triangle's edge may land on either triangle, or
            // miss at a silhouette: ids and coverage are compared elsewhere.
            if hit.is_some_and(|h| h.4 < 1e-4) || (hit.is_none() && gpu_covered) {
                edge += 1;
                continue;
            }
            let Some((t, n, m, mat, _)) = hit else {
                assert!(!gpu_covered && mesh[i] == u32::MAX && material_ids[i] == u32::MAX, "{name}: ({x}, {y}) should be empty");
                assert!(depth[0][i] == f32::INFINITY && position.iter().all(|c| c[i] == 0.0), "{name}: empty ({x}, {y})");
                continue;
            };
            covered += 1;
            assert!(gpu_covered, "{name}: ({x}, {y}) should be covered");
            assert_eq!((mesh[i], material_ids[i]), (m, mat), "{name}: ids at ({x}, {y})");
            let kd = scene.materials[mat as usize].kd;
            assert!((0..3).all(|c| albedo[c][i] == kd[c] as f32), "{name}: albedo at ({x}, {y})");
            let p = o + t * d;
            let exact_depth = (p - eye).dot(forward);
            let values = [depth[0][i], normal[0][i], normal[1][i], normal[2][i], position[0][i], position[1][i], position[2][i]];
            assert!(values.iter().all(|v| v.is_finite()), "{name}: non-finite AOV at ({x}, {y})");
            worst_depth = worst_depth.max((depth[0][i] as f64 - exact_depth).abs() / exact_depth);
            let gn = DVec3::new(normal[0][i] as f64, normal[1][i] as f64, normal[2][i] as f64);
            worst_normal = worst_normal.max((gn - n).length());
            let gp = DVec3::new(position[0][i] as f64, position[1][i] as f64, position[2][i] as f64);
            worst_position = worst_position.max((gp - p).length() / (p - eye).length());
        }
    }
    println!("{name}: {covered} covered, {edge} on edges; relative error: depth {worst_depth:.2e}, normal {worst_normal:.2e}, position {worst_position:.2e}");
    assert!(covered > (view.width * view.height) as usize / 4, "{name}: only {covered} covered pixels");
    assert!(edge < (view.width * view.height) as usize / 20, "{name}: {edge} pixels on edges");
    assert!(worst_depth < 1e-5, "{name}: depth off by {worst_depth:e} (relative)");
    assert!(worst_normal < 1e-5, "{name}: normal off by {worst_normal:e}");
    assert!(worst_position < 1e-5, "{name}: position off by {worst_position:e} (relative)");
}

#[test]
fn aovs_of_a_tilted_plane_match_the_f64_truth() {
    let tilt = 0.4f64;
    let a = DVec3::new(6.0, 0.0, 0.0);
    let b = DVec3::new(0.0, 6.0 * tilt.cos(), 6.0 * tilt.sin());
    let mut builder = SceneBuilder::new();
    let m = builder.material(Material { kd: DVec3::new(0.8, 0.3, 0.1), ..Material::default() });
    builder.quad(DVec3::new(-3.0, -3.0 * tilt.cos(), -3.0 * tilt.sin()), a, b, m);
    let scene = builder.build().unwrap();
    let view = View::new(&look_at(DVec3::new(0.3, -1.0, 4.0), DVec3::ZERO, DVec3::Y, 0.9, 0.1), 96, 64);
    check("plane", &scene, &view);
}

#[test]
fn aovs_of_a_sphere_on_the_ground_match_the_f64_truth_with_mesh_and_material_ids() {
    let mut builder = SceneBuilder::new();
    let ground = builder.material(material(0.1, DVec3::new(0.2, 0.6, 0.2), 0.0, 1.0));
    let ball = builder.material(material(0.1, DVec3::new(0.9, 0.1, 0.1), 0.5, 40.0));
    builder.quad(DVec3::new(-4.0, 0.0, 4.0), DVec3::new(8.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -8.0), ground);
    uv_sphere(&mut builder, DVec3::new(0.0, 1.0, 0.0), 1.0, 24, ball);
    let scene = builder.build().unwrap();
    assert_eq!(scene.meshes.len(), 2);
    let view = View::new(&look_at(DVec3::new(0.5, 2.5, 5.0), DVec3::new(0.0, 0.7, 0.0), DVec3::Y, 0.8, 0.1), 80, 60);
    check("sphere on ground", &scene, &view);
}

#[test]
fn the_aov_frame_does_not_change_the_lit_image_and_exr_layers_read_back() {
    let ctx = common::gpu::context();
    let mut builder = SceneBuilder::new();
    let m = builder.material(Material::default());
    builder.quad(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), m);
    builder.light(illume::scene::builtin::directional_light(DVec3::new(0.0, 0.0, -1.0), 2.0));
    let scene = builder.build().unwrap();
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let view = View::new(&look_at(DVec3::new(0.0, 0.0, 3.0), DVec3::ZERO, DVec3::Y, 0.9, 0.1), 32, 24);
    let plain = RenderOptions { layout: aov::LAYOUT, ..Default::default() };
    let with = aov::frame_options(&plain, &[Aov::Depth, Aov::Mesh]);
    assert!(aov::frame_gives_aovs(&plain));
    let a = ctx.render(&scene, &gpu, &view, &plain).unwrap();
    let b = ctx.render(&scene, &gpu, &view, &with).unwrap();
    common::gpu::assert_clean(&ctx, "AOV frame");
    assert!(a.pixels == b.pixels, "reading the G-buffer and mesh ids back changed the lit image");
    let layers = aov::layers(&[Aov::Depth, Aov::Mesh], b.gbuffer.as_ref().unwrap(), &view, &scene).unwrap();
    let bytes = aov::encode_exr(32, 24, Some(&b.pixels), &layers.iter().collect::<Vec<_>>(), Default::default()).unwrap();
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .unwrap();
    let names: Vec<String> = image.layer_data.iter().map(|l| l.attributes.layer_name.as_ref().unwrap().to_string()).collect();
    assert_eq!(names, ["beauty", "depth", "mesh"]);
    let channel = |layer: usize, name: &str| {
        let l = &image.layer_data[layer];
        let c = l.channel_data.list.iter().find(|c| c.name.to_string() == name).unwrap();
        c.sample_data.clone()
    };
    let red: Vec<f32> = b.pixels.iter().map(|p| p[0]).collect();
    assert_eq!(channel(0, "R"), exr::prelude::FlatSamples::F32(red));
    assert_eq!(channel(2, "id"), exr::prelude::FlatSamples::U32(u32s(&layers, "mesh").to_vec()));
    assert_eq!(channel(1, "Z"), exr::prelude::FlatSamples::F32(f32s(&layers, "depth")[0].to_vec()));
}
