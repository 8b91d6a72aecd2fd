//! The CPU-side scene: everything the renderer and the f64 reference need, already validated.
//!
//! A [`Scene`] is flattened: every glTF mesh primitive instance has been transformed to world space
//! (positions by the node's world matrix, normals by its inverse-transpose, in f64) and appended to one
//! vertex and one index array (each mesh a range of it), so every lighting method (flat, Gouraud,
//! Phong) reads the same world-space data from the same two buffers.
//!
//! Conventions for glTF extras are documented in `docs/scene-conventions.md` and implemented in
//! [`conventions`].

pub mod animation;
pub mod builder;
pub mod builtin;
pub mod conventions;
pub mod extensions;
pub mod files;
pub mod gltf_load;
pub mod images;
pub mod inspect;
pub mod materials;
pub mod overrides;
pub mod surface;
pub mod textures;
pub mod validate;

// Parts of the glTF loader, split by topic; `gltf_load` is the entry point.
mod accessors;
mod budgets;
mod cameras;
mod glb;
mod lenient;
mod lights;
mod meshes;
mod morph;
mod skin;
mod tangents;

use glam::{DMat4, DVec3};

pub use animation::{AnimationSelection, SceneTime};
pub use builder::SceneBuilder;
pub use files::{ImagePolicy, LoadOptions, PathPolicy};
pub use gltf_load::{load, load_from_slice, load_with};
pub use materials::MAX_SCENE_TEXTURES;
pub use surface::{AlphaMode, MaterialInputs, SurfaceVertex, Texture, TextureRef};

/// `text` (a name or URI from a file) safe to print on a terminal: control characters (ESC, CR,
/// BEL, ...) and the bidirectional overrides that reorder what follows them are shown as `\u{1b}`,
/// so a file cannot clear the screen, move the cursor or disguise a message.
pub fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    let hidden =
        |c: char| c.is_control() || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}');
    if !text.chars().any(hidden) {
        return text.into();
    }
    text.chars().map(|c| if hidden(c) { format!("\\u{{{:x}}}", c as u32) } else { c.to_string() }).collect::<String>().into()
}

/// One vertex as the GPU reads it (std430 / vertex-input layout: 28 bytes, tightly packed).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// World-space position.
    pub position: [f32; 3],
    /// World-space unit normal (the loader normalises; a zero vector marks "no usable normal").
    pub normal: [f32; 3],
    /// Index into [`Scene::materials`].
    pub material: u32,
}

// The surface lighting pass reads vertices as words at the offsets src/gpu/interface.rs defines.
const _: () = {
    use crate::gpu::interface::vertex;
    assert!(std::mem::size_of::<Vertex>() == 4 * vertex::WORDS as usize);
    assert!(std::mem::offset_of!(Vertex, position) == 4 * vertex::POSITION as usize);
    assert!(std::mem::offset_of!(Vertex, normal) == 4 * vertex::NORMAL as usize);
    assert!(std::mem::offset_of!(Vertex, material) == 4 * vertex::MATERIAL as usize);
};

/// Classic Phong/Blinn-Phong material parameters (linear RGB).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: Option<String>,
    pub ka: DVec3,
    pub kd: DVec3,
    pub ks: DVec3,
    /// Specular exponent n ≥ 0.
    pub shininess: f64,
    /// glTF `doubleSided`: back faces are shaded with the normal flipped towards the viewer.
    pub two_sided: bool,
    /// ke, the emitted radiance added as a constant term (emissiveFactor × KHR_materials_emissive_strength).
    pub emissive: DVec3,
    /// Textures, vertex colours and alpha (none for a material of factors alone).
    pub inputs: MaterialInputs,
}

impl Default for Material {
    /// The glTF default material (baseColor 1, metallic 1, roughness 1) mapped through the
    /// conventions: kd = 1, ks = 0.04, n = 2/α² − 2 = 0 for α = roughness² = 1, ka = kd.
    fn default() -> Self {
        conventions::material_from_pbr(DVec3::ONE, 1.0, 0.04 * DVec3::ONE, None)
    }
}

