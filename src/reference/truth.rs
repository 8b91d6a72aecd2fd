//! The truth renderer: casts one f64 ray per pixel centre (the same rays the rasteriser samples, see
//! camera.rs) against analytic surfaces and evaluates the lighting equation with the exact position
//! and normal, and the material's textures, vertex colours, emission, alpha mask and normal map at
//! the exact surface point (material.rs, texture.rs). Threads with rayon, one row per task.

use super::lighting::f64 as eq;
use super::material::{self, SurfacePoint};
use crate::camera::View;
use crate::options::SpecularModel;
use crate::scene::builder::uv_tangent;
use crate::scene::Scene;
use glam::{DVec2, DVec3, DVec4};
use rayon::prelude::*;

/// An analytic surface with its material (index into the scene's materials).
#[derive(Clone, Copy, Debug)]
pub enum Surface {
    /// The parallelogram origin + u·a + v·b, u, v ∈ [0, 1], front face towards a × b.
    Quad { origin: DVec3, a: DVec3, b: DVec3, material: u32 },
    /// A [`Surface::Quad`] with texture coordinates and vertex colours given at origin, origin + a
    /// and origin + b (in that order) and affine over the quad, and the tangent frame of that uv
    /// mapping (`uv_tangent`): what `SceneBuilder::textured_quad` builds from the same arguments.
    TexturedQuad { origin: DVec3, a: DVec3, b: DVec3, material: u32, uv: [DVec2; 3], color: [DVec4; 3] },
    /// A sphere: its surface inputs are the defaults (uv 0, colour 1, no tangent).
    Sphere { center: DVec3, radius: f64, material: u32 },
    /// A sphere whose COLOR_0 is [`sphere_color`] of the unit normal (the other inputs the defaults).
    ColouredSphere { center: DVec3, radius: f64, material: u32, color: [DVec4; 4] },
}

/// A coloured sphere's COLOR_0 where its unit normal is `n`: c₀ + n.x·c₁ + n.y·c₂ + n.z·c₃, smooth over
/// the sphere, so a mesh that carries it at its vertices interpolates it closely.
pub fn sphere_color(color: &[DVec4; 4], n: DVec3) -> DVec4 {
    color[0] + n.x * color[1] + n.y * color[2] + n.z * color[3]
}

/// The hit of the ray o + t·d (t > 0) with the sphere: (t, outward unit normal).
fn sphere_hit(center: DVec3, radius: f64, o: DVec3, d: DVec3) -> Option<(f64, DVec3)> {
    let oc = o - center;
    let half_b = oc.dot(d);
    let c = oc.dot(oc) - radius * radius;
    let disc = half_b * half_b - c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let t = if -half_b - s > 0.0 { -half_b - s } else { -half_b + s };
    (t > 0.0).then(|| (t, (o + t * d - center) / radius))
}

/// A ray's hit: distance, outward unit normal, material and the interpolated surface inputs.
#[derive(Clone, Copy, Debug)]
struct Hit {
    t: f64,
    normal: DVec3,
    material: u32,
    point: SurfacePoint,
}

/// The hit of the ray o + t·d (t > 0) with the parallelogram: (t, unit a × b, quad coordinates).
fn quad_hit(origin: DVec3, a: DVec3, b: DVec3, o: DVec3, d: DVec3) -> Option<(f64, DVec3, DVec2)> {
    let n = a.cross(b);
    let denom = n.dot(d);
    if denom == 0.0 {
        return None;
    }
    let t = n.dot(origin - o) / denom;
    if t <= 0.0 {
        return None;
    }
    // Solve p − origin = u·a + v·b in the plane (via the dual basis).
    let rel = o + t * d - origin;
    let nn = n.dot(n);
    let u = rel.cross(b).dot(n) / nn;
    let v = a.cross(rel).dot(n) / nn;
    ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then(|| (t, n.normalize(), DVec2::new(u, v)))
}

impl Surface {
    /// Nearest hit along the ray with t > 0.
    fn intersect(&self, o: DVec3, d: DVec3) -> Option<Hit> {
        match *self {
            Surface::Quad { origin, a, b, material } => {
                quad_hit(origin, a, b, o, d).map(|(t, normal, _)| Hit { t, normal, material, point: SurfacePoint::default() })
            }
            Surface::TexturedQuad { origin, a, b, material, uv, color } => quad_hit(origin, a, b, o, d).map(|(t, normal, st)| {
                let point = SurfacePoint {
                    uv: uv[0] + st.x * (uv[1] - uv[0]) + st.y * (uv[2] - uv[0]),
                    color: color[0] + st.x * (color[1] - color[0]) + st.y * (color[2] - color[0]),
                    tangent: uv_tangent(a, b, uv),
                };
                Hit { t, normal, material, point }
            }),
            Surface::Sphere { center, radius, material } => {
                sphere_hit(center, radius, o, d).map(|(t, normal)| Hit { t, normal, material, point: SurfacePoint::default() })
            }
            Surface::ColouredSphere { center, radius, material, color } => sphere_hit(center, radius, o, d).map(|(t, normal)| {
                let point = SurfacePoint { color: sphere_color(&color, normal), ..SurfacePoint::default() };
                Hit { t, normal, material, point }
            }),
        }
    }
}

