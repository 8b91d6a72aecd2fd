//! Morph targets (glTF 2.0 §3.7.2.2): POSITION and NORMAL displacements added with the node's
//! weights — animated weights first, then `node.weights`, then `mesh.weights`, else all zero.

use super::accessors::check;
use super::files::Buffers;
use gltf::accessor::{DataType, Dimensions};

/// The weights in force for `mesh` on `node`; `animated` are the sampled ones, if any.
pub(crate) fn weights(node: &gltf::Node<'_>, mesh: &gltf::Mesh<'_>, animated: Option<&[f64]>) -> Vec<f64> {
    if let Some(w) = animated {
        return w.to_vec();
    }
    match node.weights().or(mesh.weights()) {
        Some(w) => w.iter().map(|&x| f64::from(x)).collect(),
        None => Vec::new(),
    }
}

/// Adds Σ weights[i] · target_i to the primitive's (mesh-space) positions and normals.
pub(crate) fn apply(
    primitive: &gltf::Primitive<'_>,
    weights: &[f64],
    buffers: &Buffers,
    owner: &str,
    positions: &mut [[f32; 3]],
    mut normals: Option<&mut Vec<[f32; 3]>>,
) -> Result<(), String> {
    let targets = primitive.morph_targets().len();
    if weights.iter().all(|&w| w == 0.0) {
        return Ok(());
    }
    if weights.len() != targets {
        return Err(format!("{owner}: {} morph weights for {targets} morph targets", weights.len()));
    }
    if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
        return Err(format!("{owner}: morph weight {i} is not finite"));
    }
    let get = |b: gltf::Buffer<'_>| buffers.get(b.index()).ok();
    for (i, (target, &w)) in primitive.morph_targets().zip(weights).enumerate() {
        if w == 0.0 {
            continue;
        }
        let add = |accessor: Option<gltf::Accessor<'_>>, name: &str, out: &mut [[f32; 3]]| -> Result<(), String> {
            let Some(accessor) = accessor else { return Ok(()) };
            let what = format!("morph target {i} {name} of {owner}");
            check(&accessor, &[(DataType::F32, Dimensions::Vec3)], buffers, &what)?;
            let deltas: Vec<[f32; 3]> =
                gltf::accessor::Iter::new(accessor, get).ok_or_else(|| format!("{what} cannot be read"))?.collect();
            if deltas.len() != out.len() {
                return Err(format!("{what} has {} elements for {} vertices", deltas.len(), out.len()));
            }
            for (v, d) in out.iter_mut().zip(&deltas) {
                *v = std::array::from_fn(|c| (f64::from(v[c]) + w * f64::from(d[c])) as f32);
            }
            Ok(())
        };
        add(target.positions(), "POSITION", positions)?;
        if let Some(normals) = normals.as_deref_mut() {
            add(target.normals(), "NORMAL", normals)?;
        }
    }
    Ok(())
}