/// How a spotlight's intensity falls off with the angle to its axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpotFalloff {
    /// KHR_lights_punctual's smooth falloff between inner and outer cone angle.
    Smooth,
    /// The seed's (OpenGL 1.x) model: 0 outside the outer cone, else cos(angle)^exponent.
    Exponent(f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Point,
    /// Cone angles in radians, 0 ≤ inner ≤ outer ≤ π/2.
    Spot {
        inner_cone: f64,
        outer_cone: f64,
        falloff: SpotFalloff,
    },
    Directional,
}

/// Distance attenuation of point and spot lights (directional lights have none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attenuation {
    /// KHR_lights_punctual recommendation: max(min(1 − (d/range)⁴, 1), 0) / max(d², ε).
    Khr { range: Option<f64> },
    /// The seed's model: 1 / (kc + kl·d + kq·d²).
    Polynomial { kc: f64, kl: f64, kq: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub name: Option<String>,
    pub kind: LightKind,
    /// World-space position (unused for directional lights).
    pub position: DVec3,
    /// World-space unit direction the light travels (node −Z); unused for point lights.
    pub direction: DVec3,
    /// I_l = color × intensity, linear RGB.
    pub intensity: DVec3,
    pub attenuation: Attenuation,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians; `zfar` None = infinite.
    Perspective { yfov: f64, znear: f64, zfar: Option<f64> },
    /// Half height of the view volume (glTF `ymag`); the half width follows from the image aspect.
    Orthographic { ymag: f64, znear: f64, zfar: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: Option<String>,
    /// Camera-to-world transform (rigid: rotation + translation; scale removed). The camera looks down
    /// its local −Z with +Y up, as in glTF.
    pub camera_to_world: DMat4,
    pub projection: Projection,
}

/// A world-space axis-aligned box: (min, max).
pub type Bounds = (DVec3, DVec3);

/// The bounding box of `positions` (None when there are none).
pub fn bounds(positions: impl Iterator<Item = [f32; 3]>) -> Option<Bounds> {
    positions
        .map(|p| DVec3::from(p.map(f64::from)))
        .fold(None, |acc, p| Some(acc.map_or((p, p), |(lo, hi): Bounds| (lo.min(p), hi.max(p)))))
}

/// One mesh primitive instance's slice of the flattened arrays (what `--shading auto` decides for).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshRange {
    pub name: String,
    pub first_index: u32,
    pub index_count: u32,
    pub first_vertex: u32,
    pub vertex_count: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub vertices: Vec<Vertex>,
    /// Triangle list into `vertices`.
    pub indices: Vec<u32>,
    /// The mesh primitive instances, in order, covering `indices` and `vertices` without gaps.
    pub meshes: Vec<MeshRange>,
    /// Never empty: the glTF default material is appended when a primitive has none (or there are none).
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub cameras: Vec<Camera>,
    /// Ambient intensity I_a (linear RGB).
    pub ambient: DVec3,
    /// Colour of pixels with no geometry (linear RGB).
    pub background: DVec3,
    /// What the loader drew differently from the file, one line each (a light of unknown type
    /// skipped, a texture's factors used instead of its image): for the command line to print.
    pub warnings: Vec<String>,
    /// Per-vertex texture coordinates, colours and tangents, parallel to `vertices`; empty when no
    /// material needs them and no primitive has COLOR_0 (the untextured pipelines draw the scene).
    pub surface: Vec<SurfaceVertex>,
    /// The decoded textures materials refer to (`TextureRef::texture`).
    pub textures: Vec<Texture>,
}

impl Scene {
    /// The material mesh range `m` draws with (one per mesh primitive: its first vertex's).
    pub fn mesh_material(&self, m: &MeshRange) -> Option<&Material> {
        self.vertices.get(m.first_vertex as usize).and_then(|v| self.materials.get(v.material as usize))
    }

    /// Whether the scene draws with the material-input pipelines (textures, vertex colours, masks).
    pub fn has_surface_inputs(&self) -> bool {
        !self.surface.is_empty()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Axis-aligned bounds of all vertex positions (None for an empty scene).
    pub fn bounds(&self) -> Option<Bounds> {
        bounds(self.vertices.iter().map(|v| v.position))
    }

    /// Finds a camera by index ("0") or by name.
    pub fn find_camera(&self, key: &str) -> Option<&Camera> {
        if let Ok(i) = key.parse::<usize>() {
            return self.cameras.get(i);
        }
        self.cameras.iter().find(|c| c.name.as_deref() == Some(key))
    }
}