pub struct TruthImage {
    pub width: u32,
    pub height: u32,
    /// Linear RGB per pixel; None where no surface is hit.
    pub pixels: Vec<Option<DVec3>>,
}

/// Renders the exact image of `surfaces` lit by `scene`'s lights, ambient and materials.
/// Single-sided surfaces seen from behind are culled (as glTF and the rasteriser do); two-sided ones
/// are shaded with the normal flipped. A hit that its MASK material discards (alpha below the
/// cutoff) is passed through: the ray goes on to the next surface behind it.
pub fn render_truth(scene: &Scene, surfaces: &[Surface], view: &View, model: SpecularModel) -> TruthImage {
    let eye = view.eye();
    // World-space lights and materials in the reference's own structs, converted once.
    let lights: Vec<eq::Light> = scene.lights.iter().map(|l| eq::Light::camera_relative(l, DVec3::ZERO)).collect();
    let materials: Vec<eq::Material> = scene.materials.iter().map(eq::Material::from).collect();
    let forward = view.camera_to_world.transform_vector3(DVec3::NEG_Z).normalize();
    let rows: Vec<Vec<Option<DVec3>>> = (0..view.height)
        .into_par_iter()
        .map(|y| {
            (0..view.width)
                .map(|x| {
                    let (o, d) = view.pixel_ray(x, y);
                    let hits = || {
                        surfaces.iter().filter_map(move |s| s.intersect(o, d)).filter(move |h| {
                            let depth = (o + h.t * d - eye).dot(forward);
                            view.in_depth_range(depth)
                                && (h.normal.dot(d) < 0.0 || scene.materials[h.material as usize].two_sided)
                        })
                    };
                    let discarded = |h: &Hit| material::discards(scene, &scene.materials[h.material as usize], &h.point);
                    // The nearest hit; only where it is discarded are all hits sorted to find the next.
                    let hit = match hits().min_by(|a, b| a.t.total_cmp(&b.t)) {
                        Some(h) if discarded(&h) => {
                            let mut all: Vec<Hit> = hits().collect();
                            all.sort_by(|a, b| a.t.total_cmp(&b.t));
                            all.into_iter().find(|h| !discarded(h))
                        }
                        nearest => nearest,
                    };
                    hit.map(|h| {
                        let p = o + h.t * d;
                        let n = if h.normal.dot(d) > 0.0 { -h.normal } else { h.normal };
                        let m = &scene.materials[h.material as usize];
                        let n = material::shading_normal(scene, m, n, &h.point);
                        let shading = material::shading_material(scene, m, &materials[h.material as usize], &h.point);
                        eq::shade(&lights, &shading, scene.ambient, model, p, n, eye)
                    })
                })
                .collect()
        })
        .collect();
    TruthImage { width: view.width, height: view.height, pixels: rows.into_iter().flatten().collect() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::camera_to_world;
    use crate::scene::surface::{AlphaMode, ColorSpace, Filter, Sampler, Texture, TextureRef, Wrap};
    use crate::scene::{Camera, Light, LightKind, Material, Projection, SceneBuilder};

    /// Looking straight down −Z at [−1, 1]² from z = 5, orthographic, `n` × `n` pixels: pixel (x, y)
    /// sees world (x + ½)·2/n − 1, 1 − (y + ½)·2/n.
    fn top_view(n: u32) -> View {
        let camera = Camera {
            name: None,
            camera_to_world: camera_to_world(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y),
            projection: Projection::Orthographic { ymag: 1.0, znear: 0.1, zfar: 10.0 },
        };
        View::new(&camera, n, n)
    }

    /// Emits `ke`, reflects nothing.
    fn emitter(ke: DVec3) -> Material {
        Material { ka: DVec3::ZERO, kd: DVec3::ZERO, ks: DVec3::ZERO, emissive: ke, ..Material::default() }
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).abs().max_element() < 1e-12
    }

    const FULL: (DVec3, DVec3, DVec3) = (DVec3::new(-1.0, -1.0, 0.0), DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0));

    #[test]
    fn a_masked_hit_lets_the_ray_through_to_the_surface_behind() {
        for (front_alpha, want) in [(0.2, DVec3::new(0.0, 1.0, 0.0)), (0.8, DVec3::new(1.0, 0.0, 0.0))] {
            let mut b = SceneBuilder::new();
            let mut front = emitter(DVec3::X);
            front.inputs.alpha_mode = AlphaMode::Mask { cutoff: 0.5 };
            front.inputs.base_color_factor.w = front_alpha;
            let front = b.material(front);
            let back = b.material(emitter(DVec3::Y));
            let scene = b.build().unwrap();
            let (o, a, bb) = FULL;
            let surfaces = [
                Surface::Quad { origin: o + DVec3::Z, a, b: bb, material: front },
                Surface::Quad { origin: o, a, b: bb, material: back },
            ];
            let image = render_truth(&scene, &surfaces, &top_view(4), SpecularModel::BlinnPhong);
            assert!(image.pixels.iter().all(|p| p.is_some_and(|p| close(p, want))), "alpha {front_alpha}: {:?}", image.pixels[0]);
        }
    }

    #[test]
    fn textured_quad_multiplies_kd_and_ka_by_texture_and_vertex_colour_and_adds_ke() {
        // No lights, ambient 1: I = ke × emissive texel + ka × base texel × colour.
        let mut b = SceneBuilder::new().ambient(DVec3::ONE);
        // 2 × 1 sRGB texture, read NEAREST: left half texel 0, right half texel 1.
        let texture = b.texture(Texture {
            name: "two".into(),
            width: 2,
            height: 1,
            pixels: vec![128, 64, 255, 255, 255, 0, 32, 255],
            color_space: ColorSpace::Srgb,
            sampler: Sampler { mag: Filter::Nearest, wrap_s: Wrap::ClampToEdge, wrap_t: Wrap::ClampToEdge, ..Sampler::default() },
        });
        let mut m =
            Material { ka: DVec3::new(0.5, 1.0, 1.0), ks: DVec3::ZERO, emissive: DVec3::splat(0.25), ..Material::default() };
        m.inputs.base_color = Some(TextureRef::new(texture));
        m.inputs.emissive = Some(TextureRef::new(texture));
        let m = b.material(m);
        let scene = b.build().unwrap();
        // u = s (across), v = 1 − t; colour red grows with s, blue with t.
        let uv = [DVec2::new(0.0, 1.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 0.0)];
        let color = [DVec4::new(0.2, 1.0, 0.2, 1.0), DVec4::new(1.0, 1.0, 0.2, 1.0), DVec4::new(0.2, 1.0, 1.0, 1.0)];
        let (o, a, bb) = FULL;
        let surfaces = [Surface::TexturedQuad { origin: o, a, b: bb, material: m, uv, color }];
        let n = 8;
        let image = render_truth(&scene, &surfaces, &top_view(n), SpecularModel::BlinnPhong);
        let decode = |t: [u8; 3]| DVec3::from(t.map(|c| crate::reference::texture::srgb_decode(c as f64 / 255.0)));
        for (x, y) in [(1, 1), (6, 2), (3, 7)] {
            let (s, t) = ((x as f64 + 0.5) / n as f64, 1.0 - (y as f64 + 0.5) / n as f64);
            let texel = if s < 0.5 { decode([128, 64, 255]) } else { decode([255, 0, 32]) };
            let colour = DVec3::new(0.2 + 0.8 * s, 1.0, 0.2 + 0.8 * t);
            let want = 0.25 * texel + DVec3::new(0.5, 1.0, 1.0) * texel * colour;
            let got = image.pixels[(y * n + x) as usize].unwrap();
            assert!(close(got, want), "pixel ({x}, {y}): {got} vs {want}");
        }
    }

    #[test]
    fn a_normal_map_tilts_the_shading_normal_along_the_tangent_frame() {
        // A constant normal texel (x, y, z), kd = 1, lit from L = (0, 0.6, 0.8): I = N′·L. The uv
        // mapping of FULL with v = 1 − t gives T = +X, B = +Y (the image's top), so
        // N′ = normalize(scale·x, scale·y, z) in world space; a wrong bitangent sign flips N′.y.
        let texel = [200u8, 60, 180, 255];
        let c = DVec3::from([texel[0], texel[1], texel[2]].map(|t| 2.0 * t as f64 / 255.0 - 1.0));
        for scale in [1.0, 0.5] {
            let mut b = SceneBuilder::new();
            let texture = b.texture(Texture {
                name: "normal".into(),
                width: 1,
                height: 1,
                pixels: texel.to_vec(),
                color_space: ColorSpace::Linear,
                sampler: Sampler::default(),
            });
            let mut m = Material { ka: DVec3::ZERO, kd: DVec3::ONE, ks: DVec3::ZERO, ..Material::default() };
            m.inputs.normal = Some((TextureRef::new(texture), scale));
            let m = b.material(m);
            b.light(Light {
                name: None,
                kind: LightKind::Directional,
                position: DVec3::ZERO,
                direction: DVec3::new(0.0, -0.6, -0.8),
                intensity: DVec3::ONE,
                attenuation: crate::scene::Attenuation::Khr { range: None },
            });
            let scene = b.build().unwrap();
            let uv = [DVec2::new(0.0, 1.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 0.0)];
            let (o, a, bb) = FULL;
            let surfaces = [Surface::TexturedQuad { origin: o, a, b: bb, material: m, uv, color: [DVec4::ONE; 3] }];
            let image = render_truth(&scene, &surfaces, &top_view(2), SpecularModel::BlinnPhong);
            let n = DVec3::new(scale * c.x, scale * c.y, c.z).normalize();
            let want = n.dot(DVec3::new(0.0, 0.6, 0.8));
            let got = image.pixels[0].unwrap();
            assert!(close(got, DVec3::splat(want)), "scale {scale}: {got} vs {want}");
        }
    }
}
