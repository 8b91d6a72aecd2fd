//! MikkTSpace tangents for a normal-mapped primitive that has no TANGENT (glTF 2.0 §3.7.2.1: "When
//! tangents are not specified, client implementations SHOULD calculate tangents using default
//! MikkTSpace algorithms with the specified vertex positions, normals, and texture coordinates
//! associated with the normal texture").

use super::SurfaceVertex;
use glam::{DMat3, DVec2, DVec3};

/// One primitive's world-space triangles, read by MikkTSpace corner by corner.
struct Corners<'a> {
    positions: &'a [DVec3],
    normals: &'a [DVec3],
    uvs: Vec<DVec2>,
    triangles: &'a [[u32; 3]],
    /// The tangent MikkTSpace gives each corner (3 per triangle).
    out: Vec<[f32; 4]>,
}

impl mikktspace::Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.triangles.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.positions[self.triangles[face][vert] as usize].as_vec3().to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.triangles[face][vert] as usize].as_vec3().to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs[self.triangles[face][vert] as usize].as_vec2().to_array()
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.out[3 * face + vert] = tangent;
    }
}

/// Fills `surface[i].tangent` for the primitive's vertices from MikkTSpace, on the world-space
/// positions and normals and the uv the normal map samples (TEXCOORD_`set` through its texture
/// transform, so that the tangent follows the texture's axes). Where the corners that share a
/// vertex get different tangents (a uv seam, a mirrored half), the vertex is split: a copy with
/// the other tangent is appended and those corners index it. A primitive MikkTSpace cannot handle
/// (no area, no uv variation) keeps tangents 0, which draws the unperturbed normal.
pub(crate) fn generate(
    positions: &mut Vec<DVec3>,
    normals: &mut Vec<DVec3>,
    surface: &mut Vec<SurfaceVertex>,
    triangles: &mut [[u32; 3]],
    set: usize,
    transform: DMat3,
) {
    let uvs = surface.iter().map(|s| transform.transform_point2(DVec2::from(s.uv[set].map(f64::from)))).collect();
    // Only triangles with area go to MikkTSpace: the crate indexes out of bounds on some degenerate
    // ones (a repeated corner, all corners at one point), and they are not drawn anyway.
    let drawn: Vec<usize> = (0..triangles.len()).filter(|&t| has_area(positions, triangles[t])).collect();
    let faces: Vec<[u32; 3]> = drawn.iter().map(|&t| triangles[t]).collect();
    let mut corners = Corners { positions, normals, uvs, triangles: &faces, out: vec![[0.0; 4]; 3 * faces.len()] };
    // A backstop for inputs the filter above does not foresee: a panic in MikkTSpace leaves the
    // tangents 0 (the unperturbed normal is drawn) rather than ending the process.
    let generated = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| mikktspace::generate_tangents(&mut corners)));
    if !matches!(generated, Ok(true)) {
        return;
    }
    let out = corners.out;
    let mut assigned = vec![false; positions.len()];
    let mut copies: std::collections::HashMap<(u32, [u32; 4]), u32> = Default::default();
    let drawn_corners = drawn.iter().flat_map(|&t| (0..3).map(move |v| (t, v)));
    for (k, (t, v)) in drawn_corners.enumerate() {
        let corner = &mut triangles[t][v];
        let i = *corner as usize;
        let tangent = out[k];
        if !assigned[i] {
            assigned[i] = true;
            surface[i].tangent = tangent;
            continue;
        }
        if surface[i].tangent == tangent {
            continue;
        }
        *corner = *copies.entry((*corner, tangent.map(f32::to_bits))).or_insert_with(|| {
            positions.push(positions[i]);
            normals.push(normals[i]);
            surface.push(SurfaceVertex { tangent, ..surface[i] });
            positions.len() as u32 - 1
        });
    }
}

