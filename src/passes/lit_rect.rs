//! The part of the image the lighting pass has to run over: the pixel rectangle that the Phong
//! meshes' bounding boxes can cover. lavapipe runs every branch of 8 pixels under a lane mask, so a
//! pixel with no geometry costs nearly as much as a lit one; pixels outside the rectangle are cleared
//! to the background instead (a memset) — "model no more than a scene needs" for mixed plans such as
//! `--shading auto`'s, where only some meshes are deferred.

use crate::camera::View;
use glam::{DVec3, DVec4};

use crate::scene::Bounds;

/// Pixels [x0, x1) × [y0, y1) that contain every pixel the boxes can cover through `view`, widened by
/// a pixel and aligned to `align` (a workgroup edge). The whole image when a box reaches behind the
/// eye (its projection is unbounded there); an empty rectangle when there are no boxes.
pub fn covered_rect(boxes: &[Bounds], view: &View, align: u32) -> [u32; 4] {
    let (w, h) = (view.width, view.height);
    let clip = view.projection_matrix() * view.world_to_camera();
    let (mut lo, mut hi) = (glam::DVec2::splat(f64::INFINITY), glam::DVec2::splat(f64::NEG_INFINITY));
    for (a, b) in boxes {
        for i in 0..8 {
            let corner = DVec3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            );
            let c: DVec4 = clip * corner.extend(1.0);
            // At or behind the eye plane the projection is unbounded: light everything (NaN too).
            if c.w.is_nan() || c.w <= 1e-9 {
                return [0, 0, w, h];
            }
            // Vulkan NDC (+Y down) → pixel coordinates.
            let p = (c.truncate().truncate() / c.w + 1.0) * 0.5 * glam::DVec2::new(w as f64, h as f64);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if boxes.is_empty() || !(lo.x <= hi.x && lo.y <= hi.y) {
        return [0, 0, 0, 0];
    }
    let align = align.max(1) as f64;
    let down = |v: f64, max: u32| (((v - 1.0) / align).floor() * align).clamp(0.0, max as f64) as u32;
    let up = |v: f64, max: u32| (((v + 1.0) / align).ceil() * align).clamp(0.0, max as f64) as u32;
    [down(lo.x, w), down(lo.y, h), up(hi.x, w), up(hi.y, h)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::look_at;

    fn view() -> View {
        View::new(&look_at(DVec3::new(0.0, 0.0, 10.0), DVec3::ZERO, DVec3::Y, 1.0, 0.1), 200, 100)
    }

    #[test]
    fn a_small_box_in_front_covers_a_small_aligned_rect_around_the_centre() {
        let r = covered_rect(&[(DVec3::splat(-0.5), DVec3::splat(0.5))], &view(), 16);
        assert!(r[0] > 0 && r[2] < 200 && r[1] > 0 && r[3] < 100, "{r:?}");
        assert!(r[0] <= 100 && r[2] >= 100 && r[1] <= 50 && r[3] >= 50, "{r:?}");
        assert!(r.iter().all(|v| v % 16 == 0 || *v == 200 || *v == 100), "{r:?}");
    }

    #[test]
    fn a_box_around_the_eye_covers_everything_and_no_box_covers_nothing() {
        assert_eq!(covered_rect(&[(DVec3::splat(-20.0), DVec3::splat(20.0))], &view(), 16), [0, 0, 200, 100]);
        assert_eq!(covered_rect(&[], &view(), 16), [0, 0, 0, 0]);
    }
}
