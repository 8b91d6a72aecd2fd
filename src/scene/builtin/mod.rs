//! The built-in scenes: made in code from analytic shapes ([`uv_sphere`], [`grid_quad`]), so each
//! exists twice — as a mesh at any tessellation for the GPU, and as exact surfaces for the f64 truth
//! — and the truth measures what a method *and* a tessellation cost against the real smooth surface,
//! not against a finer mesh. The benchmarks, the chart and the tests all take their scenes from [`Builtin`]; the
//! stability suite builds its many small scenes from the same shapes and the constructors here.

mod shapes;

pub use shapes::{grid, grid_quad, grid_with_normals, uv_sphere};

use crate::camera::{look_at, View};
use crate::error::Result;
use crate::reference::Surface;
use crate::scene::{Attenuation, Camera, Light, LightKind, Material, Scene, SceneBuilder, SpotFalloff};
use glam::DVec3;

/// A built-in scene and its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// The benchmark scene: a ground plane with `spheres_per_side`² glossy spheres of `segments`
    /// segments, lit by `lights` local lights (two point lights for every spot light) with KHR
    /// attenuation and a range. The ranges shrink with the light count so that about
    /// [`LIGHTS_PER_POINT`] lights reach an average point: the "many small lights" workload tiled
    /// culling is for. The camera looks over the ground from one side.
    LightField { lights: usize, spheres_per_side: u32, segments: u32 },
    /// The `--shading auto` scene: a matte ground (grid of 32×32 cells), a matte sphere and a glossy
    /// sphere (both `segments` segments), a directional and a distant point light. Each mesh suits a
    /// different method; auto should find which.
    Auto { segments: u32 },
    /// One glossy sphere (shininess 150) under a point light: a small, bright highlight that coarse
    /// per-vertex lighting misses.
    GlossySphere { segments: u32 },
    /// A sphere resting on a ground quad under a spot light: the cone's edge on the ground is a
    /// feature no vertex may sit on, and the quad's coarse grid (segments / 4 cells per side, so the
    /// triangle count grows with the same parameter) shows what flat and Gouraud lose on large flat
    /// polygons too.
    SphereOnGround { segments: u32 },
}

/// A built-in scene, built: the scene, the exact surfaces its meshes approximate (for the truth) and
/// its camera.
pub struct BuiltScene {
    pub scene: Scene,
    pub surfaces: Vec<Surface>,
    pub camera: Camera,
}

impl BuiltScene {
    /// The camera resolved for a `width` × `height` image.
    pub fn view(&self, width: u32, height: u32) -> View {
        View::new(&self.camera, width, height)
    }
}

impl Builtin {
    /// Builds the scene. Spheres have `segments` around the equator (rings = segments / 2).
    pub fn build(&self) -> Result<BuiltScene> {
        match *self {
            Builtin::LightField { lights, spheres_per_side, segments } => light_field(lights, spheres_per_side, segments),
            Builtin::Auto { segments } => auto(segments),
            Builtin::GlossySphere { segments } => glossy_sphere(segments),
            Builtin::SphereOnGround { segments } => sphere_on_ground(segments),
        }
    }
}

/// A single-sided material with grey ambient and specular reflectances `ka` and `ks`.
pub fn material(ka: f64, kd: DVec3, ks: f64, shininess: f64) -> Material {
    Material {
        name: None,
        ka: DVec3::splat(ka),
        kd,
        ks: DVec3::splat(ks),
        shininess,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    }
}

/// A point light of grey `intensity`.
pub fn point_light(position: DVec3, intensity: f64, attenuation: Attenuation) -> Light {
    Light {
        name: None,
        kind: LightKind::Point,
        position,
        direction: DVec3::NEG_Z,
        intensity: DVec3::splat(intensity),
        attenuation,
    }
}

/// A directional light of grey `intensity` travelling along `travel` (normalised here).
pub fn directional_light(travel: DVec3, intensity: f64) -> Light {
    Light {
        name: None,
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: travel.normalize(),
        intensity: DVec3::splat(intensity),
        attenuation: Attenuation::Khr { range: None },
    }
}

/// Constant attenuation (kc = 1): the light's distance does not change its brightness.
pub const NO_FALLOFF: Attenuation = Attenuation::Polynomial { kc: 1.0, kl: 0.0, kq: 0.0 };

