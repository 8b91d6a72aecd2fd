//! Storage windows: which part of each storage buffer a descriptor set binds, so that no binding
//! passes maxStorageBufferRange. The surface lighting pass reads the scene's vertices and indices
//! and writes colours per vertex or triangle; the colour raster pass reads those colours. Where the
//! buffers fit in one binding (every scene on a device with a 4 GiB range; scenes up to ~4 M
//! vertices on one with 128 MiB) each pass binds them whole, in one set. Where they do not, the
//! elements are grouped into windows: each window is one set binding a range of every buffer
//! (starting at an offset aligned to minStorageBufferOffsetAlignment), and each dispatch or draw
//! indexes its window from the window's first element.
//!
//! A window counts elements in one of two spaces, vertices or triangles; each space lists the
//! bytes per element of every buffer bound in it, and the largest decides how many elements fit.

use crate::error::{Error, Result};
use crate::scene::{MeshRange, Vertex};
use crate::vulkan::{Buffer, BufferRange, Capabilities};

/// Bytes per vertex of the scene's vertex buffer.
pub const VERTEX_BYTES: u64 = std::mem::size_of::<Vertex>() as u64;
/// Bytes per triangle of the index buffer.
pub const TRIANGLE_INDEX_BYTES: u64 = 3 * 4;
/// Bytes of the colours of one vertex or triangle (surface_lighting::color_bytes).
pub const COLOR_BYTES: u64 = 32;
/// Bytes per vertex of the surface vertex buffer.
pub const SURFACE_BYTES: u64 = std::mem::size_of::<crate::scene::SurfaceVertex>() as u64;

/// The buffers bound per element of one space: their bytes per element.
#[derive(Clone, Copy, Debug)]
pub struct Space(pub &'static [u64]);

impl Space {
    /// Most elements a window of this space holds.
    pub fn max_elements(self, caps: &Capabilities) -> u64 {
        caps.limits.max_storage_buffer_range as u64 / self.0.iter().copied().max().unwrap_or(1)
    }

    /// Window bases are multiples of this many elements, so that every buffer's offset is aligned.
    pub fn step(self, caps: &Capabilities) -> u64 {
        step(caps.limits.min_storage_buffer_offset_alignment, self.0)
    }

    /// Most elements one item may span so that it fits a window wherever it starts.
    pub fn max_span(self, caps: &Capabilities) -> u64 {
        self.max_elements(caps).saturating_sub(self.step(caps) - 1)
    }
}

/// The smallest number of elements whose bytes, in each of `bytes` per element, are a multiple of
/// `align`.
fn step(align: u64, bytes: &[u64]) -> u64 {
    let align = align.max(1);
    bytes.iter().fold(1, |step, &b| lcm(step, align / gcd(align, b)))
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

fn lcm(a: u64, b: u64) -> u64 {
    a / gcd(a, b) * b
}

/// The elements of one space a window binds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// Everything: each buffer bound whole (from offset 0), as one set.
    Whole,
    /// Elements [base, base + count).
    Elements { base: u32, count: u32 },
}

impl Bound {
    /// The first element the window binds (what indices into it are relative to).
    pub fn base(self) -> u32 {
        match self {
            Bound::Whole => 0,
            Bound::Elements { base, .. } => base,
        }
    }

    /// The range of `buffer` (`bytes` per element) this window binds; `whole` is the binding when
    /// everything is bound.
    pub fn range<'b>(self, buffer: &'b Buffer, bytes: u64, whole: BufferRange<'b>) -> BufferRange<'b> {
        match self {
            Bound::Whole => whole,
            Bound::Elements { base, count } => {
                let offset = base as u64 * bytes;
                buffer.window(offset, (count as u64 * bytes).min(buffer.size.saturating_sub(offset)))
            }
        }
    }
}

/// Something a pass dispatches or draws, and the elements [lo, hi) of each space it reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Item {
    /// The dispatch's first element, or the draw's first index.
    pub first: u32,
    /// The dispatch's elements, or the draw's indices.
    pub count: u32,
    pub spans: [(u32, u32); 2],
}

/// One descriptor set's windows (one per space) and the items that read through them.
#[derive(Clone, Debug)]
pub struct Batch {
    pub bounds: [Bound; 2],
    pub items: Vec<Item>,
}

/// Groups `items` into windows of `spaces` (one or two), in order: one batch binding everything when
/// `fits` (the buffers are within the device's range whole), else a new window whenever the next item
/// leaves the current one. Each item's spans must be within [`Space::max_span`].
pub fn batches(items: Vec<Item>, spaces: &[Space], caps: &Capabilities, fits: bool) -> Vec<Batch> {
    if fits {
        return vec![Batch { bounds: [Bound::Whole; 2], items }];
    }
    let mut out: Vec<Batch> = Vec::new();
    for item in items {
        let fits_last = out.last().is_some_and(|b| {
            spaces.iter().zip(&b.bounds).zip(&item.spans).all(|((_, bound), &(lo, hi))| match *bound {
                Bound::Elements { base, count } => lo >= base && hi as u64 <= base as u64 + count as u64,
                Bound::Whole => true,
            })
        });
        if fits_last {
            out.last_mut().expect("checked").items.push(item);
            continue;
        }
        let mut bounds = [Bound::Whole; 2];
        for (i, space) in spaces.iter().enumerate() {
            let (lo, _) = item.spans[i];
            let step = space.step(caps);
            let base = lo as u64 / step * step;
            bounds[i] = Bound::Elements { base: base as u32, count: space.max_elements(caps).min(u32::MAX as u64) as u32 };
        }
        out.push(Batch { bounds, items: vec![item] });
    }
    out
}

