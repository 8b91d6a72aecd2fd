//! The invariants every [`Scene`] must meet before it reaches the GPU or the f64 reference, whether
//! it was loaded from glTF or built in code. The loader checks most of them as it reads (to name the
//! glTF object at fault); this is the final, format-independent gate.

use super::{AlphaMode, Attenuation, LightKind, MeshRange, Projection, Scene, SpotFalloff};
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, PI};

/// Most vertices a scene may have: indices are u32, and beyond this the vertex buffer alone would be
/// 56 GiB, which no target GPU holds.
pub const MAX_VERTICES: usize = 1 << 31;
/// Most indices a scene may have (also keeps index byte sizes far from u32/usize overflow).
pub const MAX_INDICES: usize = 1 << 31;

/// Largest magnitude of a position coordinate (vertices, lights, cameras): 2^62 ≈ 4.6e18. The
/// shaders square camera-relative distances in f32; differences of coordinates within ±2^62 are at
/// most 2^63 per axis, so |d|² ≤ 3·2^126 stays below f32's largest value (3.4e38). Beyond it,
/// squared distances overflow and geometry and lights vanish from the image.
pub const MAX_COORDINATE: f64 = 4_611_686_018_427_387_904.0;

/// Whether every coordinate of `p` is within ±[`MAX_COORDINATE`] (false for NaN).
pub fn in_range(p: DVec3) -> bool {
    p.abs().max_element() <= MAX_COORDINATE
}

/// How far a light direction may be from unit length (f64 rounding of a normalised vector is ~1e-16).
const UNIT_TOLERANCE: f64 = 1e-9;

/// Checks `scene`; the error is one line naming the first broken invariant.
pub fn validate(scene: &Scene) -> Result<(), String> {
    if scene.vertices.len() > MAX_VERTICES || scene.indices.len() > MAX_INDICES {
        return Err(format!("more than {MAX_VERTICES} vertices or {MAX_INDICES} indices"));
    }
    if !scene.indices.len().is_multiple_of(3) {
        return Err(format!("{} indices do not form whole triangles", scene.indices.len()));
    }
    if scene.materials.is_empty() {
        return Err("the scene has no materials (it needs at least the default one)".into());
    }
    for (i, v) in scene.vertices.iter().enumerate() {
        if !v.position.iter().chain(&v.normal).all(|x| x.is_finite()) {
            return Err(format!("vertex {i}: position or normal is not finite"));
        }
        if !in_range(DVec3::from(v.position.map(f64::from))) {
            return Err(format!(
                "vertex {i}: a position coordinate is beyond ±2^62 (4.6e18), where f32 squared distances overflow"
            ));
        }
        if v.material as usize >= scene.materials.len() {
            return Err(format!(
                "vertex {i}: material {} out of range: scene has {} materials",
                v.material,
                scene.materials.len()
            ));
        }
    }
    if let Some(at) = scene.indices.iter().position(|&i| i as usize >= scene.vertices.len()) {
        return Err(format!("indices[{at}] is out of range: scene has {} vertices", scene.vertices.len()));
    }
    for m in &scene.meshes {
        let indices_end = m.first_index as u64 + m.index_count as u64;
        let vertices_end = m.first_vertex as u64 + m.vertex_count as u64;
        if indices_end > scene.indices.len() as u64 || vertices_end > scene.vertices.len() as u64 || m.index_count % 3 != 0 {
            return Err(format!("{}: its index or vertex range lies outside the scene's arrays", m.name));
        }
    }
    for (i, m) in scene.materials.iter().enumerate() {
        // kd before ka: ka defaults to kd, so a bad kd is reported as kd.
        let colours = [("kd", m.kd), ("ka", m.ka), ("ks", m.ks)];
        if let Some((key, _)) = colours.iter().find(|(_, c)| !non_negative(*c)) {
            return Err(format!("material {i}: {key} must be finite and >= 0"));
        }
        if !((m.shininess as f32).is_finite() && m.shininess >= 0.0) {
            return Err(format!("material {i}: shininess must be finite and >= 0"));
        }
        inputs(m, scene.textures.len()).map_err(|e| format!("material {i}: {e}"))?;
    }
    surface(scene)?;
    one_material_per_draw(scene)?;
    lighting(scene)?;
    for (i, c) in scene.cameras.iter().enumerate() {
        camera(c).map_err(|e| format!("camera {i}: {e}"))?;
    }
    Ok(())
}

