//! Skinning on the CPU: joint matrices from the posed node transforms and the inverse bind
//! matrices, and vertices blended by their JOINTS_n/WEIGHTS_n sets (glTF 2.0 §3.7.3).

use super::accessors::check;
use super::animation::NodePose;
use super::conventions::label;
use super::files::Buffers;
use glam::{DMat3, DMat4, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Semantic;

/// Every node's world matrix under `poses` (None for nodes outside `scene`), walked as the loader
/// walks the scene: parents first, an explicit stack, a node reached twice refused.
pub(crate) fn node_worlds(
    document: &gltf::Document,
    scene: &gltf::Scene<'_>,
    poses: &[NodePose],
) -> Result<Vec<Option<DMat4>>, String> {
    let mut worlds = vec![None; document.nodes().len()];
    let mut stack: Vec<(gltf::Node<'_>, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let owner = label("node", node.index(), node.name());
        if worlds[node.index()].is_some() {
            return Err(format!("{owner} is reached twice: node hierarchies must be trees"));
        }
        let local = match super::animation::posed_local(&node, &poses[node.index()]) {
            Some(local) => local?,
            None => super::gltf_load::local_matrix(&node.transform())
                .ok_or_else(|| format!("{owner}: rotation quaternion has zero length"))?,
        };
        let world = parent * local;
        worlds[node.index()] = Some(world);
        stack.extend(node.children().map(|child| (child, world)));
    }
    Ok(worlds)
}

/// The skin's joint matrices for a mesh on a node whose world matrix is `mesh_world`:
/// inverse(mesh_world) × world(joint) × inverseBindMatrix, so that the mesh node's own transform,
/// applied after skinning as for any mesh, cancels out (the spec: only the joints place a skinned mesh).
pub(crate) fn joint_matrices(
    skin: &gltf::Skin<'_>,
    mesh_world: &DMat4,
    worlds: &[Option<DMat4>],
    buffers: &Buffers,
) -> Result<Vec<DMat4>, String> {
    let owner = label("skin", skin.index(), skin.name());
    let joints: Vec<gltf::Node<'_>> = skin.joints().collect();
    let inverse_binds: Vec<DMat4> = match skin.inverse_bind_matrices() {
        None => vec![DMat4::IDENTITY; joints.len()],
        Some(accessor) => {
            check(&accessor, &[(DataType::F32, Dimensions::Mat4)], buffers, &format!("inverseBindMatrices of {owner}"))?;
            let reader = skin.reader(|b| buffers.get(b.index()).ok());
            let matrices =
                reader.read_inverse_bind_matrices().ok_or_else(|| format!("{owner}: inverseBindMatrices cannot be read"))?;
            matrices.map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)))).collect()
        }
    };
    if inverse_binds.len() < joints.len() {
        return Err(format!("{owner}: {} inverse bind matrices for {} joints", inverse_binds.len(), joints.len()));
    }
    let to_mesh = mesh_world.inverse();
    if !to_mesh.is_finite() {
        return Err(format!("{owner}: the skinned mesh's node transform is singular"));
    }
    joints
        .iter()
        .zip(&inverse_binds)
        .map(|(joint, inverse_bind)| {
            let world = worlds[joint.index()]
                .ok_or_else(|| format!("{owner}: joint {} is not in the scene", label("node", joint.index(), joint.name())))?;
            let m = to_mesh * world * *inverse_bind;
            if m.is_finite() {
                Ok(m)
            } else {
                Err(format!("{owner}: a joint matrix is not finite"))
            }
        })
        .collect()
}

/// Replaces the primitive's (mesh-space) positions and normals by their skinned values:
/// v' = Σ_sets Σ_i w_i · J[j_i] · v, normals by the inverse-transpose of that blended matrix.
/// Returns each vertex's blended linear part (what its tangent directions go through), or None
/// for a primitive without JOINTS_0, which is left as it is.
pub(crate) fn apply(
    primitive: &gltf::Primitive<'_>,
    joints: &[DMat4],
    buffers: &Buffers,
    owner: &str,
    positions: &mut [[f32; 3]],
    normals: Option<&mut Vec<[f32; 3]>>,
) -> Result<Option<Vec<DMat3>>, String> {
    use DataType::{F32, U16, U8};
    let mut blended = vec![DMat4::ZERO; positions.len()];
    let reader = primitive.reader(|b| buffers.get(b.index()).ok());
    let mut set = 0;
    while let Some(joint_accessor) = primitive.get(&Semantic::Joints(set)) {
        let what = |name: &str| format!("{name}_{set} of {owner}");
        let weight_accessor =
            primitive.get(&Semantic::Weights(set)).ok_or_else(|| format!("{owner}: JOINTS_{set} has no WEIGHTS_{set}"))?;
        check(&joint_accessor, &[(U8, Dimensions::Vec4), (U16, Dimensions::Vec4)], buffers, &what("JOINTS"))?;
        check(
            &weight_accessor,
            &[(F32, Dimensions::Vec4), (U8, Dimensions::Vec4), (U16, Dimensions::Vec4)],
            buffers,
            &what("WEIGHTS"),
        )?;
        let unreadable = || format!("{owner}: JOINTS_{set} or WEIGHTS_{set} cannot be read");
        let ids: Vec<[u16; 4]> = reader.read_joints(set).ok_or_else(unreadable)?.into_u16().collect();
        let weights: Vec<[f32; 4]> = reader.read_weights(set).ok_or_else(unreadable)?.into_f32().collect();
        if ids.len() != positions.len() || weights.len() != positions.len() {
            return Err(format!("{owner}: JOINTS_{set}/WEIGHTS_{set} do not have one element per vertex"));
        }
        for (v, (ids, weights)) in ids.iter().zip(&weights).enumerate() {
            for (&j, &w) in ids.iter().zip(weights) {
                if !w.is_finite() {
                    return Err(format!("{owner}: WEIGHTS_{set} element {v} is not finite"));
                }
                if w == 0.0 {
                    continue;
                }
                let joint = joints.get(usize::from(j)).ok_or_else(|| {
                    format!("{owner}: JOINTS_{set} element {v} names joint {j}, but the skin has {}", joints.len())
                })?;
                blended[v] += *joint * f64::from(w);
            }
        }
        set += 1;
    }
    if set == 0 {
        return Ok(None);
    }
    for (p, m) in positions.iter_mut().zip(&blended) {
        *p = m.transform_point3(DVec3::from(p.map(f64::from))).as_vec3().to_array();
    }
    if let Some(normals) = normals {
        for (n, m) in normals.iter_mut().zip(&blended) {
            let linear = DMat3::from_mat4(*m);
            // A vertex no joint moves (all weights 0) collapses; its normal becomes "no usable normal".
            let normal_matrix = linear.inverse().transpose();
            let out = if normal_matrix.is_finite() { normal_matrix * DVec3::from(n.map(f64::from)) } else { DVec3::ZERO };
            *n = out.as_vec3().to_array();
        }
    }
    Ok(Some(blended.iter().map(|m| DMat3::from_mat4(*m)).collect()))
}
