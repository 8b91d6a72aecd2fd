//! Flattening one mesh instance into the scene's world-space vertex and index arrays.

use super::accessors::{buffers_of, read_attribute, read_indices, read_vec3};
use super::animation::Deformation;
use super::conventions::label;
use super::files::Buffers;
use super::validate::{MAX_INDICES, MAX_VERTICES};
use super::{tangents, SurfaceVertex, Vertex};
use glam::{DMat3, DMat4, DVec3, DVec4};
use gltf::accessor::Dimensions;
use gltf::mesh::{Mode, Semantic};

/// Where a mesh instance goes, and how its glTF material indices map to scene material indices.
pub(crate) struct Target<'s> {
    pub vertices: &'s mut Vec<Vertex>,
    pub indices: &'s mut Vec<u32>,
    pub meshes: &'s mut Vec<super::MeshRange>,
    pub material_index: &'s mut dyn FnMut(Option<usize>) -> u32,
    /// What was skipped, one line each.
    pub warnings: &'s mut Vec<String>,
    /// The per-vertex surface inputs, parallel to `vertices`, when the scene needs them.
    pub surface: Option<&'s mut Vec<SurfaceVertex>>,
    /// Per scene material: the TEXCOORD set and texture transform its normal map reads (tangents
    /// are generated for its primitives that have no TANGENT).
    pub normal_maps: &'s [Option<(usize, DMat3)>],
}

/// Appends every primitive of `mesh`, transformed by the node's `world` matrix, its positions and
/// normals morphed and skinned in mesh space first by the pose's `deformation` (at rest too).
pub(crate) fn append_mesh(
    mesh: &gltf::Mesh<'_>,
    world: &DMat4,
    buffers: &Buffers,
    out: &mut Target<'_>,
    deformation: &Deformation,
) -> Result<(), String> {
    let linear = DMat3::from_mat4(*world);
    // Normals transform by the inverse-transpose so they stay perpendicular under non-uniform scale.
    let normal_matrix = Some(linear.inverse().transpose()).filter(|m| linear.determinant() != 0.0 && m.is_finite());
    // A mirroring transform turns counter-clockwise triangles clockwise; swapping two corners restores
    // the front-face convention.
    let mirrored = linear.determinant() < 0.0;
    for primitive in mesh.primitives() {
        let owner = format!("{} primitive {}", label("mesh", mesh.index(), mesh.name()), primitive.index());
        let mode = primitive.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            return Err(format!("{owner}: mode {mode:?} is not supported (triangles, strips and fans are)"));
        }
        // Data in a buffer with no uri that is not the GLB binary chunk: glTF-Validator resolves no
        // data for it and reports nothing, so neither is this an error; there is nothing to draw.
        let used = [primitive.get(&Semantic::Positions), primitive.get(&Semantic::Normals), primitive.indices()];
        if let Some(b) = used.iter().flatten().flat_map(buffers_of).find(|&b| !buffers.resolved(b)) {
            out.warnings
                .push(format!("{owner} is not drawn: its data is in buffer {b}, which has no uri and is not a GLB binary chunk"));
            continue;
        }
        // POSITION is optional in glTF 2.0 (an extension may supply the geometry): nothing to draw.
        let Some(position) = primitive.get(&Semantic::Positions) else {
            out.warnings.push(format!("{owner} is not drawn: it has no POSITION attribute"));
            continue;
        };
        let mut positions = read_vec3(&position, buffers, &format!("POSITION of {owner}"))?;
        let mut normals = match primitive.get(&Semantic::Normals) {
            Some(accessor) => Some(read_vec3(&accessor, buffers, &format!("NORMAL of {owner}"))?),
            None => None,
        };
        let skinned = deformation.apply(&primitive, buffers, &owner, &mut positions, normals.as_mut())?;
        let positions: Vec<DVec3> = positions.iter().map(|p| world.transform_point3(DVec3::from(p.map(f64::from)))).collect();
        if positions.iter().any(|p| !p.as_vec3().is_finite()) {
            return Err(format!("POSITION of {owner} is not finite after the node transform"));
        }
        // Positions first: they bound the vertex count before any index array is allocated.
        let mut triangles = triangles(&primitive, positions.len(), buffers, &owner)?;
        if mirrored {
            triangles.iter_mut().for_each(|t| t.swap(1, 2));
        }
        // The message names where the bad index is, not its value: the value is bytes of a file.
        if let Some(at) = triangles.iter().flatten().position(|&i| i as usize >= positions.len()) {
            return Err(format!(
                "{owner}: triangle {} has an index out of range (the primitive has {} vertices)",
                at / 3,
                positions.len()
            ));
        }
        let material = (out.material_index)(primitive.material().index());
        let (first_index, first_vertex) = (out.indices.len() as u32, out.vertices.len() as u32);
        let mut surface = match out.surface.is_some() {
            true => Some(surface_inputs(&primitive, positions.len(), &linear, skinned.as_deref(), buffers, &owner)?),
            false => None,
        };
        // Per vertex: (positions, world normals, triangles into them).
        let (mut positions, mut normals, mut triangles) = match normals {
            Some(normals) if normals.len() != positions.len() => {
                return Err(format!("{owner}: NORMAL has {} elements but POSITION has {}", normals.len(), positions.len()));
            }
            Some(normals) => {
                let world_normals: Vec<DVec3> = normals.iter().map(|n| transform_normal(normal_matrix, n)).collect();
                (positions, world_normals, triangles)
            }
            None => {
                // Face normals need a vertex per triangle corner: shared vertices would average them.
                // The surface inputs follow the corners.
                let corners: Vec<u32> = triangles.iter().flatten().copied().collect();
                if let Some((s, _)) = surface.as_mut() {
                    *s = corners.iter().map(|&i| s[i as usize]).collect();
                }
                let mut face_normals = Vec::with_capacity(corners.len());
                for t in &triangles {
                    let [a, b, c] = t.map(|i| positions[i as usize]);
                    face_normals.extend([(b - a).cross(c - a).normalize_or_zero(); 3]);
                }
                let corner_positions = corners.iter().map(|&i| positions[i as usize]).collect();
                let n = triangles.len() as u32;
                (corner_positions, face_normals, (0..n).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect())
            }
        };
        if let Some((s, has_tangents)) = surface.as_mut() {
            let normal_map = out.normal_maps.get(material as usize).copied().flatten();
            if let (Some((set, transform)), false) = (normal_map, *has_tangents) {
                tangents::generate(&mut positions, &mut normals, s, &mut triangles, set, transform);
            }
        }
        let base = reserve(out, positions.len(), 3 * triangles.len(), &owner)?;
        out.vertices.extend(positions.iter().zip(&normals).map(|(p, n)| vertex(*p, *n, material)));
        out.indices.extend(triangles.iter().flatten().map(|i| base + i));
        if let (Some(all), Some((s, _))) = (out.surface.as_deref_mut(), surface) {
            all.extend(s);
        }
        out.meshes.push(super::MeshRange {
            name: owner,
            first_index,
            index_count: out.indices.len() as u32 - first_index,
            first_vertex,
            vertex_count: out.vertices.len() as u32 - first_vertex,
        });
    }
    Ok(())
}

