//! Bounds-checked reading of glTF accessors.
//!
//! `gltf`'s own `Reader` slices buffers without checking that an accessor fits its buffer view, and
//! panics (index out of range) on a file whose accessor claims more elements than the bytes hold. So
//! the loader reads accessors itself: every range is checked with overflow-safe arithmetic first, and
//! a file that lies about its sizes gets a one-line error naming the accessor and the view.
//!
//! An accessor without a buffer view is `count` zeros (glTF 2.0 §3.6.2.3), made in memory under the
//! size cap; sparse values then replace the elements their indices name. Vertex attributes may be
//! quantized (KHR_mesh_quantization): 8- and 16-bit integers, normalised or not.

use super::files::Buffers;
use gltf::accessor::{DataType, Dimensions};
use gltf::Accessor;
use std::borrow::Cow;

/// The bytes of one accessor's elements: element `i` starts at `i * stride`.
struct Elements<'b> {
    data: Cow<'b, [u8]>,
    stride: usize,
    size: usize,
    count: usize,
}

impl Elements<'_> {
    fn get(&self, i: usize) -> &[u8] {
        // In range by construction: `locate` checked (count − 1)·stride + size ≤ data.len().
        &self.data[i * self.stride..i * self.stride + self.size]
    }
}

/// The bytes of buffer view `view` from `offset`, `count` elements of `size` bytes every `stride`,
/// all checked to lie inside the view and the view inside its buffer.
fn view_range<'b>(
    view: &gltf::buffer::View<'_>,
    offset: usize,
    count: usize,
    size: usize,
    stride: usize,
    buffers: &'b Buffers,
    what: &str,
) -> Result<&'b [u8], String> {
    let v = view.index();
    // Read here, on first use: a buffer no accessor needs is never read.
    let buffer = buffers.get(view.buffer().index())?;
    let view_bytes = view
        .offset()
        .checked_add(view.length())
        .and_then(|end| buffer.get(view.offset()..end))
        .ok_or_else(|| format!("buffer view {v} reaches past the end of buffer {}", view.buffer().index()))?;
    let needed = match count {
        0 => Some(0),
        n => (n - 1).checked_mul(stride).and_then(|x| x.checked_add(size)),
    };
    needed
        .and_then(|n| offset.checked_add(n))
        .and_then(|end| view_bytes.get(offset..end))
        .ok_or_else(|| format!("{what} reads past the end of buffer view {v}"))
}

/// The accessor's elements: from its buffer view, or zeros; then its sparse values applied.
/// `what` says what the accessor is for, e.g. "POSITION of mesh 0 primitive 1".
fn locate<'b>(accessor: &Accessor<'_>, buffers: &'b Buffers, what: &str) -> Result<Elements<'b>, String> {
    let a = accessor.index();
    let owner = format!("accessor {a} ({what})");
    let size = accessor.size();
    let count = accessor.count();
    let mut elements = match accessor.view() {
        Some(view) => {
            let stride = view.stride().unwrap_or(size);
            if stride < size {
                return Err(format!(
                    "buffer view {}: byteStride {stride} is smaller than the {size}-byte elements of accessor {a}",
                    view.index()
                ));
            }
            let data = view_range(&view, accessor.offset(), count, size, stride, buffers, &owner)?;
            Elements { data: Cow::Borrowed(data), stride, size, count }
        }
        None => Elements { data: Cow::Owned(zeros(count, size, buffers.limit, &owner)?), stride: size, size, count },
    };
    if let Some(sparse) = accessor.sparse() {
        apply_sparse(&mut elements, &sparse, buffers, &owner)?;
    }
    Ok(elements)
}

/// `count` zero elements of `size` bytes, at most `limit` bytes in all.
fn zeros(count: usize, size: usize, limit: u64, owner: &str) -> Result<Vec<u8>, String> {
    match count.checked_mul(size) {
        Some(n) if n as u64 <= limit => Ok(vec![0; n]),
        _ => Err(format!(
            "{owner} has no buffer view and its {count} elements of zeros exceed the {limit}-byte limit (--max-file-size)"
        )),
    }
}