/// A material's inputs: finite factors (emission, base colour, normal scale, alpha cutoff), each
/// texture reference in range of the scene's `textures` with TEXCOORD 0 or 1 and a finite transform.
fn inputs(m: &super::Material, textures: usize) -> Result<(), String> {
    let i = &m.inputs;
    if !non_negative(m.emissive) {
        return Err("emissive must be finite and >= 0".into());
    }
    if !(i.base_color_factor.as_vec4().is_finite() && i.base_color_factor.min_element() >= 0.0) {
        return Err("base colour factor must be finite and >= 0".into());
    }
    if let AlphaMode::Mask { cutoff } = i.alpha_mode {
        if !(cutoff as f32).is_finite() {
            return Err("alpha cutoff must be finite".into());
        }
    }
    let refs = [("base colour", i.base_color), ("emissive", i.emissive), ("normal", i.normal.map(|(r, _)| r))];
    for (slot, r) in refs.iter().filter_map(|(slot, r)| Some((slot, (*r)?))) {
        if r.texture as usize >= textures {
            return Err(format!("{slot} texture {} out of range: scene has {textures} textures", r.texture));
        }
        if r.tex_coord > 1 {
            return Err(format!("{slot} texture reads TEXCOORD_{} (only 0 and 1 exist)", r.tex_coord));
        }
        if !r.transform.as_mat3().is_finite() {
            return Err(format!("{slot} texture transform is not finite"));
        }
    }
    if i.normal.is_some_and(|(_, scale)| !(scale as f32).is_finite()) {
        return Err("normal texture scale must be finite".into());
    }
    Ok(())
}

/// `surface` empty or parallel to `vertices` and finite; every texture at least 1 × 1 with 4 bytes
/// (RGBA8) per pixel.
fn surface(scene: &Scene) -> Result<(), String> {
    if !scene.surface.is_empty() && scene.surface.len() != scene.vertices.len() {
        return Err(format!(
            "{} surface vertices for {} vertices (it must be empty or one per vertex)",
            scene.surface.len(),
            scene.vertices.len()
        ));
    }
    if let Some(at) =
        scene.surface.iter().position(|s| !s.uv.iter().flatten().chain(&s.color).chain(&s.tangent).all(|x| x.is_finite()))
    {
        return Err(format!("surface vertex {at}: a texture coordinate, colour or tangent is not finite"));
    }
    for (i, t) in scene.textures.iter().enumerate() {
        if t.width == 0 || t.height == 0 {
            return Err(format!("texture {i}: {} × {} pixels (it needs at least 1 × 1)", t.width, t.height));
        }
        if t.pixels.len() as u64 != 4 * u64::from(t.width) * u64::from(t.height) {
            return Err(format!("texture {i}: {} bytes for {} × {} RGBA8 pixels", t.pixels.len(), t.width, t.height));
        }
    }
    Ok(())
}

/// With surface inputs, every vertex a mesh range's indices reach has the same material (a scene
/// without mesh ranges is drawn as one). The material-input shaders index the `textures` array
/// with the material's texture index, carried per vertex; Vulkan allows such an index only where it
/// is dynamically uniform, the same for every invocation of a draw (one mesh range's draw), short
/// of descriptor indexing's non-uniform features. Loaded scenes meet it by construction: a glTF
/// primitive has one material.
fn one_material_per_draw(scene: &Scene) -> Result<(), String> {
    if scene.surface.is_empty() {
        return Ok(());
    }
    let whole = [MeshRange {
        name: "the scene (no mesh ranges: drawn as one)".into(),
        first_index: 0,
        index_count: scene.indices.len() as u32,
        first_vertex: 0,
        vertex_count: scene.vertices.len() as u32,
    }];
    let draws = if scene.meshes.is_empty() { &whole[..] } else { &scene.meshes[..] };
    for m in draws {
        // In range: validate checked the ranges and the index values before.
        let indices = &scene.indices[m.first_index as usize..][..m.index_count as usize];
        let mut materials = indices.iter().map(|&i| scene.vertices[i as usize].material);
        if let Some(first) = materials.next() {
            if let Some(other) = materials.find(|&x| x != first) {
                return Err(format!(
                    "{}: its vertices have materials {first} and {other}; with textures or vertex colours a mesh draws \
                     with one material (its texture index must be dynamically uniform)",
                    m.name
                ));
            }
        }
    }
    Ok(())
}