/// The primitive's TEXCOORD_0/1, COLOR_0 and TANGENT per vertex ([`SurfaceVertex::default`]'s
/// values where it has none), and whether it has TANGENT. Texture coordinates and colours are read
/// as float or normalised integers (glTF 2.0 §3.7.2.1; KHR_mesh_quantization); COLOR_0 is linear
/// RGB(A). Tangents are world space: xyz by the node's linear matrix, normalised, w times the
/// sign of its determinant (a mirroring node flips the bitangent). On a skinned primitive each
/// tangent goes first through its vertex's blended joint matrix (`skinned`, mesh space), as its
/// position does. Morph TANGENT targets are not read: a morphed mesh keeps its file's tangents.
fn surface_inputs(
    primitive: &gltf::Primitive<'_>,
    count: usize,
    linear: &DMat3,
    skinned: Option<&[DMat3]>,
    buffers: &Buffers,
    owner: &str,
) -> Result<(Vec<SurfaceVertex>, bool), String> {
    let mut out = vec![SurfaceVertex::default(); count];
    let read = |semantic: Semantic, allowed: &[Dimensions], fill: [f32; 4]| -> Result<Option<Vec<[f32; 4]>>, String> {
        let Some(accessor) = primitive.get(&semantic) else { return Ok(None) };
        let name = match semantic {
            Semantic::TexCoords(n) => format!("TEXCOORD_{n}"),
            Semantic::Colors(n) => format!("COLOR_{n}"),
            _ => "TANGENT".to_owned(),
        };
        let values = read_attribute(&accessor, allowed, fill, buffers, &format!("{name} of {owner}"))?;
        if values.len() != count {
            return Err(format!("{owner}: {name} has {} elements but POSITION has {count}", values.len()));
        }
        Ok(Some(values))
    };
    for set in 0..2 {
        if let Some(uv) = read(Semantic::TexCoords(set as u32), &[Dimensions::Vec2], [0.0; 4])? {
            out.iter_mut().zip(uv).for_each(|(s, [u, v, ..])| s.uv[set] = [u, v]);
        }
    }
    if let Some(colors) = read(Semantic::Colors(0), &[Dimensions::Vec3, Dimensions::Vec4], [1.0; 4])? {
        out.iter_mut().zip(colors).for_each(|(s, c)| s.color = c);
    }
    let tangents = read(Semantic::Tangents, &[Dimensions::Vec4], [0.0; 4])?;
    let has_tangents = tangents.is_some();
    if let Some(tangents) = tangents {
        for (v, (s, t)) in out.iter_mut().zip(tangents).enumerate() {
            let m = skinned.and_then(|b| b.get(v)).map_or(*linear, |b| *linear * *b);
            let sign = if m.determinant() < 0.0 { -1.0 } else { 1.0 };
            let t = DVec4::from(t.map(f64::from));
            let xyz = (m * t.truncate()).normalize_or_zero();
            s.tangent = xyz.extend(t.w * sign).as_vec4().to_array();
        }
    }
    Ok((out, has_tangents))
}