/// Replaces the elements the sparse indices name by the sparse values (made dense first).
fn apply_sparse(
    elements: &mut Elements<'_>,
    sparse: &gltf::accessor::sparse::Sparse<'_>,
    buffers: &Buffers,
    owner: &str,
) -> Result<(), String> {
    let n = sparse.count();
    let indices = sparse.indices();
    let index_size = match indices.index_type() {
        gltf::accessor::sparse::IndexType::U8 => 1,
        gltf::accessor::sparse::IndexType::U16 => 2,
        gltf::accessor::sparse::IndexType::U32 => 4,
    };
    let what = format!("the sparse indices of {owner}");
    let index_bytes = view_range(&indices.view(), indices.offset(), n, index_size, index_size, buffers, &what)?;
    let values = sparse.values();
    let what = format!("the sparse values of {owner}");
    let value_bytes = view_range(&values.view(), values.offset(), n, elements.size, elements.size, buffers, &what)?;
    // Dense, so that elements can be replaced in place.
    if elements.stride != elements.size || matches!(elements.data, Cow::Borrowed(_)) {
        let dense: Vec<u8> = (0..elements.count).flat_map(|i| elements.get(i).to_vec()).collect();
        *elements = Elements { data: Cow::Owned(dense), stride: elements.size, size: elements.size, count: elements.count };
    }
    let size = elements.size;
    let data = elements.data.to_mut();
    for (k, index) in index_bytes.chunks_exact(index_size).enumerate() {
        let i = match index_size {
            1 => usize::from(index[0]),
            2 => usize::from(u16::from_le_bytes([index[0], index[1]])),
            _ => u32::from_le_bytes([index[0], index[1], index[2], index[3]]) as usize,
        };
        // Where the bad index is, not its value: the value is bytes of a file.
        let slot = data.get_mut(i * size..(i + 1) * size).ok_or_else(|| format!("{owner}: sparse index {k} is out of range"))?;
        slot.copy_from_slice(&value_bytes[k * size..(k + 1) * size]);
    }
    Ok(())
}

/// One vertex attribute component as f32: floats as they are, integers (KHR_mesh_quantization)
/// normalised when the accessor says so, with glTF's rules (signed: max(c / max, −1)).
fn component(ty: DataType, normalized: bool, b: &[u8]) -> Option<f32> {
    let (value, max) = match ty {
        DataType::F32 => return Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        DataType::I8 => (f32::from(b[0] as i8), 127.0),
        DataType::U8 => (f32::from(b[0]), 255.0),
        DataType::I16 => (f32::from(i16::from_le_bytes([b[0], b[1]])), 32767.0),
        DataType::U16 => (f32::from(u16::from_le_bytes([b[0], b[1]])), 65535.0),
        DataType::U32 => return None,
    };
    Some(if normalized { (value / max).max(-1.0) } else { value })
}

/// Reads a VEC3 vertex attribute (POSITION, NORMAL): float, or 8/16-bit integers
/// (KHR_mesh_quantization); NaN and infinity are errors.
pub(crate) fn read_vec3(accessor: &Accessor<'_>, buffers: &Buffers, what: &str) -> Result<Vec<[f32; 3]>, String> {
    let ty = accessor.data_type();
    if ty == DataType::U32 || accessor.dimensions() != Dimensions::Vec3 {
        return Err(format!(
            "accessor {} ({what}) must be VEC3 of float or of 8- or 16-bit integers, not {ty:?} {:?}",
            accessor.index(),
            accessor.dimensions()
        ));
    }
    read_floats(accessor, 3, [0.0; 3], buffers, what)
}