/// The classic shader hash `sin(x·12.9898 + k·78.233)·43758.5453`, before its fractional part is
/// taken: deterministic pseudo-random numbers without an RNG dependency, the same on every machine.
pub fn sine_hash(x: f64, k: f64) -> f64 {
    (x * 12.9898 + k * 78.233).sin() * 43_758.545_3
}

/// [`sine_hash`] of (i, k) mapped to [0, 1) by x − ⌊x⌋.
pub fn hash01(i: usize, k: u32) -> f64 {
    let x = sine_hash(i as f64, k as f64);
    x - x.floor()
}

/// Half the side of the light field's square ground.
const GROUND: f64 = 10.0;
/// The light field's target overlap: lights reaching an average point of the ground.
pub const LIGHTS_PER_POINT: f64 = 6.0;

fn light_field(lights: usize, spheres_per_side: u32, segments: u32) -> Result<BuiltScene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.03)).background(DVec3::new(0.01, 0.01, 0.02));
    let ground = b.material(Material {
        name: Some("ground".into()),
        ka: DVec3::splat(0.5),
        kd: DVec3::splat(0.55),
        ks: DVec3::splat(0.2),
        shininess: 40.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let glossy = b.material(Material {
        name: Some("glossy".into()),
        ka: DVec3::new(0.6, 0.3, 0.2),
        kd: DVec3::new(0.6, 0.3, 0.2),
        ks: DVec3::splat(0.5),
        shininess: 120.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let mut surfaces = vec![grid_quad(
        &mut b,
        DVec3::new(-GROUND, -GROUND, 0.0),
        DVec3::new(2.0 * GROUND, 0.0, 0.0),
        DVec3::new(0.0, 2.0 * GROUND, 0.0),
        1,
        ground,
    )];
    let n = spheres_per_side.max(1);
    for j in 0..n {
        for i in 0..n {
            let c = |k: u32| -GROUND * 0.8 + 1.6 * GROUND * (k as f64 + 0.5) / n as f64;
            let radius = 0.6 * GROUND / n as f64;
            surfaces.push(uv_sphere(&mut b, DVec3::new(c(i), c(j), radius), radius, segments, glossy));
        }
    }
    // Range r with π r² · lights ≈ LIGHTS_PER_POINT · ground area.
    let area = (2.0 * GROUND) * (2.0 * GROUND);
    let range = (LIGHTS_PER_POINT * area / (std::f64::consts::PI * lights.max(1) as f64)).sqrt();
    for i in 0..lights {
        let position = DVec3::new(
            GROUND * (2.0 * hash01(i, 1) - 1.0),
            GROUND * (2.0 * hash01(i, 2) - 1.0),
            0.2 + range * 0.4 * hash01(i, 3),
        );
        let color = DVec3::new(0.4 + 0.6 * hash01(i, 4), 0.4 + 0.6 * hash01(i, 5), 0.4 + 0.6 * hash01(i, 6));
        let kind = if i % 3 == 2 {
            LightKind::Spot { inner_cone: 0.4, outer_cone: 0.9, falloff: SpotFalloff::Smooth }
        } else {
            LightKind::Point
        };
        let direction = DVec3::new(hash01(i, 7) - 0.5, hash01(i, 8) - 0.5, -1.0).normalize();
        // Brighter lights for larger ranges, so every light count gives a similarly exposed image.
        let intensity = color * 0.12 * range * range / LIGHTS_PER_POINT;
        b.light(Light { name: None, kind, position, direction, intensity, attenuation: Attenuation::Khr { range: Some(range) } });
    }
    let eye = DVec3::new(0.0, -1.25 * GROUND, 0.75 * GROUND);
    let camera = Camera { name: Some("bench".into()), ..look_at(eye, DVec3::new(0.0, -0.1 * GROUND, 0.0), DVec3::Z, 0.9, 0.1) };
    Ok(BuiltScene { scene: b.build()?, surfaces, camera })
}

fn auto(segments: u32) -> Result<BuiltScene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.08)).background(DVec3::new(0.02, 0.02, 0.03));
    let matte = |c: DVec3| Material {
        name: None,
        ka: c,
        kd: c,
        ks: DVec3::ZERO,
        shininess: 1.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    };
    let ground = b.material(matte(DVec3::new(0.5, 0.5, 0.45)));
    let clay = b.material(matte(DVec3::new(0.3, 0.5, 0.7)));
    let glossy = b.material(Material {
        name: None,
        ka: DVec3::new(0.6, 0.2, 0.2),
        kd: DVec3::new(0.6, 0.2, 0.2),
        ks: DVec3::splat(0.6),
        shininess: 400.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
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
        ..look_at(DVec3::new(0.0, -6.0, 3.5), DVec3::new(0.0, 0.0, 0.7), DVec3::Z, 0.8, 0.1)
    };
    Ok(BuiltScene { scene: b.build()?, surfaces, camera })
}

fn glossy_sphere(segments: u32) -> Result<BuiltScene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.02, 0.02, 0.05));
    let m = b.material(Material {
        name: Some("glossy red".into()),
        ka: DVec3::new(0.6, 0.3, 0.2),
        kd: DVec3::new(0.55, 0.25, 0.15),
        ks: DVec3::splat(0.4),
        shininess: 150.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let sphere = uv_sphere(&mut b, DVec3::ZERO, 1.0, segments, m);
    // Up, right and in front of the sphere: the highlight sits inside the disc, off-centre, so it
    // falls between vertices at most tessellations rather than on a pole or seam.
    b.light(Light {
        name: Some("key".into()),
        kind: LightKind::Point,
        position: DVec3::new(2.0, 2.0, 3.0),
        direction: DVec3::NEG_Z,
        intensity: DVec3::splat(9.0),
        attenuation: Attenuation::Khr { range: None },
    });
    let camera = look_at(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, DVec3::Y, 0.7, 0.1);
    b.camera(camera.clone());
    Ok(BuiltScene { scene: b.build()?, surfaces: vec![sphere], camera })
}

fn sphere_on_ground(segments: u32) -> Result<BuiltScene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.08)).background(DVec3::new(0.02, 0.02, 0.05));
    let ball = b.material(Material {
        name: Some("blue plastic".into()),
        ka: DVec3::new(0.2, 0.3, 0.6),
        kd: DVec3::new(0.2, 0.3, 0.6),
        ks: DVec3::splat(0.5),
        shininess: 120.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let floor = b.material(Material {
        name: Some("grey floor".into()),
        ka: DVec3::splat(0.5),
        kd: DVec3::splat(0.5),
        ks: DVec3::splat(0.25),
        shininess: 30.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let sphere = uv_sphere(&mut b, DVec3::new(0.0, 1.0, 0.0), 1.0, segments, ball);
    // 8 × 8 at y = 0, facing +Y (a × b = +Y).
    let ground = grid_quad(
        &mut b,
        DVec3::new(-4.0, 0.0, 4.0),
        DVec3::new(8.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, -8.0),
        (segments / 4).max(1),
        floor,
    );
    let light_at = DVec3::new(1.5, 4.5, 2.5);
    let aim = DVec3::new(-0.3, 0.0, 0.0);
    b.light(Light {
        name: Some("spot".into()),
        kind: LightKind::Spot { inner_cone: 0.35, outer_cone: 0.5, falloff: SpotFalloff::Smooth },
        position: light_at,
        direction: (aim - light_at).normalize(),
        intensity: DVec3::splat(30.0),
        attenuation: Attenuation::Khr { range: None },
    });
    // A dim fill so the sphere's unlit side and the floor outside the cone are not black.
    b.light(Light {
        name: Some("fill".into()),
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: DVec3::new(0.5, -1.0, -0.3).normalize(),
        intensity: DVec3::splat(0.15),
        attenuation: Attenuation::Khr { range: None },
    });
    let camera = look_at(DVec3::new(0.0, 3.0, 6.5), DVec3::new(0.0, 0.6, 0.0), DVec3::Y, 0.8, 0.1);
    b.camera(camera.clone());
    Ok(BuiltScene { scene: b.build()?, surfaces: vec![sphere, ground], camera })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash01_is_the_sine_hash_above_its_floor() {
        for i in 0..1000 {
            for k in 1..9 {
                let x = (i as f64 * 12.9898 + k as f64 * 78.233).sin() * 43758.5453;
                let h = hash01(i, k);
                assert_eq!(h.to_bits(), (x - x.floor()).to_bits(), "i {i}, k {k}");
                assert!((0.0..1.0).contains(&h), "i {i}, k {k}: {h}");
            }
        }
    }
}