/// Reads the primitive's indices (or 0..vertex_count when it has none) and converts its mode to a
/// triangle list.
fn triangles(
    primitive: &gltf::Primitive<'_>,
    vertex_count: usize,
    buffers: &Buffers,
    owner: &str,
) -> Result<Vec<[u32; 3]>, String> {
    let indices = match primitive.indices() {
        Some(accessor) => read_indices(&accessor, buffers, &format!("indices of {owner}"))?,
        None => (0..u32::try_from(vertex_count).map_err(|_| format!("{owner}: too many vertices"))?).collect(),
    };
    to_triangle_list(primitive.mode(), &indices)
        .ok_or_else(|| format!("{owner}: {} indices do not form whole triangles", indices.len()))
}

/// glTF 2.0 §3.7.2.1: strip triangle i = (v_i, v_{i+1+i%2}, v_{i+2−i%2}); fan triangle i =
/// (v_{i+1}, v_{i+2}, v_0). Both keep the winding of the first triangle. None for a triangle list whose
/// length is not a multiple of 3.
pub(crate) fn to_triangle_list(mode: Mode, v: &[u32]) -> Option<Vec<[u32; 3]>> {
    let n = v.len();
    match mode {
        Mode::Triangles if n.is_multiple_of(3) => Some(v.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()),
        Mode::TriangleStrip => Some((0..n.saturating_sub(2)).map(|i| [v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]]).collect()),
        Mode::TriangleFan => Some((0..n.saturating_sub(2)).map(|i| [v[i + 1], v[i + 2], v[0]]).collect()),
        _ => None,
    }
}

/// World normal, normalised; [0,0,0] ("no usable normal") for a singular transform or a zero normal.
fn transform_normal(normal_matrix: Option<DMat3>, n: &[f32; 3]) -> DVec3 {
    normal_matrix.map_or(DVec3::ZERO, |m| (m * DVec3::from(n.map(f64::from))).normalize_or_zero())
}

fn vertex(position: DVec3, normal: DVec3, material: u32) -> Vertex {
    Vertex { position: position.as_vec3().to_array(), normal: normal.as_vec3().to_array(), material }
}

/// Guards the u32 index space and absurd sizes before growing the arrays; returns the base index.
fn reserve(out: &mut Target<'_>, vertices: usize, indices: usize, owner: &str) -> Result<u32, String> {
    let total_vertices = out.vertices.len() + vertices;
    let total_indices = out.indices.len() + indices;
    if total_vertices > MAX_VERTICES || total_indices > MAX_INDICES {
        return Err(format!("{owner}: the scene would exceed {MAX_VERTICES} vertices or {MAX_INDICES} indices"));
    }
    out.vertices.reserve(vertices);
    out.indices.reserve(indices);
    Ok(out.vertices.len() as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_the_first_triangles_winding() {
        let v = [10, 11, 12, 13, 14];
        assert_eq!(to_triangle_list(Mode::TriangleStrip, &v), Some(vec![[10, 11, 12], [11, 13, 12], [12, 13, 14]]));
        assert_eq!(to_triangle_list(Mode::TriangleFan, &v), Some(vec![[11, 12, 10], [12, 13, 10], [13, 14, 10]]));
        assert_eq!(to_triangle_list(Mode::TriangleStrip, &v[..2]), Some(vec![]));
        assert_eq!(to_triangle_list(Mode::Triangles, &v[..4]), None);
        assert_eq!(to_triangle_list(Mode::Triangles, &v[..3]), Some(vec![[10, 11, 12]]));
    }

    #[test]
    fn singular_transforms_give_zero_normals() {
        assert_eq!(transform_normal(None, &[0.0, 1.0, 0.0]), DVec3::ZERO);
        assert_eq!(transform_normal(Some(DMat3::IDENTITY), &[0.0, 0.0, 0.0]), DVec3::ZERO);
        let m = DMat3::from_diagonal(DVec3::new(2.0, 1.0, 1.0)).inverse().transpose();
        let n = transform_normal(Some(m), &[1.0, 1.0, 0.0]);
        assert!((n - DVec3::new(0.5, 1.0, 0.0).normalize()).length() < 1e-12);
    }
}