/// The part of [`validate`] that overrides can change: lights, ambient and background.
pub fn lighting(scene: &Scene) -> Result<(), String> {
    for (i, l) in scene.lights.iter().enumerate() {
        light(l).map_err(|e| format!("light {i}: {e}"))?;
    }
    if !non_negative(scene.ambient) || !non_negative(scene.background) {
        return Err("ambient and background must be finite and >= 0".into());
    }
    Ok(())
}

fn light(l: &super::Light) -> Result<(), String> {
    if !non_negative(l.intensity) {
        return Err("intensity must be finite and >= 0".into());
    }
    if !l.position.is_finite() {
        return Err("position is not finite".into());
    }
    if !in_range(l.position) {
        return Err(format!("position {} is beyond ±2^62 (4.6e18), where f32 squared distances overflow", l.position));
    }
    if l.kind != LightKind::Point && (!l.direction.is_finite() || (l.direction.length() - 1.0).abs() > UNIT_TOLERANCE) {
        return Err("direction is not a unit vector".into());
    }
    if let LightKind::Spot { inner_cone, outer_cone, falloff } = l.kind {
        if !(0.0 <= inner_cone && inner_cone <= outer_cone && outer_cone <= FRAC_PI_2) {
            return Err("cone angles must satisfy 0 <= inner <= outer <= pi/2".into());
        }
        if let SpotFalloff::Exponent(e) = falloff {
            if !((e as f32).is_finite() && e >= 0.0) {
                return Err("spot exponent must be finite (in f32) and >= 0".into());
            }
        }
    }
    match l.attenuation {
        Attenuation::Khr { range: Some(r) } if !(r.is_finite() && r > 0.0) => Err("range must be finite and > 0".into()),
        Attenuation::Polynomial { kc, kl, kq } if !(non_negative(DVec3::new(kc, kl, kq)) && kc + kl + kq > 0.0) => {
            Err("attenuation kc, kl, kq must be finite, >= 0 and not all zero".into())
        }
        _ => Ok(()),
    }
}

pub(crate) fn camera(c: &super::Camera) -> Result<(), String> {
    if !c.camera_to_world.is_finite() {
        return Err("camera_to_world is not finite".into());
    }
    let eye = c.camera_to_world.w_axis.truncate();
    if !in_range(eye) {
        return Err(format!("position {eye} is beyond ±2^62 (4.6e18), where f32 squared distances overflow"));
    }
    let znear = match c.projection {
        Projection::Perspective { znear, .. } => znear,
        Projection::Orthographic { .. } => f64::MAX,
    };
    // The projection puts znear in f32: below the smallest normal f32 it is flushed to 0 on GPUs
    // (depth = znear / distance = 0, the far plane), and every pixel is background.
    if znear > 0.0 && znear < f64::from(f32::MIN_POSITIVE) {
        return Err(format!("znear {:e} is below the smallest normal f32 (1.2e-38)", znear as f32));
    }
    let ok = match c.projection {
        Projection::Perspective { yfov, znear, zfar } => {
            yfov > 0.0 && yfov < PI && znear > 0.0 && znear.is_finite() && zfar.is_none_or(|f| f > znear && f.is_finite())
        }
        Projection::Orthographic { ymag, znear, zfar } => {
            ymag > 0.0 && ymag.is_finite() && znear >= 0.0 && zfar > znear && zfar.is_finite()
        }
    };
    match (ok, c.projection) {
        (true, _) => Ok(()),
        (false, Projection::Perspective { yfov, znear, zfar }) => Err(format!(
            "invalid perspective projection (yfov {yfov}, znear {znear}, zfar {}): needs 0 < yfov < pi, 0 < znear, znear < zfar, all finite",
            zfar.map_or("none".into(), |f| f.to_string())
        )),
        (false, Projection::Orthographic { ymag, znear, zfar }) => Err(format!(
            "invalid orthographic projection (ymag {ymag}, znear {znear}, zfar {zfar}): needs 0 < ymag, 0 <= znear < zfar, all finite"
        )),
    }
}

