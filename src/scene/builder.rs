//! Building scenes in code: the built-in test and benchmark scenes, and the tests' analytic planes.
//!
//! The builder applies the same invariants as the glTF loader ([`super::validate`]) when it finishes,
//! so a built scene and a loaded scene are interchangeable.

use super::{Camera, Light, Material, Scene, SurfaceVertex, Texture, Vertex};
use glam::{DVec2, DVec3, DVec4};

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
        // Once any vertex has surface inputs, every vertex has them (the arrays stay parallel).
        if !self.scene.surface.is_empty() {
            self.scene.surface.resize(self.scene.vertices.len(), SurfaceVertex::default());
        }
        self
    }

    /// Adds a texture and returns its index (for `TextureRef::new`).
    pub fn texture(&mut self, texture: Texture) -> u32 {
        self.scene.textures.push(texture);
        (self.scene.textures.len() - 1) as u32
    }

    /// A parallelogram like [`Self::quad`] with texture coordinates and vertex colours given at
    /// `origin`, `origin + a` and `origin + b` (in that order) and affine over the quad, so the
    /// fourth corner gets `uv[1] + uv[2] − uv[0]` (and the colour likewise): interpolated on either
    /// triangle they equal the truth's `Surface::TexturedQuad` with the same arguments everywhere.
    /// Both texture coordinate sets carry `uv`; the tangent is [`uv_tangent`]'s. The vertices
    /// before it get default surface inputs (uv 0, colour 1, no tangent), as do later plain meshes.
    pub fn textured_quad(
        &mut self,
        origin: DVec3,
        a: DVec3,
        b: DVec3,
        uv: [DVec2; 3],
        color: [DVec4; 3],
        material: u32,
    ) -> &mut Self {
        self.quad(origin, a, b, material);
        let n = self.scene.vertices.len();
        self.scene.surface.resize(n, SurfaceVertex::default());
        let tangent = uv_tangent(a, b, uv).as_vec4().to_array();
        // Corners in quad()'s order: origin, origin + a, origin + a + b, origin + b.
        let corner_uv = [uv[0], uv[1], uv[1] + uv[2] - uv[0], uv[2]];
        let corner_color = [color[0], color[1], color[1] + color[2] - color[0], color[2]];
        for (k, s) in self.scene.surface[n - 4..].iter_mut().enumerate() {
            let t = corner_uv[k].as_vec2().to_array();
            *s = SurfaceVertex { uv: [t, t], color: corner_color[k].as_vec4().to_array(), tangent };
        }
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

/// The tangent frame of the affine texture mapping of the parallelogram `origin + s·a + t·b` whose
/// texture coordinates are `uv[0]` at origin, `uv[1]` at origin + a and `uv[2]` at origin + b:
/// xyz = the unit world direction in which u grows (glTF's tangent), w = ±1 such that
/// B = cross(N, T)·w (N the unit a × b) points the way v *falls* — towards the top of the image,
/// since glTF's uv (0, 0) is the image's top-left corner and its normal textures are "+X right,
/// +Y up". Zero for a degenerate mapping (the uv triangle has no area).
pub fn uv_tangent(a: DVec3, b: DVec3, uv: [DVec2; 3]) -> DVec4 {
    let (e1, e2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = e1.perp_dot(e2);
    if det == 0.0 || !det.is_finite() {
        return DVec4::ZERO;
    }
    // The world-space derivatives ∂p/∂u and ∂p/∂v: the inverse of the 2 × 2 map (s, t) → uv.
    let dp_du = (a * e2.y - b * e1.y) / det;
    let dp_dv = (b * e1.x - a * e2.x) / det;
    let (n, t) = (a.cross(b).normalize(), dp_du.normalize());
    let w = if n.cross(t).dot(-dp_dv) >= 0.0 { 1.0 } else { -1.0 };
    t.extend(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_tangent_points_along_u_with_the_bitangent_towards_the_image_top() {
        let (a, b) = (DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 3.0, 0.0));
        // u along a, v against b (the image upright seen from +Z): B = Z × X = +Y = −∂p/∂v, w = +1.
        let t = uv_tangent(a, b, [DVec2::new(0.0, 1.0), DVec2::new(1.0, 1.0), DVec2::new(0.0, 0.0)]);
        assert!((t - DVec4::new(1.0, 0.0, 0.0, 1.0)).abs().max_element() < 1e-15, "{t}");
        // The image mirrored vertically (v along b): w = −1.
        let t = uv_tangent(a, b, [DVec2::ZERO, DVec2::X, DVec2::Y]);
        assert!((t - DVec4::new(1.0, 0.0, 0.0, -1.0)).abs().max_element() < 1e-15, "{t}");
        // u along b (rotated mapping): T = +Y.
        let t = uv_tangent(a, b, [DVec2::ZERO, DVec2::Y, DVec2::X]);
        assert!((t.truncate() - DVec3::Y).length() < 1e-15, "{t}");
        // A sheared, offset mapping: T must be the direction p moves in when u grows with v fixed.
        let uv = [DVec2::new(0.2, 0.1), DVec2::new(1.0, 0.3), DVec2::new(-0.1, 0.9)];
        let t = uv_tangent(a, b, uv);
        let (e1, e2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let st = glam::DMat2::from_cols(e1, e2).inverse() * DVec2::X;
        let dir = (a * st.x + b * st.y).normalize();
        assert!((t.truncate() - dir).length() < 1e-12, "{t} vs {dir}");
        assert_eq!(uv_tangent(a, b, [DVec2::ZERO, DVec2::X, DVec2::X * 2.0]), DVec4::ZERO);
    }

    #[test]
    fn textured_quad_fills_surface_inputs_for_every_vertex() {
        let mut b = SceneBuilder::new();
        let m = b.material(Material::default());
        b.quad(DVec3::ZERO, DVec3::X, DVec3::Y, m);
        let uv = [DVec2::new(0.0, 1.0), DVec2::new(2.0, 1.0), DVec2::new(0.0, -1.0)];
        let c = [DVec4::new(0.25, 0.25, 0.25, 1.0), DVec4::new(0.75, 0.25, 0.25, 1.0), DVec4::new(0.25, 0.25, 0.5, 0.5)];
        b.textured_quad(DVec3::ZERO, DVec3::X, DVec3::Y, uv, c, m);
        b.quad(DVec3::ZERO, DVec3::X, DVec3::Y, m);
        let scene = b.build().unwrap();
        assert_eq!(scene.surface.len(), scene.vertices.len());
        assert_eq!(scene.surface.len(), 12);
        for i in (0..4).chain(8..12) {
            assert_eq!(scene.surface[i], SurfaceVertex::default(), "vertex {i}");
        }
        let s = &scene.surface[4..8];
        assert_eq!(s[2].uv, [[2.0, -1.0]; 2], "the fourth corner is affine");
        assert_eq!(s[2].color, [0.75, 0.25, 0.5, 0.5]);
        assert_eq!(s[3].uv[0], [0.0, -1.0]);
        assert!(s.iter().all(|v| v.tangent == [1.0, 0.0, 0.0, 1.0]), "{s:?}");
    }
}
