//! Camera maths shared by the GPU path and the f64 reference, so both agree on what a pixel sees.
//!
//! Conventions: the camera looks down its local −Z with +Y up (glTF). Pixel (x, y) has its centre at
//! (x + ½, y + ½), y = 0 is the top row. Depth is reversed-Z (near → 1, far or infinity → 0) in a
//! D32_SFLOAT buffer, which keeps depth precision nearly constant with distance (Reed 2015).
//! Vulkan's NDC has +Y pointing down, so the projection flips Y.

use crate::random::SplitMix64;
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

/// A 4×4 matrix as rows (row-major nested lists: `m[row][column]`), as NumPy reads it.
fn rows(m: DMat4) -> [[f64; 4]; 4] {
    m.transpose().to_cols_array_2d()
}

/// glTF/OpenGL camera axes (x right, y up, looking down −z) ↔ OpenCV's (x right, y down, looking
/// down +z): its own inverse.
const GL_TO_CV: DMat4 = DMat4::from_diagonal(DVec4::new(1.0, -1.0, -1.0, 1.0));

/// The camera an image was rendered through, in the conventions dataset tools read: what a batch
/// reports with each image (`"view"`), writes beside it (`camera-json`) and what Python's
/// `out.camera` is. Serialised with these field names; matrices are row-major nested lists.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ViewMetadata {
    /// The 3×3 intrinsics in OpenCV's pixel convention: origin at the top-left corner of the
    /// top-left pixel, x right, y down, pixel (u, v)'s centre at (u + ½, v + ½); a camera-space
    /// point (x, y, z) in OpenCV axes lands at (fx·x/z + cx, fy·y/z + cy). fx = fy =
    /// (height / 2) / tan(yfov / 2), cx = width / 2, cy = height / 2. None (null) for an
    /// orthographic camera, which has no pinhole intrinsics: there u = (x / xmag + 1) · width / 2
    /// and v = (y / ymag + 1) · height / 2 (OpenCV axes, xmag = ymag · width / height), which
    /// `projection` gives.
    #[serde(rename = "K")]
    pub k: Option<[[f64; 3]; 3]>,
    /// Camera → world, glTF/OpenGL camera axes (x right, y up, looking down −z).
    pub camera_to_world: [[f64; 4]; 4],
    /// World → camera, glTF/OpenGL camera axes.
    pub world_to_camera: [[f64; 4]; 4],
    /// Camera → world, OpenCV camera axes (x right, y down, looking down +z):
    /// `camera_to_world` × diag(1, −1, −1, 1).
    pub camera_to_world_cv: [[f64; 4]; 4],
    /// World → camera, OpenCV camera axes: diag(1, −1, −1, 1) × `world_to_camera`.
    pub world_to_camera_cv: [[f64; 4]; 4],
    /// The G-buffer pass's projection: glTF camera space → Vulkan clip space, reversed-Z (near → 1,
    /// far or infinity → 0), Y flipped ([`View::projection_matrix`]).
    pub projection: [[f64; 4]; 4],
    /// The near plane's distance along the view axis, scene units.
    pub near: f64,
    /// The far plane's distance; None (null) when it is at infinity.
    pub far: Option<f64>,
    pub width: u32,
    pub height: u32,
}

impl View {
    /// This view in the conventions of [`ViewMetadata`].
    pub fn metadata(&self) -> ViewMetadata {
        let to_world = self.camera_to_world;
        let to_camera = self.world_to_camera();
        let (k, near, far) = match self.projection {
            Projection::Perspective { yfov, znear, zfar } => {
                let f = self.height as f64 / 2.0 / (yfov / 2.0).tan();
                let (cx, cy) = (self.width as f64 / 2.0, self.height as f64 / 2.0);
                (Some([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]]), znear, zfar)
            }
            Projection::Orthographic { znear, zfar, .. } => (None, znear, Some(zfar)),
        };
        ViewMetadata {
            k,
            camera_to_world: rows(to_world),
            world_to_camera: rows(to_camera),
            camera_to_world_cv: rows(to_world * GL_TO_CV),
            world_to_camera_cv: rows(GL_TO_CV * to_camera),
            projection: rows(self.projection_matrix()),
            near,
            far,
            width: self.width,
            height: self.height,
        }
    }
}

/// Largest |x| or |y| in normalised device coordinates (1 = the image's edge) of a vertex in front
/// of the camera: 2^22. lavapipe's rasteriser drops or cuts triangles whose vertices project
/// beyond about 1.3e7 (a quad of half-extent 1e8 seen from 2 units loses half the image); its near
/// plane clipping is exact, so vertices behind the camera do not count.
pub const MAX_NDC: f64 = 4_194_304.0;