fn non_negative(c: DVec3) -> bool {
    // Finite in f32 too: the GPU sees f32, and 1e39 is finite in f64 but +Inf in f32.
    c.as_vec3().is_finite() && c.min_element() >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::surface::{ColorSpace, Sampler};
    use crate::scene::{Light, Material, Texture, TextureRef, Vertex};

    fn texture(width: u32, height: u32) -> Texture {
        let pixels = vec![0; 4 * (width * height) as usize];
        Texture { name: "t".into(), width, height, pixels, color_space: ColorSpace::Srgb, sampler: Sampler::default() }
    }

    fn scene() -> Scene {
        let v = |x: f32| Vertex { position: [x, 0.0, 0.0], normal: [0.0, 0.0, 1.0], material: 0 };
        Scene {
            vertices: vec![v(0.0), v(1.0), v(2.0)],
            indices: vec![0, 1, 2],
            meshes: vec![],
            materials: vec![Material::default()],
            lights: vec![Light {
                name: None,
                kind: LightKind::Directional,
                position: DVec3::ZERO,
                direction: DVec3::NEG_Z,
                intensity: DVec3::ONE,
                attenuation: Attenuation::Khr { range: None },
            }],
            cameras: vec![],
            ambient: DVec3::ZERO,
            background: DVec3::ZERO,
            warnings: vec![],
            surface: vec![],
            textures: vec![],
        }
    }

    #[test]
    fn accepts_a_good_scene_and_names_each_broken_invariant() {
        assert_eq!(validate(&scene()), Ok(()));
        type Breaker = fn(&mut Scene);
        let cases: [(Breaker, &str); 19] = [
            (|s| s.surface = vec![Default::default(); 2], "2 surface vertices for 3 vertices"),
            (
                |s| s.materials[0].inputs.base_color = Some(crate::scene::TextureRef::new(0)),
                "material 0: base colour texture 0 out of range",
            ),
            (
                |s| {
                    s.textures.push(texture(1, 1));
                    s.materials[0].inputs.emissive = Some(TextureRef { tex_coord: 2, ..TextureRef::new(0) });
                },
                "material 0: emissive texture reads TEXCOORD_2",
            ),
            (|s| s.textures.push(texture(0, 1)), "texture 0: 0 × 1 pixels"),
            (
                |s| {
                    let mut t = texture(2, 2);
                    t.pixels.pop();
                    s.textures.push(t);
                },
                "texture 0: 15 bytes for 2 × 2",
            ),
            (|s| s.materials[0].inputs.alpha_mode = AlphaMode::Mask { cutoff: f64::NAN }, "material 0: alpha cutoff"),
            (|s| s.materials[0].emissive.z = f64::INFINITY, "material 0: emissive"),
            (|s| s.vertices[2].position[1] = -3e38, "vertex 2: a position coordinate is beyond ±2^62"),
            (|s| s.lights[0].position.x = 1e19, "light 0: position"),
            (|s| s.materials[0].kd.y = 1e39, "material 0: kd"),
            (|s| s.indices[2] = 3, "indices[2] is out of range"),
            (|s| s.vertices[1].material = 1, "vertex 1: material 1 out of range"),
            (|s| s.vertices[0].normal[2] = f32::NAN, "vertex 0: position or normal is not finite"),
            (|s| s.materials.clear(), "no materials"),
            (|s| s.lights[0].direction = DVec3::new(0.0, 0.0, -2.0), "light 0: direction is not a unit vector"),
            (|s| s.lights[0].intensity.x = -1.0, "light 0: intensity"),
            (|s| s.indices.push(0), "whole triangles"),
            (
                |s| {
                    s.materials.push(Material::default());
                    s.vertices[2].material = 1;
                    s.surface = vec![Default::default(); 3];
                },
                "the scene (no mesh ranges: drawn as one): its vertices have materials 0 and 1;",
            ),
            (
                |s| {
                    s.materials.push(Material::default());
                    s.vertices[1].material = 1;
                    s.surface = vec![Default::default(); 3];
                    let range =
                        MeshRange { name: "mixed".into(), first_index: 0, index_count: 3, first_vertex: 0, vertex_count: 3 };
                    s.meshes = vec![range];
                },
                "mixed: its vertices have materials 0 and 1;",
            ),
        ];
        // Without surface inputs a mesh may mix materials: only the storage buffer of materials is indexed.
        let mut mixed = scene();
        mixed.materials.push(Material::default());
        mixed.vertices[2].material = 1;
        assert_eq!(validate(&mixed), Ok(()));
        for (break_it, expected) in cases {
            let mut s = scene();
            break_it(&mut s);
            let err = validate(&s).unwrap_err();
            assert!(err.contains(expected), "{err:?} should contain {expected:?}");
        }
    }
}
