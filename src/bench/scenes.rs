//! The benchmark scene: a ground plane with a grid of spheres, lit by many local lights spread over
//! it. Light ranges shrink with the light count so the average number of lights reaching a point stays
//! near [`LIGHTS_PER_POINT`]: the "many small lights" workload tiled culling is for. Without culling
//! every pixel still evaluates every light, which is what the brute-force and forward rows measure.

use crate::camera::View;
use crate::scene::{Attenuation, Camera, Light, LightKind, Material, Projection, Scene, SceneBuilder, SpotFalloff};
use crate::shapes::{grid_quad, uv_sphere};
use glam::{DMat4, DVec3};

/// Half the side of the square ground.
pub const GROUND: f64 = 10.0;
/// Target overlap: lights reaching an average point of the ground.
pub const LIGHTS_PER_POINT: f64 = 6.0;

/// A deterministic hash in [0, 1) (no RNG dependency; the same scene on every machine).
fn hash(i: usize, k: u32) -> f64 {
    let x = (i as f64 * 12.9898 + k as f64 * 78.233).sin() * 43_758.545_3;
    x - x.floor()
}

/// `spheres_per_side`² spheres of `segments` segments each, and `lights` local lights (two point
/// lights for every spot light) with KHR attenuation and a range.
pub fn light_field(lights: usize, spheres_per_side: u32, segments: u32) -> crate::error::Result<Scene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.03)).background(DVec3::new(0.01, 0.01, 0.02));
    let ground = b.material(Material {
        name: Some("ground".into()),
        ka: DVec3::splat(0.5),
        kd: DVec3::splat(0.55),
        ks: DVec3::splat(0.2),
        shininess: 40.0,
        two_sided: false,
    });
    let glossy = b.material(Material {
        name: Some("glossy".into()),
        ka: DVec3::new(0.6, 0.3, 0.2),
        kd: DVec3::new(0.6, 0.3, 0.2),
        ks: DVec3::splat(0.5),
        shininess: 120.0,
        two_sided: false,
    });
    grid_quad(
        &mut b,
        DVec3::new(-GROUND, -GROUND, 0.0),
        DVec3::new(2.0 * GROUND, 0.0, 0.0),
        DVec3::new(0.0, 2.0 * GROUND, 0.0),
        1,
        ground,
    );
    let n = spheres_per_side.max(1);
    for j in 0..n {
        for i in 0..n {
            let c = |k: u32| -GROUND * 0.8 + 1.6 * GROUND * (k as f64 + 0.5) / n as f64;
            let radius = 0.6 * GROUND / n as f64;
            uv_sphere(&mut b, DVec3::new(c(i), c(j), radius), radius, segments, glossy);
        }
    }
    // Range r with π r² · lights ≈ LIGHTS_PER_POINT · ground area.
    let area = (2.0 * GROUND) * (2.0 * GROUND);
    let range = (LIGHTS_PER_POINT * area / (std::f64::consts::PI * lights.max(1) as f64)).sqrt();
    for i in 0..lights {
        let position =
            DVec3::new(GROUND * (2.0 * hash(i, 1) - 1.0), GROUND * (2.0 * hash(i, 2) - 1.0), 0.2 + range * 0.4 * hash(i, 3));
        let color = DVec3::new(0.4 + 0.6 * hash(i, 4), 0.4 + 0.6 * hash(i, 5), 0.4 + 0.6 * hash(i, 6));
        let kind = if i % 3 == 2 {
            LightKind::Spot { inner_cone: 0.4, outer_cone: 0.9, falloff: SpotFalloff::Smooth }
        } else {
            LightKind::Point
        };
        let direction = DVec3::new(hash(i, 7) - 0.5, hash(i, 8) - 0.5, -1.0).normalize();
        // Brighter lights for larger ranges, so every light count gives a similarly exposed image.
        let intensity = color * 0.12 * range * range / LIGHTS_PER_POINT;
        b.light(Light { name: None, kind, position, direction, intensity, attenuation: Attenuation::Khr { range: Some(range) } });
    }
    b.build()
}

/// The camera looking over the ground from one side.
pub fn view(width: u32, height: u32) -> View {
    let eye = DVec3::new(0.0, -1.25 * GROUND, 0.75 * GROUND);
    let camera = Camera {
        name: Some("bench".into()),
        camera_to_world: DMat4::look_at_rh(eye, DVec3::new(0.0, -0.1 * GROUND, 0.0), DVec3::Z).inverse(),
        projection: Projection::Perspective { yfov: 0.9, znear: 0.1, zfar: None },
    };
    View::new(&camera, width, height)
}

/// The `--shading auto` scene, with its analytic surfaces for the truth: a matte ground (grid of
/// 32×32 cells), a matte sphere and a glossy sphere (both `segments` segments), a directional and a
/// distant point light. Each mesh suits a different method; auto should find which.
pub fn auto_scene(segments: u32) -> crate::error::Result<(Scene, Vec<crate::reference::Surface>, View)> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.08)).background(DVec3::new(0.02, 0.02, 0.03));
    let matte = |c: DVec3| Material { name: None, ka: c, kd: c, ks: DVec3::ZERO, shininess: 1.0, two_sided: false };
    let ground = b.material(matte(DVec3::new(0.5, 0.5, 0.45)));
    let clay = b.material(matte(DVec3::new(0.3, 0.5, 0.7)));
    let glossy = b.material(Material {
        name: None,
        ka: DVec3::new(0.6, 0.2, 0.2),
        kd: DVec3::new(0.6, 0.2, 0.2),
        ks: DVec3::splat(0.6),
        shininess: 400.0,
        two_sided: false,
    });
    let surfaces = vec![
        grid_quad(&mut b, DVec3::new(-4.0, -4.0, 0.0), DVec3::new(8.0, 0.0, 0.0), DVec3::new(0.0, 8.0, 0.0), 32, ground),
        uv_sphere(&mut b, DVec3::new(-1.3, 0.0, 1.0), 1.0, segments, clay),
        uv_sphere(&mut b, DVec3::new(1.3, 0.0, 1.0), 1.0, segments, glossy),
    ];
    for (i, name) in ["ground (matte grid)", "matte sphere", "glossy sphere"].iter().enumerate() {
        b.scene_mesh_name(i, name);
    }
    b.light(Light {
        name: None,
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: DVec3::new(-0.4, 0.5, -1.0).normalize(),
        intensity: DVec3::splat(0.6),
        attenuation: Attenuation::Khr { range: None },
    });
    b.light(Light {
        name: None,
        kind: LightKind::Point,
        position: DVec3::new(3.0, -4.0, 6.0),
        direction: DVec3::NEG_Z,
        intensity: DVec3::splat(20.0),
        attenuation: Attenuation::Khr { range: None },
    });
    let camera = Camera {
        name: Some("auto".into()),
        camera_to_world: DMat4::look_at_rh(DVec3::new(0.0, -6.0, 3.5), DVec3::new(0.0, 0.0, 0.7), DVec3::Z).inverse(),
        projection: Projection::Perspective { yfov: 0.8, znear: 0.1, zfar: None },
    };
    Ok((b.build()?, surfaces, View::new(&camera, 480, 320)))
}