/// Reads a VEC2, VEC3 or VEC4 vertex attribute (TEXCOORD_n, COLOR_0, TANGENT) of one of the
/// `allowed` shapes as four components, the missing ones taken from `fill`: float, or 8/16-bit
/// integers normalised when the accessor says so; NaN and infinity are errors.
pub(crate) fn read_attribute(
    accessor: &Accessor<'_>,
    allowed: &[Dimensions],
    fill: [f32; 4],
    buffers: &Buffers,
    what: &str,
) -> Result<Vec<[f32; 4]>, String> {
    let (ty, dims) = (accessor.data_type(), accessor.dimensions());
    if ty == DataType::U32 || !allowed.contains(&dims) {
        return Err(format!(
            "accessor {} ({what}) must be {allowed:?} of float or of 8- or 16-bit integers, not {ty:?} {dims:?}",
            accessor.index()
        ));
    }
    read_floats(accessor, dims.multiplicity(), fill, buffers, what)
}

/// The elements of an accessor whose shape the caller has checked (float, or 8/16-bit integers
/// normalised when the accessor says so), `n` components each and the rest of `N` from `fill`;
/// NaN and infinity are errors.
fn read_floats<const N: usize>(
    accessor: &Accessor<'_>,
    n: usize,
    fill: [f32; N],
    buffers: &Buffers,
    what: &str,
) -> Result<Vec<[f32; N]>, String> {
    let (ty, normalized) = (accessor.data_type(), accessor.normalized());
    let step = ty.size();
    let elements = locate(accessor, buffers, what)?;
    let mut out = Vec::with_capacity(elements.count);
    for i in 0..elements.count {
        let e = elements.get(i);
        let mut v = fill;
        for (k, slot) in v.iter_mut().enumerate().take(n) {
            *slot = component(ty, normalized, &e[k * step..]).unwrap_or(f32::NAN);
        }
        if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
            let kind = if bad.is_nan() { "NaN" } else { "infinity" };
            return Err(format!("{kind} in {what} (element {i})"));
        }
        out.push(v);
    }
    Ok(out)
}

/// The bytes of buffer view `view` (an embedded image), checked to lie inside its buffer.
pub(crate) fn view_bytes<'b>(view: &gltf::buffer::View<'_>, buffers: &'b Buffers, what: &str) -> Result<&'b [u8], String> {
    view_range(view, 0, 1, view.length(), view.length(), buffers, what)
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

/// Reads a float SCALAR accessor (animation key times, for `illume inspect`).
pub(crate) fn read_scalars(accessor: &Accessor<'_>, buffers: &Buffers, what: &str) -> Result<Vec<f32>, String> {
    if accessor.data_type() != DataType::F32 || accessor.dimensions() != Dimensions::Scalar {
        return Err(format!("accessor {} ({what}) must be float SCALAR", accessor.index()));
    }
    let elements = locate(accessor, buffers, what)?;
    Ok((0..elements.count).map(|i| component(DataType::F32, false, elements.get(i)).unwrap_or(f32::NAN)).collect())
}

/// The buffers `accessor`'s data lies in (its view's and its sparse views').
pub(crate) fn buffers_of(accessor: &Accessor<'_>) -> Vec<usize> {
    let mut out: Vec<usize> = accessor.view().map(|v| v.buffer().index()).into_iter().collect();
    if let Some(s) = accessor.sparse() {
        out.extend([s.indices().view().buffer().index(), s.values().view().buffer().index()]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantized_components_follow_the_gltf_rules() {
        assert_eq!(component(DataType::I8, true, &[127]), Some(1.0));
        assert_eq!(component(DataType::I8, true, &[0x80]), Some(-1.0), "-128/127 clamps to -1");
        assert_eq!(component(DataType::U8, true, &[255]), Some(1.0));
        assert_eq!(component(DataType::I16, true, &(-32767i16).to_le_bytes()), Some(-1.0));
        assert_eq!(component(DataType::U16, false, &300u16.to_le_bytes()), Some(300.0));
        assert_eq!(component(DataType::I8, false, &[0xFE]), Some(-2.0));
        assert_eq!(component(DataType::U32, false, &[0; 4]), None);
    }

    #[test]
    fn zeros_are_capped() {
        assert_eq!(zeros(3, 12, 36, "a").unwrap(), vec![0; 36]);
        assert!(zeros(4, 12, 36, "a").unwrap_err().contains("36-byte limit"));
        assert!(zeros(usize::MAX, 12, u64::MAX, "a").is_err(), "overflow");
    }
}
