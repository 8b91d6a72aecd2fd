//! The chart's built-in scenes. Each is made of analytic shapes (src/shapes.rs), so the same scene
//! exists twice: as a mesh at any tessellation for the GPU, and as exact surfaces for the f64 truth.
//! The truth therefore measures what a method *and* a tessellation cost in accuracy against the real
//! smooth surface, not against a finer mesh.

use crate::reference::Surface;
use crate::scene::{Attenuation, Camera, Light, LightKind, Material, Projection, SceneBuilder, SpotFalloff};
use crate::shapes::{grid_quad, uv_sphere};
use crate::Scene;
use glam::{DMat4, DVec3};

/// A built-in chart scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ChartScene {
    /// One glossy sphere (shininess 150) under a point light: a small, bright highlight that coarse
    /// per-vertex lighting misses.
    GlossySphere,
    /// A sphere resting on a ground quad under a spot light: the cone's edge on the ground is a
    /// feature no vertex may sit on, and the quad's coarse grid shows what flat and Gouraud lose on
    /// large flat polygons too.
    SphereOnGround,
}

/// One chart scene at one tessellation.
pub struct BuiltScene {
    pub scene: Scene,
    /// The exact surfaces the mesh approximates (for the truth).
    pub surfaces: Vec<Surface>,
    pub camera: Camera,
}

/// The kebab-case names are used on the command line, in the CSV and in the chart.
impl crate::options::Named for ChartScene {
    const ALL: &'static [Self] = &[ChartScene::GlossySphere, ChartScene::SphereOnGround];
    fn name(self) -> &'static str {
        match self {
            ChartScene::GlossySphere => "glossy-sphere",
            ChartScene::SphereOnGround => "sphere-on-ground",
        }
    }
    fn help(self) -> &'static str {
        match self {
            ChartScene::GlossySphere => "one glossy sphere under a point light",
            ChartScene::SphereOnGround => "a sphere on a ground quad under a spot light",
        }
    }
}

impl ChartScene {
    /// The scene with its spheres at `segments` around the equator (rings = segments / 2); the ground
    /// grid gets segments / 4 cells per side, so the triangle count grows with the same parameter.
    pub fn build(self, segments: u32) -> crate::Result<BuiltScene> {
        match self {
            ChartScene::GlossySphere => glossy_sphere(segments),
            ChartScene::SphereOnGround => sphere_on_ground(segments),
        }
    }
}

fn look_at(eye: DVec3, target: DVec3, yfov: f64) -> Camera {
    Camera {
        name: None,
        camera_to_world: DMat4::look_at_rh(eye, target, DVec3::Y).inverse(),
        projection: Projection::Perspective { yfov, znear: 0.1, zfar: None },
    }
}

fn glossy_sphere(segments: u32) -> crate::Result<BuiltScene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.02, 0.02, 0.05));
    let m = b.material(Material {
        name: Some("glossy red".into()),
        ka: DVec3::new(0.6, 0.3, 0.2),
        kd: DVec3::new(0.55, 0.25, 0.15),
        ks: DVec3::splat(0.4),
        shininess: 150.0,
        two_sided: false,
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
    let camera = look_at(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, 0.7);
    b.camera(camera.clone());
    Ok(BuiltScene { scene: b.build()?, surfaces: vec![sphere], camera })
}

fn sphere_on_ground(segments: u32) -> crate::Result<BuiltScene> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.08)).background(DVec3::new(0.02, 0.02, 0.05));
    let ball = b.material(Material {
        name: Some("blue plastic".into()),
        ka: DVec3::new(0.2, 0.3, 0.6),
        kd: DVec3::new(0.2, 0.3, 0.6),
        ks: DVec3::splat(0.5),
        shininess: 120.0,
        two_sided: false,
    });
    let floor = b.material(Material {
        name: Some("grey floor".into()),
        ka: DVec3::splat(0.5),
        kd: DVec3::splat(0.5),
        ks: DVec3::splat(0.25),
        shininess: 30.0,
        two_sided: false,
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
    let camera = look_at(DVec3::new(0.0, 3.0, 6.5), DVec3::new(0.0, 0.6, 0.0), 0.8);
    b.camera(camera.clone());
    Ok(BuiltScene { scene: b.build()?, surfaces: vec![sphere, ground], camera })
}
