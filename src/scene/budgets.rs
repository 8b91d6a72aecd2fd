//! What a scene costs in memory, counted from the file before it is paid: the pixels its textures
//! decode to (from the images' headers, see [`super::materials::TextureTable::plan`]) and the
//! triangles and vertices its mesh instances expand to (from the node tree and the accessors'
//! counts). A small file can declare a 16000² image or instance one mesh ten thousand times; the
//! budgets refuse such a scene with one line before its pixels are decoded or its meshes copied.

use super::conventions::label;
use gltf::mesh::{Mode, Semantic};

/// `n` with thousands separators ("1,300,500,000"): exact, and readable at any size.
pub(crate) fn count(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::with_capacity(digits.len() + digits.len() / 3);
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// One image's share of the texture budget.
pub(crate) struct ImageCost {
    /// "image 3 'wood.png'".
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// How many scene textures hold its pixels (one per colour space and sampler it is read with).
    pub copies: u64,
}

impl ImageCost {
    fn pixels(&self) -> u64 {
        (u64::from(self.width) * u64::from(self.height)).saturating_mul(self.copies)
    }
}

/// Checks the decoded pixels of `images` against `max_pixels`; the error names the largest images.
pub(crate) fn textures(images: &[ImageCost], max_pixels: u64) -> Result<(), String> {
    let total: u64 = images.iter().map(ImageCost::pixels).fold(0, u64::saturating_add);
    if total <= max_pixels {
        return Ok(());
    }
    let mut largest: Vec<&ImageCost> = images.iter().collect();
    largest.sort_by_key(|i| std::cmp::Reverse(i.pixels()));
    let shown: Vec<String> = largest
        .iter()
        .take(3)
        .map(|i| {
            let copies = if i.copies > 1 { format!(", held {} times", i.copies) } else { String::new() };
            format!("{} {} × {}{copies}", i.name, i.width, i.height)
        })
        .collect();
    let more = if images.len() > 3 { format!(" and {} more", images.len() - 3) } else { String::new() };
    Err(format!(
        "the scene's textures decode to {} pixels ({}{more}), more than the texture budget of {} pixels ({} MiB of RGBA8)",
        count(total),
        shown.join("; "),
        count(max_pixels),
        max_pixels.saturating_mul(4) >> 20
    ))
}

/// Triangles and vertices of one primitive instance, from its accessors' counts (what
/// [`super::meshes::append_mesh`] will make of it): indices or positions by mode; its POSITION count
/// of vertices when it has NORMAL, else one vertex per triangle corner (face normals).
pub(crate) fn primitive_size(p: &gltf::Primitive<'_>) -> (u64, u64) {
    let positions = p.get(&Semantic::Positions).map_or(0, |a| a.count() as u64);
    let n = p.indices().map_or(positions, |a| a.count() as u64);
    let triangles = match p.mode() {
        Mode::Triangles => n / 3,
        Mode::TriangleStrip | Mode::TriangleFan => n.saturating_sub(2),
        _ => 0,
    };
    // Counts are the file's: saturating, so a count near u64::MAX is over any budget, not an overflow.
    let vertices = if p.get(&Semantic::Normals).is_some() { positions } else { triangles.saturating_mul(3) };
    (triangles, vertices)
}

/// How many nodes of `scene` instance each mesh (each node counted once: a cycle is the
/// traversal's error).
pub(crate) fn mesh_instances(document: &gltf::Document, scene: &gltf::Scene<'_>) -> Vec<u64> {
    let mut uses = vec![0u64; document.meshes().len()];
    let mut visited = vec![false; document.nodes().len()];
    let mut stack: Vec<gltf::Node<'_>> = scene.nodes().collect();
    while let Some(node) = stack.pop() {
        if std::mem::replace(&mut visited[node.index()], true) {
            continue;
        }
        if let Some(m) = node.mesh() {
            uses[m.index()] += 1;
        }
        stack.extend(node.children());
    }
    uses
}

/// Checks the triangles and the vertices `scene`'s mesh instances expand to, each against
/// `max_triangles`, counted from the node tree before any mesh is read. Vertices count as much as
/// triangles: a mesh with normals has about half a vertex per triangle, one with face normals three,
/// and a vertex (28 bytes, 76 with surface inputs) costs more than a triangle (12).
pub(crate) fn geometry(document: &gltf::Document, scene: &gltf::Scene<'_>, max_triangles: u64) -> Result<(), String> {
    let uses = mesh_instances(document, scene);
    let (mut triangles, mut vertices) = (0u64, 0u64);
    // The mesh that adds the most triangles, for the message.
    let mut largest: Option<(u64, gltf::Mesh<'_>, u64)> = None;
    for mesh in document.meshes() {
        let n = uses[mesh.index()];
        let (t, v) = mesh
            .primitives()
            .map(|p| primitive_size(&p))
            .fold((0u64, 0u64), |a, b| (a.0.saturating_add(b.0), a.1.saturating_add(b.1)));
        triangles = triangles.saturating_add(t.saturating_mul(n));
        vertices = vertices.saturating_add(v.saturating_mul(n));
        if n > 0 && largest.as_ref().is_none_or(|(most, _, _)| t.saturating_mul(n) > *most) {
            largest = Some((t.saturating_mul(n), mesh, t));
        }
    }
    if triangles <= max_triangles && vertices <= max_triangles {
        return Ok(());
    }
    let biggest = largest
        .map(|(_, mesh, t)| {
            let n = uses[mesh.index()];
            let nodes = if n == 1 { "1 node".to_owned() } else { format!("{} nodes", count(n)) };
            format!(" (the most from {} drawn by {nodes}, {} triangles each)", label("mesh", mesh.index(), mesh.name()), count(t))
        })
        .unwrap_or_default();
    Err(format!(
        "the scene's mesh instances expand to {} triangles and {} vertices{biggest}, more than the triangle budget of {} \
         (triangles, and as many vertices)",
        count(triangles),
        count(vertices),
        count(max_triangles)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_have_thousands_separators() {
        assert_eq!(count(0), "0");
        assert_eq!(count(999), "999");
        assert_eq!(count(1000), "1,000");
        assert_eq!(count(268_435_456), "268,435,456");
        assert_eq!(count(u64::MAX), "18,446,744,073,709,551,615");
    }

    #[test]
    fn the_texture_budget_names_the_largest_images() {
        let image =
            |i: usize, side: u32, copies: u64| ImageCost { name: format!("image {i}"), width: side, height: side, copies };
        assert!(textures(&[image(0, 16384, 1)], 1 << 28).is_ok(), "exactly the budget is allowed");
        let err = textures(&[image(0, 4, 1), image(1, 16384, 2), image(2, 8, 1), image(3, 2, 1)], 1 << 28).unwrap_err();
        assert_eq!(
            err,
            "the scene's textures decode to 536,870,996 pixels (image 1 16384 × 16384, held 2 times; image 2 8 × 8; \
             image 0 4 × 4 and 1 more), more than the texture budget of 268,435,456 pixels (1024 MiB of RGBA8)"
        );
    }
}