/// Whether triangle `t` has three distinct corners spanning a non-zero area (in f32, as MikkTSpace
/// reads the positions).
fn has_area(positions: &[DVec3], t: [u32; 3]) -> bool {
    let [a, b, c] = t.map(|i| positions[i as usize].as_vec3());
    let area = (b - a).cross(c - a).length_squared();
    t[0] != t[1] && t[1] != t[2] && t[0] != t[2] && area.is_finite() && area > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit quad in the z = 0 plane facing +z, uv = (x, 1 − y) (v down, as glTF's).
    fn quad() -> (Vec<DVec3>, Vec<DVec3>, Vec<SurfaceVertex>, Vec<[u32; 3]>) {
        let p = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let positions = p.iter().map(|&[x, y]| DVec3::new(x, y, 0.0)).collect();
        let normals = vec![DVec3::Z; 4];
        let surface =
            p.iter().map(|&[x, y]| SurfaceVertex { uv: [[x as f32, 1.0 - y as f32], [0.0; 2]], ..Default::default() }).collect();
        (positions, normals, surface, vec![[0, 1, 2], [0, 2, 3]])
    }

    #[test]
    fn a_quads_tangent_follows_u() {
        let (mut p, mut n, mut s, mut t) = quad();
        generate(&mut p, &mut n, &mut s, &mut t, 0, DMat3::IDENTITY);
        assert_eq!(p.len(), 4, "no seam, no split");
        for v in &s {
            let [x, y, z, w] = v.tangent;
            assert!((x - 1.0).abs() < 1e-5 && y.abs() < 1e-5 && z.abs() < 1e-5, "{:?}", v.tangent);
            // v grows along −y while cross(N, T) = +y: the bitangent sign is −1.
            assert_eq!(w, -1.0);
        }
        // u mirrored (uv x → 1 − x): the tangent points along −x.
        let (mut p, mut n, mut s, mut t) = quad();
        s.iter_mut().for_each(|v| v.uv[0][0] = 1.0 - v.uv[0][0]);
        generate(&mut p, &mut n, &mut s, &mut t, 0, DMat3::IDENTITY);
        assert!(s.iter().all(|v| (v.tangent[0] + 1.0).abs() < 1e-5), "{s:?}");
    }

    #[test]
    fn corners_with_different_tangents_split_their_vertex() {
        // Vertex 3's uv mirrors triangle 2 in uv space (its bitangent sign flips): the vertices it
        // shares with triangle 1 (0 and 2) are split, triangle 1 keeps the originals.
        let (mut p, mut n, mut s, mut t) = quad();
        s[3].uv[0] = [2.0, 2.0];
        generate(&mut p, &mut n, &mut s, &mut t, 0, DMat3::IDENTITY);
        assert_eq!((p.len(), n.len(), s.len()), (6, 6, 6), "{t:?}");
        assert_eq!(t[0], [0, 1, 2]);
        assert_eq!((t[1][2], p[t[1][0] as usize], p[t[1][1] as usize]), (3, p[0], p[2]), "{t:?}");
        assert!(t[1][0] >= 4 && t[1][1] >= 4, "{t:?}");
        let w = |i: u32| s[i as usize].tangent[3];
        assert_eq!(w(t[1][0]), -w(0), "{s:?}");
        assert_eq!(w(t[1][2]), w(t[1][0]));
    }

    #[test]
    fn degenerate_primitives_keep_zero_or_finite_tangents() {
        // All corners at one point, zero normals, one uv; a triangle repeating a vertex; no triangles.
        type Case = (Vec<DVec3>, Vec<DVec3>, Vec<[u32; 3]>);
        let cases: [Case; 3] = [
            (vec![DVec3::ONE; 3], vec![DVec3::ZERO; 3], vec![[0, 1, 2]]),
            (vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![DVec3::Z; 3], vec![[0, 0, 1], [0, 1, 2]]),
            (vec![DVec3::ZERO], vec![DVec3::Z], vec![]),
        ];
        for (mut p, mut n, mut t) in cases {
            let mut s = vec![SurfaceVertex::default(); p.len()];
            generate(&mut p, &mut n, &mut s, &mut t, 0, DMat3::IDENTITY);
            assert!(s.iter().all(|v| v.tangent.iter().all(|x| x.is_finite())), "{s:?}");
            assert_eq!((p.len(), n.len()), (s.len(), s.len()));
        }
    }
}
