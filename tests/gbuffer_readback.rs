//! Reads the G-buffer back: normals are unit length and positions match the analytic geometry (the
//! f64 ray–surface hit through each pixel centre), for every G-buffer layout.

mod common;

use glam::DVec3;
use illume::camera::{look_at, View};
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::gpu::interface::material_word;
use illume::scene::{Material, SceneBuilder};
use illume::{GpuScene, RenderOptions};

#[test]
fn gbuffer_normals_are_unit_and_positions_match_the_geometry() {
    let ctx = common::gpu::real_context();
    // A tilted quad: normal (0, −sin, cos) after rotating about X, so no component is trivially 0 or 1.
    let tilt = 0.4f64;
    let a = DVec3::new(6.0, 0.0, 0.0);
    let b = DVec3::new(0.0, 6.0 * tilt.cos(), 6.0 * tilt.sin());
    let origin = DVec3::new(-3.0, -3.0 * tilt.cos(), -3.0 * tilt.sin());
    let mut builder = SceneBuilder::new();
    let m = builder.material(Material::default());
    builder.quad(origin, a, b, m);
    let scene = builder.build().unwrap();
    let normal = a.cross(b).normalize();
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let eye = DVec3::new(0.3, -1.0, 4.0);
    let camera = look_at(eye, DVec3::ZERO, DVec3::Y, 0.8, 0.1);
    let (w, h) = (96, 64);
    let view = View::new(&camera, w, h);
    for position in [PositionEncoding::F32, PositionEncoding::F16, PositionEncoding::Depth] {
        for normal_enc in [NormalEncoding::F16, NormalEncoding::F32, NormalEncoding::Oct16] {
            let layout = GBufferLayout { position, normal: normal_enc };
            let options = RenderOptions { layout, read_gbuffer: illume::options::GBufferRead::Surfaces, ..Default::default() };
            let out = ctx.render(&scene, &gpu, &view, &options).unwrap();
            common::gpu::assert_clean(&ctx, "G-buffer readback");
            let g = out.gbuffer.expect("G-buffer requested");
            let (mut covered, mut max_len_err, mut max_angle, mut max_pos_rel) = (0, 0.0f64, 0.0f64, 0.0f64);
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    if !material_word::is_geometry(g.material[i]) {
                        continue;
                    }
                    covered += 1;
                    let n = DVec3::from(g.normal[i].map(f64::from));
                    max_len_err = max_len_err.max((n.length() - 1.0).abs());
                    max_angle = max_angle.max(n.normalize().dot(normal).clamp(-1.0, 1.0).acos().to_degrees());
                    // Exact hit of the pixel-centre ray with the plane, camera-relative.
                    let (o, d) = view.pixel_ray(x, y);
                    let t = normal.dot(origin - o) / normal.dot(d);
                    let exact = o + t * d - eye;
                    let p = DVec3::from(g.position[i].map(f64::from));
                    max_pos_rel = max_pos_rel.max((p - exact).length() / exact.length());
                }
            }
            println!("{layout:?}: covered {covered}, |n|−1 max {max_len_err:.2e}, angle max {max_angle:.4}°, position rel. error max {max_pos_rel:.2e}");
            assert!(covered > (w * h) as usize / 3, "{layout:?}: the quad covers only {covered} pixels");
            let (len_tol, angle_tol) = match normal_enc {
                NormalEncoding::F32 => (1e-6, 0.001),
                NormalEncoding::F16 => (2e-3, 0.05),
                NormalEncoding::Oct16 => (1e-6, 0.05),
            };
            assert!(max_len_err < len_tol, "{layout:?}: normal length off by {max_len_err}");
            assert!(max_angle < angle_tol, "{layout:?}: normal off by {max_angle}°");
            let pos_tol = if position == PositionEncoding::F16 { 2e-3 } else { 1e-5 };
            assert!(max_pos_rel < pos_tol, "{layout:?}: position off by {max_pos_rel} (relative)");
        }
    }
}
