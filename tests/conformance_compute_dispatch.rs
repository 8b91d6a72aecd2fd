//! Compute grids larger than the device's maxComputeWorkGroupCount go in pieces, each its own
//! vkCmdDispatch within the limit (VUID-vkCmdDispatch-groupCountX-00386; vkCmdDispatchBase's base
//! would not lift the limit, VUID-vkCmdDispatchBase-groupCountX-00424), and the pieces cover the grid
//! exactly once. The images under a tiny limit are tests/capabilities.rs's
//! `a_small_workgroup_count_limit_splits_dispatches_and_renders_the_same_image`; here the piece
//! computation itself, and a render whose every dispatch Pipeline::dispatch checks against the limit.

mod common;

use illume::compare::max_abs_diff;
use illume::options::{Shading, ShadingMethod};
use illume::scene::builtin::Builtin;
use illume::vulkan::pipeline::dispatch_pieces;
use illume::{GpuScene, RenderOptions};

#[test]
fn every_piece_is_within_the_limit_and_the_pieces_cover_the_grid_once() {
    for gx in 0..12u32 {
        for gy in 0..7u32 {
            for mx in 1..6u32 {
                for my in 1..4u32 {
                    let pieces = dispatch_pieces([gx, gy], [mx, my]);
                    let mut covered = vec![0u32; (gx * gy) as usize];
                    for p in &pieces {
                        assert!(p.groups[0] >= 1 && p.groups[0] <= mx, "{p:?} of {gx}×{gy} under {mx}×{my}");
                        assert!(p.groups[1] >= 1 && p.groups[1] <= my, "{p:?} of {gx}×{gy} under {mx}×{my}");
                        for y in p.first[1]..p.first[1] + p.groups[1] {
                            for x in p.first[0]..p.first[0] + p.groups[0] {
                                assert!(x < gx && y < gy, "{p:?} leaves the {gx}×{gy} grid");
                                covered[(x + y * gx) as usize] += 1;
                            }
                        }
                    }
                    assert!(covered.iter().all(|&n| n == 1), "{gx}×{gy} under {mx}×{my}: {pieces:?}");
                    // As few pieces as the limit allows.
                    assert_eq!(pieces.len() as u32, gx.div_ceil(mx) * gy.div_ceil(my));
                }
            }
        }
    }
    // A grid within the limit is one piece, the whole grid.
    let one = dispatch_pieces([65535, 3], [65535, 65535]);
    assert_eq!(one.len(), 1);
    assert_eq!((one[0].first, one[0].groups), ([0, 0], [65535, 3]));
    // The per-vertex pass over 4.2 M vertices (64 per workgroup) under the guaranteed 65535.
    let vertices = 4_200_000u32;
    let pieces = dispatch_pieces([vertices.div_ceil(64), 1], [65535, 65535]);
    assert_eq!(pieces.iter().map(|p| p.groups[0]).collect::<Vec<_>>(), [65535, 65625 - 65535]);
    assert_eq!(pieces[1].first, [65535, 0]);
}

/// A scene of more vertices and triangles than 3 workgroups of 64 hold, with tiled culling (48
/// lights): every pass's grid goes in pieces under a 3×2×1 limit.
#[test]
fn under_a_tiny_workgroup_count_limit_every_method_renders_the_unrestricted_image() {
    let full = common::gpu::context();
    let ctx = common::gpu::restricted(|c| c.limits.max_compute_work_group_count = [3, 2, 1]);
    let built = Builtin::LightField { lights: 48, spheres_per_side: 2, segments: 16 }.build().unwrap();
    assert!(built.scene.vertices.len() > 3 * 64 && built.scene.indices.len() / 3 > 3 * 64);
    let view = built.view(160, 120);
    for m in [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat] {
        let options = RenderOptions { shading: Shading::All(m), ..Default::default() };
        let a = full.render(&built.scene, &GpuScene::new(&full, &built.scene).unwrap(), &view, &options).unwrap();
        let b = ctx.render(&built.scene, &GpuScene::new(&ctx, &built.scene).unwrap(), &view, &options).unwrap();
        assert_eq!(max_abs_diff(&a.pixels, &b.pixels, 4), 0.0, "{m:?}");
    }
    common::gpu::assert_clean(&full, "the unrestricted renders");
    common::gpu::assert_clean_teardown(ctx, "renders in dispatch pieces");
}