impl View {
    /// Refuses a view the GPU cannot render as the f64 maths says, with a one-line error naming the
    /// value: a vertex projecting more than [`MAX_NDC`] image half-widths from the centre, or a
    /// reversed-Z depth (znear / distance) below the smallest normal f32, which GPUs flush to 0,
    /// the far plane, so the surface disappears. (Positions beyond ±2^62 and a znear that is not a
    /// normal f32 are already refused by scene validation.)
    pub fn check_range(&self, scene: &Scene) -> crate::Result<()> {
        let to_camera = self.world_to_camera();
        let m = self.projection_matrix();
        let (sx, sy) = (m.x_axis.x.abs(), m.y_axis.y.abs());
        let tiny = f64::from(f32::MIN_POSITIVE);
        let mesh_of = |i: usize| {
            scene.meshes.iter().find(|r| (r.first_vertex as usize..(r.first_vertex + r.vertex_count) as usize).contains(&i))
        };
        let owner = |i: usize| mesh_of(i).map_or_else(|| format!("vertex {i}"), |r| format!("a vertex of {}", r.name));
        for (i, v) in scene.vertices.iter().enumerate() {
            let c = to_camera.transform_point3(DVec3::from(v.position.map(f64::from)));
            let d = -c.z;
            let (ndc, depth) = match self.projection {
                Projection::Perspective { znear, zfar, .. } => {
                    if !(d >= znear && zfar.is_none_or(|f| d <= f)) {
                        continue;
                    }
                    // depth = (a·z + b) / d; near the far plane a small depth is the far plane's.
                    let depth = (m.z_axis.z * c.z + m.w_axis.z) / d;
                    let checked = zfar.is_none_or(|f| d <= 0.5 * f);
                    ((c.x * sx).abs().max((c.y * sy).abs()) / d, if checked { depth } else { 1.0 })
                }
                Projection::Orthographic { znear, zfar, .. } => {
                    if !(d >= znear && d <= zfar) {
                        continue;
                    }
                    ((c.x * sx).abs().max((c.y * sy).abs()), 1.0)
                }
            };
            if ndc > MAX_NDC {
                return Err(crate::Error::Options(format!(
                    "{} projects {ndc:.2e} image half-widths from the centre of the view (it is {d:.2e} in front of the camera), beyond the {MAX_NDC:.1e} the rasteriser handles: move the camera back or split the mesh",
                    owner(i)
                )));
            }
            if depth < tiny {
                let Projection::Perspective { znear, .. } = self.projection else { continue };
                return Err(crate::Error::Options(format!(
                    "znear {:e} is too small for {}, {d:.2e} away: its depth znear/distance {depth:.2e} is below the smallest normal f32 (1.2e-38), which the GPU flushes to the far plane; use znear >= {:.1e}",
                    znear as f32,
                    owner(i),
                    2.0 * tiny * d
                )));
            }
        }
        Ok(())
    }
}

/// The vertical field of view of [`framing_camera`] (and of a batch job's camera pose by default).
pub const FRAMING_YFOV: f64 = 0.8;

/// A perspective camera that frames the scene's bounds: used when the scene has no camera.
pub fn framing_camera(scene: &Scene) -> Camera {
    framing(scene, DVec3::new(0.55, 0.45, 0.7).normalize(), "framing camera")
}

/// Camera `k` of `count` on a circle around the scene's bounds, `elevation` radians above the
/// horizontal plane through their centre (+Y up, as in glTF), looking at the centre from the
/// framing camera's distance: a batch job's `orbit`.
pub fn orbit_camera(scene: &Scene, k: u32, count: u32, elevation: f64) -> Camera {
    let azimuth = std::f64::consts::TAU * k as f64 / count.max(1) as f64;
    let (sin_e, cos_e) = elevation.sin_cos();
    framing(scene, DVec3::new(cos_e * azimuth.sin(), sin_e, cos_e * azimuth.cos()), &format!("orbit {k} of {count}"))
}

/// `camera: {"random": ...}`: `count` seeded random poses around the scene's bounds, as BlenderProc
/// and kubric sample them. Angles in degrees; each range `[lo, hi]` is sampled uniformly.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomPoses {
    pub count: u32,
    pub seed: u64,
    /// The eye's distance from the target in bounding-sphere radii (one of this and `radius_abs`).
    pub radius: Option<[f64; 2]>,
    /// The eye's distance from the target in scene units.
    pub radius_abs: Option<[f64; 2]>,
    /// Degrees above the horizontal plane through the target (+Y up), −90 to 90.
    pub elevation: [f64; 2],
    /// Degrees about +Y; 0 looks from +Z, 90 from +X (as `orbit`).
    pub azimuth: [f64; 2],
    /// The target is the bounds' centre plus a uniform offset in the cube ±`target_jitter` ×
    /// the bounding sphere's radius.
    #[serde(default)]
    pub target_jitter: f64,
    /// Vertical field of view in degrees, between 0 and 180.
    pub yfov: [f64; 2],
}