/// A run of one mesh's triangles whose vertices lie within a window: a mesh too large for one
/// binding is drawn and lit piece by piece.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Piece {
    pub first_index: u32,
    pub index_count: u32,
    /// The vertices its indices reference: [lo, hi).
    pub vertices: (u32, u32),
}

/// The space of the triangles' colours and indices, and of the vertices' colours (the largest
/// per-element buffers of the two spaces).
pub const TRIANGLES: Space = Space(&[TRIANGLE_INDEX_BYTES, COLOR_BYTES]);
pub const VERTICES: Space = Space(&[VERTEX_BYTES, COLOR_BYTES]);
/// The vertices' space in scenes with surface inputs, whose surface vertices the per-vertex and
/// per-triangle lighting also read.
pub const VERTICES_AND_SURFACE: Space = Space(&[VERTEX_BYTES, COLOR_BYTES, SURFACE_BYTES]);

/// The vertices' space of a scene with (`surface`) or without surface inputs.
pub fn vertex_space(surface: bool) -> Space {
    if surface {
        VERTICES_AND_SURFACE
    } else {
        VERTICES
    }
}

/// Whether a scene's buffers are within the device's storage range whole.
pub fn scene_fits(caps: &Capabilities, vertices: u64, triangles: u64, surface: bool) -> bool {
    let max = caps.limits.max_storage_buffer_range as u64;
    let largest = |s: Space| s.0.iter().copied().max().unwrap_or(1);
    vertices * largest(vertex_space(surface)) <= max && triangles * largest(TRIANGLES) <= max
}

/// Each mesh as pieces: the whole mesh where the scene fits the device's storage range, else runs
/// of triangles each within a window of triangles and of vertices.
pub fn pieces(
    caps: &Capabilities,
    meshes: &[MeshRange],
    indices: &[u32],
    vertices: usize,
    surface: bool,
) -> Result<Vec<Vec<Piece>>> {
    let whole = |m: &MeshRange| Piece {
        first_index: m.first_index,
        index_count: m.index_count,
        vertices: (m.first_vertex, m.first_vertex + m.vertex_count),
    };
    if scene_fits(caps, vertices as u64, indices.len() as u64 / 3, surface) {
        return Ok(meshes.iter().map(|m| vec![whole(m)]).collect());
    }
    let (max_triangles, max_span) = (TRIANGLES.max_span(caps), vertex_space(surface).max_span(caps));
    meshes
        .iter()
        .map(|m| {
            let mut out: Vec<Piece> = Vec::new();
            let range = m.first_index as usize..m.first_index as usize + m.index_count as usize;
            let Some(triangles) = indices.get(range) else {
                return Err(Error::InvalidScene(format!("{}: its index range lies outside the scene's indices", m.name)));
            };
            let triangles = triangles.chunks_exact(3);
            for (t, tri) in triangles.enumerate() {
                let (lo, hi) = (tri.iter().copied().min().unwrap_or(0), tri.iter().copied().max().unwrap_or(0) + 1);
                if (hi - lo) as u64 > max_span {
                    return Err(Error::Unsupported(format!(
                        "mesh '{}' has a triangle whose vertices lie {} apart in the vertex buffer; {} binds at most {max_span} \
                         vertices' colours per storage buffer (maxStorageBufferRange {})",
                        m.name,
                        hi - lo,
                        caps.name,
                        caps.limits.max_storage_buffer_range
                    )));
                }
                let first_index = m.first_index + 3 * t as u32;
                match out.last_mut() {
                    Some(p)
                        if (p.index_count / 3 + 1) as u64 <= max_triangles
                            && (hi.max(p.vertices.1) - lo.min(p.vertices.0)) as u64 <= max_span =>
                    {
                        p.index_count += 3;
                        p.vertices = (lo.min(p.vertices.0), hi.max(p.vertices.1));
                    }
                    _ => out.push(Piece { first_index, index_count: 3, vertices: (lo, hi) }),
                }
            }
            Ok(out)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_bases_align_every_buffer() {
        // 28-byte vertices start at multiples of 64 vertices (64 × 28 = 1792 = 7 × 256).
        assert_eq!(step(256, &[VERTEX_BYTES]), 64);
        assert_eq!(step(256, &[VERTEX_BYTES, COLOR_BYTES]), 64);
        assert_eq!(step(256, &[TRIANGLE_INDEX_BYTES, COLOR_BYTES]), 64);
        assert_eq!(step(16, &[VERTEX_BYTES, COLOR_BYTES]), 4);
        assert_eq!(step(1, &[VERTEX_BYTES]), 1);
        for (align, bytes) in [(256, VERTEX_BYTES), (64, TRIANGLE_INDEX_BYTES), (16, COLOR_BYTES)] {
            assert_eq!(step(align, &[bytes]) * bytes % align, 0);
        }
    }
}
