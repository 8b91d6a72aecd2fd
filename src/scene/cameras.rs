//! glTF cameras: a rigid camera-to-world transform plus the projection parameters.

use super::conventions::label;
use super::{Camera, Projection};
use glam::{DMat4, DVec4};
use std::f64::consts::PI;

/// Converts the camera attached to a node whose world matrix is `world`. The camera is named after
/// its node (what a modelling tool shows as the object), falling back to the camera's own name.
/// Orthographic `xmag` and perspective `aspectRatio` are ignored: the image's width/height decide.
pub(crate) fn convert(camera: &gltf::Camera<'_>, node: &gltf::Node<'_>, world: &DMat4) -> Result<Camera, String> {
    let name = node.name().or(camera.name());
    let owner = format!("{} (node {})", label("camera", camera.index(), name), node.index());
    let projection = match camera.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let (yfov, znear) = (f64::from(p.yfov()), f64::from(p.znear()));
            let zfar = p.zfar().map(f64::from);
            if !(yfov > 0.0 && yfov < PI) {
                return Err(format!("{owner}: yfov {yfov} is outside (0, pi)"));
            }
            if !(znear > 0.0 && znear.is_finite()) {
                return Err(format!("{owner}: znear must be finite and > 0"));
            }
            if zfar.is_some_and(|f| f.is_nan() || f <= znear) {
                return Err(format!("{owner}: zfar must be greater than znear"));
            }
            Projection::Perspective { yfov, znear, zfar: zfar.filter(|f| f.is_finite()) }
        }
        gltf::camera::Projection::Orthographic(o) => {
            let (ymag, znear, zfar) = (f64::from(o.ymag()), f64::from(o.znear()), f64::from(o.zfar()));
            if !(ymag > 0.0 && ymag.is_finite()) {
                return Err(format!("{owner}: ymag must be finite and > 0"));
            }
            // glTF allows znear = 0 for orthographic cameras (nothing divides by it).
            if !(znear >= 0.0 && zfar > znear && zfar.is_finite()) {
                return Err(format!("{owner}: orthographic znear must be >= 0 and zfar finite and > znear"));
            }
            Projection::Orthographic { ymag, znear, zfar }
        }
    };
    let camera_to_world = rigid(world).ok_or_else(|| format!("{owner}: the node's transform is singular"))?;
    Ok(Camera { name: name.map(String::from), camera_to_world, projection })
}

/// Removes scale (and shear) from `m`, keeping its translation, its −Z view direction and, as far as
/// it is perpendicular to that, its +Y up: z = normalize(c2), y = normalize(c1 ⊥ z), x = y × z. The
/// result is always a proper rotation, so a mirrored node cannot mirror the image.
pub(crate) fn rigid(m: &DMat4) -> Option<DMat4> {
    let z = m.z_axis.truncate().try_normalize()?;
    let c1 = m.y_axis.truncate();
    let y = (c1 - c1.dot(z) * z).try_normalize()?;
    let x = y.cross(z);
    let t = m.w_axis.truncate();
    Some(DMat4::from_cols(x.extend(0.0), y.extend(0.0), z.extend(0.0), DVec4::new(t.x, t.y, t.z, 1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DQuat, DVec3};

    #[test]
    fn rigid_removes_scale_and_keeps_rotation_and_translation() {
        let r = DQuat::from_euler(glam::EulerRot::YXZ, 0.7, -0.3, 0.2);
        let t = DVec3::new(1.0, 2.0, 3.0);
        let m = DMat4::from_scale_rotation_translation(DVec3::new(2.0, 3.0, 0.5), r, t);
        let expected = DMat4::from_rotation_translation(r, t);
        let got = rigid(&m).unwrap();
        assert!(got.abs_diff_eq(expected, 1e-12), "{got} vs {expected}");
        assert!(rigid(&DMat4::from_scale(DVec3::new(1.0, 1.0, 0.0))).is_none());
    }

    #[test]
    fn rigid_of_a_mirror_is_a_rotation() {
        let m = DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        let got = rigid(&m).unwrap();
        assert!((DMat3::from_mat4(got).determinant() - 1.0).abs() < 1e-12);
        assert_eq!(got.z_axis.truncate(), DVec3::Z);
    }
}
