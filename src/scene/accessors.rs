//! Bounds-checked reading of glTF accessors.
//!
//! `gltf`'s own `Reader` slices buffers without checking that an accessor fits its buffer view, and
//! panics (index out of range) on a file whose accessor claims more elements than the bytes hold. So
//! the loader reads accessors itself: every range is checked with overflow-safe arithmetic first, and
//! a file that lies about its sizes gets a one-line error naming the accessor and the view.

use super::files::Buffers;
use gltf::accessor::{DataType, Dimensions};
use gltf::Accessor;

/// The bytes of one accessor's elements: element `i` starts at `i * stride`.
struct Elements<'b> {
    data: &'b [u8],
    stride: usize,
    size: usize,
    count: usize,
}

impl<'b> Elements<'b> {
    fn get(&self, i: usize) -> &'b [u8] {
        // In range by construction: `locate` checked (count − 1)·stride + size ≤ data.len().
        &self.data[i * self.stride..i * self.stride + self.size]
    }
}

/// Checks that `accessor` lies inside its buffer view and the view inside its buffer.
/// `what` says what the accessor is for, e.g. "POSITION of mesh 0 primitive 1".
fn locate<'b>(accessor: &Accessor<'_>, buffers: &'b Buffers, what: &str) -> Result<Elements<'b>, String> {
    let a = accessor.index();
    if accessor.sparse().is_some() {
        return Err(format!("accessor {a} ({what}) is sparse; sparse accessors are not supported"));
    }
    let view = accessor.view().ok_or_else(|| format!("accessor {a} ({what}) has no buffer view"))?;
    let v = view.index();
    let size = accessor.size();
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(format!("buffer view {v}: byteStride {stride} is smaller than the {size}-byte elements of accessor {a}"));
    }
    // Read here, on first use: a buffer no accessor needs is never read.
    let buffer = buffers.get(view.buffer().index())?;
    let view_end = view.offset().checked_add(view.length());
    let view_bytes = view_end
        .and_then(|end| buffer.get(view.offset()..end))
        .ok_or_else(|| format!("buffer view {v} reaches past the end of buffer {}", view.buffer().index()))?;
    let count = accessor.count();
    let needed = match count {
        0 => Some(0),
        n => (n - 1).checked_mul(stride).and_then(|x| x.checked_add(size)),
    };
    let data = needed
        .and_then(|n| accessor.offset().checked_add(n))
        .and_then(|end| view_bytes.get(accessor.offset()..end))
        .ok_or_else(|| format!("accessor {a} ({what}) reads past the end of buffer view {v}"))?;
    Ok(Elements { data, stride, size, count })
}

/// Reads a float VEC3 accessor (POSITION, NORMAL), rejecting NaN and infinity.
pub(crate) fn read_vec3(accessor: &Accessor<'_>, buffers: &Buffers, what: &str) -> Result<Vec<[f32; 3]>, String> {
    if accessor.data_type() != DataType::F32 || accessor.dimensions() != Dimensions::Vec3 {
        return Err(format!(
            "accessor {} ({what}) must be float VEC3, not {:?} {:?}",
            accessor.index(),
            accessor.data_type(),
            accessor.dimensions()
        ));
    }
    let elements = locate(accessor, buffers, what)?;
    let mut out = Vec::with_capacity(elements.count);
    for i in 0..elements.count {
        let e = elements.get(i);
        let v = [0, 4, 8].map(|o| f32::from_le_bytes([e[o], e[o + 1], e[o + 2], e[o + 3]]));
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            let kind = if bad.is_nan() { "NaN" } else { "infinity" };
            return Err(format!("{kind} in {what} (element {i})"));
        }
        out.push(v);
    }
    Ok(out)
}

/// Reads an index accessor (SCALAR of u8, u16 or u32) widened to u32.
pub(crate) fn read_indices(accessor: &Accessor<'_>, buffers: &Buffers, what: &str) -> Result<Vec<u32>, String> {
    let ty = accessor.data_type();
    if accessor.dimensions() != Dimensions::Scalar || !matches!(ty, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(format!(
            "accessor {} ({what}) must be SCALAR of unsigned byte, short or int, not {ty:?} {:?}",
            accessor.index(),
            accessor.dimensions()
        ));
    }
    let elements = locate(accessor, buffers, what)?;
    Ok((0..elements.count)
        .map(|i| {
            let e = elements.get(i);
            match ty {
                DataType::U8 => u32::from(e[0]),
                DataType::U16 => u32::from(u16::from_le_bytes([e[0], e[1]])),
                _ => u32::from_le_bytes([e[0], e[1], e[2], e[3]]),
            }
        })
        .collect())
}

/// Checks that `accessor` holds at least one element of one of the `allowed` component types and
/// shapes and lies inside its buffer, so that `gltf`'s own readers (which slice unchecked and read
/// the type the caller names) can read it without panicking.
pub(crate) fn check(
    accessor: &Accessor<'_>,
    allowed: &[(DataType, Dimensions)],
    buffers: &Buffers,
    what: &str,
) -> Result<(), String> {
    let (ty, dims) = (accessor.data_type(), accessor.dimensions());
    if !allowed.contains(&(ty, dims)) {
        return Err(format!("accessor {} ({what}) must be one of {allowed:?}, not {ty:?} {dims:?}", accessor.index()));
    }
    if accessor.count() == 0 {
        return Err(format!("accessor {} ({what}) is empty", accessor.index()));
    }
    locate(accessor, buffers, what).map(|_| ())
}
