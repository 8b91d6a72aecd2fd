//! Camera maths shared by the GPU path and the f64 reference, so both agree on what a pixel sees.
//!
//! Conventions: the camera looks down its local −Z with +Y up (glTF). Pixel (x, y) has its centre at
//! (x + ½, y + ½), y = 0 is the top row. Depth is reversed-Z (near → 1, far or infinity → 0) in a
//! D32_SFLOAT buffer, which keeps depth precision nearly constant with distance (Reed 2015).
//! Vulkan's NDC has +Y pointing down, so the projection flips Y.

use crate::scene::{Camera, Projection, Scene};
use glam::{DMat4, DVec3, DVec4};

/// A camera resolved for one image size: matrices in f64, converted to f32 only at upload.
#[derive(Clone, Debug)]
pub struct View {
    pub camera_to_world: DMat4,
    pub projection: Projection,
    pub width: u32,
    pub height: u32,
}

impl View {
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        View { camera_to_world: camera.camera_to_world, projection: camera.projection, width, height }
    }

    pub fn aspect(&self) -> f64 {
        self.width as f64 / self.height as f64
    }

    pub fn eye(&self) -> DVec3 {
        self.camera_to_world.w_axis.truncate()
    }

    pub fn world_to_camera(&self) -> DMat4 {
        self.camera_to_world.inverse()
    }

    /// Camera space → Vulkan clip space, reversed-Z, Y flipped.
    pub fn projection_matrix(&self) -> DMat4 {
        match self.projection {
            Projection::Perspective { yfov, znear, zfar } => {
                let f = 1.0 / (yfov / 2.0).tan();
                // depth = z_clip / w_clip with w_clip = −z: infinite far gives depth = znear / d,
                // a finite far gives depth = n(f − d) / (d (f − n)); both are 1 at the near plane.
                let (a, b) = match zfar {
                    None => (0.0, znear),
                    Some(zf) => (znear / (zf - znear), znear * zf / (zf - znear)),
                };
                DMat4::from_cols(
                    DVec4::new(f / self.aspect(), 0.0, 0.0, 0.0),
                    DVec4::new(0.0, -f, 0.0, 0.0),
                    DVec4::new(0.0, 0.0, a, -1.0),
                    DVec4::new(0.0, 0.0, b, 0.0),
                )
            }
            Projection::Orthographic { ymag, znear, zfar } => {
                let xmag = ymag * self.aspect();
                // depth = (far − d) / (far − near), d = −z.
                let r = 1.0 / (zfar - znear);
                DMat4::from_cols(
                    DVec4::new(1.0 / xmag, 0.0, 0.0, 0.0),
                    DVec4::new(0.0, -1.0 / ymag, 0.0, 0.0),
                    DVec4::new(0.0, 0.0, r, 0.0),
                    DVec4::new(0.0, 0.0, zfar * r, 1.0),
                )
            }
        }
    }

    /// The world-space ray through the centre of pixel (x, y): (origin, unit direction).
    pub fn pixel_ray(&self, x: u32, y: u32) -> (DVec3, DVec3) {
        let ndc_x = (x as f64 + 0.5) / self.width as f64 * 2.0 - 1.0;
        let ndc_y = (y as f64 + 0.5) / self.height as f64 * 2.0 - 1.0;
        let (origin, dir) = match self.projection {
            Projection::Perspective { yfov, .. } => {
                let t = (yfov / 2.0).tan();
                (DVec3::ZERO, DVec3::new(ndc_x * t * self.aspect(), -ndc_y * t, -1.0))
            }
            Projection::Orthographic { ymag, znear, .. } => {
                let xmag = ymag * self.aspect();
                (DVec3::new(ndc_x * xmag, -ndc_y * ymag, -znear), DVec3::NEG_Z)
            }
        };
        let m = self.camera_to_world;
        (m.transform_point3(origin), m.transform_vector3(dir).normalize())
    }

    /// Whether a camera-space distance along −Z lies inside the near/far range.
    pub fn in_depth_range(&self, d: f64) -> bool {
        match self.projection {
            Projection::Perspective { znear, zfar, .. } => d >= znear && zfar.is_none_or(|f| d <= f),
            Projection::Orthographic { znear, zfar, .. } => d >= znear && d <= zfar,
        }
    }
}

/// The vertical field of view of [`framing_camera`] (and of a batch job's camera pose by default).
pub const FRAMING_YFOV: f64 = 0.8;

/// A perspective camera that frames the scene's bounds: used when the scene has no camera.
pub fn framing_camera(scene: &Scene) -> Camera {
    let (lo, hi) = scene.bounds().unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)));
    let center = (lo + hi) / 2.0;
    let radius = ((hi - lo).length() / 2.0).max(1e-6);
    let yfov = FRAMING_YFOV;
    // Distance at which a sphere of `radius` fits the vertical field of view, plus a margin.
    let distance = radius / (yfov / 2.0).sin() * 1.05;
    let eye = center + DVec3::new(0.55, 0.45, 0.7).normalize() * distance;
    Camera {
        name: Some("framing camera".into()),
        camera_to_world: camera_to_world(eye, center, DVec3::Y),
        projection: Projection::Perspective { yfov, znear: (distance - radius).max(distance * 1e-3), zfar: None },
    }
}

/// The camera-to-world transform of a camera at `eye` looking at `target`, with `up` as near its +Y
/// as the view direction allows (right-handed, looking down the camera's −Z).
pub fn camera_to_world(eye: DVec3, target: DVec3, up: DVec3) -> DMat4 {
    DMat4::look_at_rh(eye, target, up).inverse()
}

/// A perspective camera at `eye` looking at `target` (vertical field of view `yfov` in radians, near
/// plane `znear`, no far plane), unnamed.
pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, yfov: f64, znear: f64) -> Camera {
    Camera {
        name: None,
        camera_to_world: camera_to_world(eye, target, up),
        projection: Projection::Perspective { yfov, znear, zfar: None },
    }
}