/// Pose `k` of `poses`: a generator started at `seed XOR (k × 0x9E3779B97F4A7C15)` draws, in this
/// order, the radius, elevation, azimuth, yfov and the target's x, y, z jitter (each
/// `lo + (hi − lo) × u`, u = the draw's top 53 bits / 2^53; jitter ranges ±target_jitter × R), all in
/// f64. The eye is at target + distance × (cos e sin a, sin e, cos e cos a), looking at the target.
pub fn random_camera(scene: &Scene, poses: &RandomPoses, k: u32) -> Camera {
    let (lo, hi) = scene.bounds().unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)));
    random_pose((lo + hi) / 2.0, ((hi - lo).length() / 2.0).max(1e-6), poses, k)
}

/// Pose `k` of `poses` around a bounding sphere of centre `center` and radius `r`.
fn random_pose(center: DVec3, r: f64, poses: &RandomPoses, k: u32) -> Camera {
    let mut rng = SplitMix64::new(poses.seed ^ u64::from(k).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let distance = match (poses.radius, poses.radius_abs) {
        (Some(radius), _) => rng.range(radius) * r,
        (None, Some(radius)) => rng.range(radius),
        (None, None) => rng.range([2.0, 2.0]) * r,
    };
    let elevation = rng.range(poses.elevation).to_radians();
    let azimuth = rng.range(poses.azimuth).to_radians();
    let yfov = rng.range(poses.yfov).to_radians();
    let j = poses.target_jitter * r;
    let target = center + DVec3::new(rng.range([-j, j]), rng.range([-j, j]), rng.range([-j, j]));
    let (sin_e, cos_e) = elevation.sin_cos();
    let direction = DVec3::new(cos_e * azimuth.sin(), sin_e, cos_e * azimuth.cos());
    let eye = target + direction * distance;
    let up = if direction.cross(DVec3::Y).length_squared() < 1e-12 { DVec3::Z } else { DVec3::Y };
    // The near plane in front of the bounds when the eye is outside them.
    let to_center = (center - eye).length();
    Camera {
        name: Some(format!("random {k} of {}", poses.count)),
        camera_to_world: camera_to_world(eye, target, up),
        projection: Projection::Perspective { yfov, znear: (to_center - r).max(distance * 1e-3), zfar: None },
    }
}

/// A camera looking at the centre of the scene's bounds from `direction` (unit), at the distance
/// where the bounding sphere fits the vertical field of view, plus a margin.
fn framing(scene: &Scene, direction: DVec3, name: &str) -> Camera {
    let (lo, hi) = scene.bounds().unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)));
    let center = (lo + hi) / 2.0;
    let radius = ((hi - lo).length() / 2.0).max(1e-6);
    let yfov = FRAMING_YFOV;
    let distance = radius / (yfov / 2.0).sin() * 1.05;
    let eye = center + direction * distance;
    // Straight up or down, +Y cannot be the camera's up: +Z is then.
    let up = if direction.cross(DVec3::Y).length_squared() < 1e-12 { DVec3::Z } else { DVec3::Y };
    Camera {
        name: Some(name.into()),
        camera_to_world: camera_to_world(eye, center, up),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera at (1, 2, 3) turned 90° about +Y (looking down world −X), 640×480, yfov 60°:
    /// K and the four matrices worked out by hand.
    #[test]
    fn metadata_k_and_axes_are_the_hand_computed_ones() {
        let rotation = DMat4::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let view = View {
            camera_to_world: DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0)) * rotation,
            projection: Projection::Perspective { yfov: 60f64.to_radians(), znear: 0.1, zfar: None },
            width: 640,
            height: 480,
        };
        let m = view.metadata();
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        // fx = fy = 240 / tan(30°) = 240·√3.
        let f = 240.0 * 3f64.sqrt();
        let k = m.k.expect("perspective");
        assert!(close(&k.concat(), &[f, 0.0, 320.0, 0.0, f, 240.0, 0.0, 0.0, 1.0]), "{k:?}");
        let c2w = [[0.0, 0.0, 1.0, 1.0], [0.0, 1.0, 0.0, 2.0], [-1.0, 0.0, 0.0, 3.0], [0.0, 0.0, 0.0, 1.0]];
        let c2w_cv = [[0.0, 0.0, -1.0, 1.0], [0.0, -1.0, 0.0, 2.0], [-1.0, 0.0, 0.0, 3.0], [0.0, 0.0, 0.0, 1.0]];
        let w2c_cv = [[0.0, 0.0, -1.0, 3.0], [0.0, -1.0, 0.0, 2.0], [-1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]];
        let w2c = [[0.0, 0.0, -1.0, 3.0], [0.0, 1.0, 0.0, -2.0], [1.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0]];
        assert!(close(&m.camera_to_world.concat(), &c2w.concat()), "{:?}", m.camera_to_world);
        assert!(close(&m.camera_to_world_cv.concat(), &c2w_cv.concat()), "{:?}", m.camera_to_world_cv);
        assert!(close(&m.world_to_camera_cv.concat(), &w2c_cv.concat()), "{:?}", m.world_to_camera_cv);
        assert!(close(&m.world_to_camera.concat(), &w2c.concat()), "{:?}", m.world_to_camera);
        // Row-major: the projection's w row is (0, 0, −1, 0).
        assert!(close(&m.projection[3], &[0.0, 0.0, -1.0, 0.0]), "{:?}", m.projection);
        assert_eq!((m.near, m.far, m.width, m.height), (0.1, None, 640, 480));
        let json = serde_json::to_value(&m).expect("serialises");
        for key in [
            "K",
            "camera_to_world",
            "world_to_camera",
            "camera_to_world_cv",
            "world_to_camera_cv",
            "projection",
            "near",
            "far",
            "width",
            "height",
        ] {
            assert!(json.get(key).is_some(), "{key} missing from {json}");
        }
        assert!(json["far"].is_null());
    }

    fn poses() -> RandomPoses {
        RandomPoses {
            count: 100,
            seed: 7,
            radius: Some([2.0, 4.0]),
            radius_abs: None,
            elevation: [10.0, 60.0],
            azimuth: [0.0, 360.0],
            target_jitter: 0.1,
            yfov: [30.0, 50.0],
        }
    }

    /// The published first output of SplitMix64 from state 0, and pose 0 of seed 7 around the unit
    /// sphere, worked out from the definition in `random_camera`'s comment by a separate
    /// implementation (Python integers, masked to 64 bits).
    #[test]
    fn random_pose_0_of_seed_7_is_the_hand_computed_one() {
        assert_eq!(SplitMix64::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let c = random_pose(DVec3::ZERO, 1.0, &poses(), 0);
        let eye = c.camera_to_world.w_axis.truncate();
        let expected = DVec3::new(-1.6036290281487113, 0.4726207361355471, 2.2099040543544275);
        assert!((eye - expected).length() < 1e-12, "{eye}");
        let target = DVec3::new(-0.009511620997706333, -0.05011369554345133, -0.006409399155425308);
        // The camera looks down −Z at the target, 2.7796594967825428 away.
        let forward = -c.camera_to_world.z_axis.truncate();
        assert!((eye + forward * 2.7796594967825428 - target).length() < 1e-12);
        let Projection::Perspective { yfov, .. } = c.projection else { panic!("perspective") };
        assert!((yfov - 0.7270798340574051).abs() < 1e-15, "{yfov}");
    }

    #[test]
    fn random_poses_lie_within_their_ranges() {
        let p = poses();
        for k in 0..1000 {
            let c = random_pose(DVec3::new(1.0, 2.0, 3.0), 0.5, &p, k);
            let Projection::Perspective { yfov, .. } = c.projection else { panic!("perspective") };
            assert!((30.0..=50.0).contains(&yfov.to_degrees()), "pose {k}: yfov {}", yfov.to_degrees());
            let back = c.camera_to_world.z_axis.truncate();
            let elevation = back.y.asin().to_degrees();
            assert!((10.0 - 1e-9..=60.0 + 1e-9).contains(&elevation), "pose {k}: elevation {elevation}");
            // The target is within 0.1 × 0.5 of the centre on each axis; the eye 1 to 2 from it.
            let d = (c.camera_to_world.w_axis.truncate() - DVec3::new(1.0, 2.0, 3.0)).length();
            let slack = 0.05 * 3f64.sqrt();
            assert!(d >= 1.0 - slack && d <= 2.0 + slack, "pose {k}: {d} from the centre");
        }
        assert_ne!(random_pose(DVec3::ZERO, 1.0, &p, 1).camera_to_world, random_pose(DVec3::ZERO, 1.0, &p, 0).camera_to_world);
    }
}
