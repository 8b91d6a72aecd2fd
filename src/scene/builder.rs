//! Building scenes in code: the built-in test and benchmark scenes, and the tests' analytic planes.
//!
//! The builder applies the same invariants as the glTF loader ([`super::validate`]) when it finishes,
//! so a built scene and a loaded scene are interchangeable.

use super::{Camera, Light, Material, Scene, Vertex};
use glam::DVec3;

#[derive(Default)]
pub struct SceneBuilder {
    scene: Scene,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            vertices: Vec::new(),
            indices: Vec::new(),
            meshes: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            cameras: Vec::new(),
            ambient: DVec3::ZERO,
            background: DVec3::ZERO,
            warnings: Vec::new(),
            surface: Vec::new(),
            textures: Vec::new(),
        }
    }
}

impl SceneBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn ambient(mut self, ambient: DVec3) -> Self {
        self.scene.ambient = ambient;
        self
    }

    pub fn background(mut self, background: DVec3) -> Self {
        self.scene.background = background;
        self
    }

    /// Adds a material and returns its index.
    pub fn material(&mut self, material: Material) -> u32 {
        self.scene.materials.push(material);
        (self.scene.materials.len() - 1) as u32
    }

    pub fn light(&mut self, light: Light) -> &mut Self {
        self.scene.lights.push(light);
        self
    }

    pub fn camera(&mut self, camera: Camera) -> &mut Self {
        self.scene.cameras.push(camera);
        self
    }

    /// Appends an indexed triangle mesh given in world space. `normals` must match `positions` in length.
    pub fn mesh(&mut self, positions: &[DVec3], normals: &[DVec3], indices: &[u32], material: u32) -> &mut Self {
        let base = self.scene.vertices.len() as u32;
        self.scene.meshes.push(super::MeshRange {
            name: format!("mesh {}", self.scene.meshes.len()),
            first_index: self.scene.indices.len() as u32,
            index_count: indices.len() as u32,
            first_vertex: base,
            vertex_count: positions.len() as u32,
        });
        for (p, n) in positions.iter().zip(normals) {
            self.scene.vertices.push(Vertex {
                position: p.as_vec3().to_array(),
                normal: n.normalize_or_zero().as_vec3().to_array(),
                material,
            });
        }
        self.scene.indices.extend(indices.iter().map(|i| base + i));
        self
    }

    /// A parallelogram `origin + u·a + v·b`, u, v ∈ [0, 1], as two triangles facing `a × b`.
    pub fn quad(&mut self, origin: DVec3, a: DVec3, b: DVec3, material: u32) -> &mut Self {
        let n = a.cross(b).normalize();
        let p = [origin, origin + a, origin + a + b, origin + b];
        self.mesh(&p, &[n; 4], &[0, 1, 2, 0, 2, 3], material)
    }

    /// Names mesh `index` (for `--explain` output and reports).
    pub fn scene_mesh_name(&mut self, index: usize, name: &str) -> &mut Self {
        if let Some(m) = self.scene.meshes.get_mut(index) {
            m.name = name.to_string();
        }
        self
    }

    pub fn build(self) -> crate::error::Result<Scene> {
        let mut scene = self.scene;
        if scene.materials.is_empty() {
            scene.materials.push(Material::default());
        }
        super::validate::validate(&scene).map_err(crate::error::Error::InvalidScene)?;
        Ok(scene)
    }
}
