//! A mesh past the device's real limits, unmasked: a 4.5 M-vertex sphere's vertex colours (32 bytes
//! each, 144 MB) exceed lavapipe's 128 MiB maxStorageBufferRange, and a dispatch of one invocation
//! per vertex (70,400 workgroups of 64) or per triangle exceeds its 65,535 maxComputeWorkGroupCount.
//! Gouraud and flat shading must bind within the range and split the dispatches — no validation
//! message (VUID-VkWriteDescriptorSet-descriptorType-00333, VUID-vkCmdDispatch-groupCountX-00386) —
//! and, the sphere being finer than the pixels, match per-pixel Phong shading closely; with vertex
//! colours too, whose surface vertices are read in the same windows.

mod common;

use illume::compare::max_abs_diff;
use illume::options::{Shading, ShadingMethod};
use illume::scene::builtin::Builtin;
use illume::{GpuScene, RenderOptions};

#[test]
fn a_mesh_past_the_storage_range_and_the_workgroup_count_renders_cleanly() {
    let ctx = common::gpu::context();
    let caps = &ctx.device.capabilities;
    let built = Builtin::GlossySphere { segments: 3000 }.build().unwrap();
    let (vertices, triangles) = (built.scene.vertices.len() as u64, built.scene.indices.len() as u64 / 3);
    assert!(vertices * 32 > caps.limits.max_storage_buffer_range as u64, "{vertices} vertices fit the range");
    assert!(vertices.div_ceil(64) > caps.limits.max_compute_work_group_count[0] as u64);
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    assert!(gpu.pieces[0].len() > 1, "the sphere is drawn in pieces");
    let view = built.view(160, 120);
    let render = |m| ctx.render(&built.scene, &gpu, &view, &RenderOptions { shading: Shading::All(m), ..Default::default() });
    let phong = render(ShadingMethod::Phong).unwrap();
    let mut built_gouraud = Vec::new();
    for m in [ShadingMethod::Gouraud, ShadingMethod::Flat] {
        let out = render(m).unwrap();
        if m == ShadingMethod::Gouraud {
            built_gouraud = out.pixels.clone();
        }
        common::gpu::assert_clean(&ctx, &format!("{m:?} over {vertices} vertices, {triangles} triangles"));
        let d = max_abs_diff(&out.pixels, &phong.pixels, 3);
        assert!(d <= 4.0 / 255.0, "{m:?} differs from Phong by {:.2}/255", d * 255.0);
    }
    drop(gpu);

    // With vertex colours (0.5 + 0.5·normal, smooth over the sphere): the surface vertices (48 bytes
    // each) are read in the same windows as the vertices, so a window read at the wrong base would
    // colour the sphere with other vertices' colours.
    let mut coloured = built.scene.clone();
    coloured.surface = coloured
        .vertices
        .iter()
        .map(|v| {
            let c = v.normal.map(|n| 0.5 + 0.5 * n);
            illume::scene::SurfaceVertex { color: [c[0], c[1], c[2], 1.0], ..Default::default() }
        })
        .collect();
    assert!(vertices * 48 > caps.limits.max_storage_buffer_range as u64);
    let gpu = GpuScene::new(&ctx, &coloured).unwrap();
    let render = |m| ctx.render(&coloured, &gpu, &view, &RenderOptions { shading: Shading::All(m), ..Default::default() });
    let phong = render(ShadingMethod::Phong).unwrap();
    let plain = render(ShadingMethod::Gouraud).unwrap();
    assert!(max_abs_diff(&plain.pixels, &built_gouraud, 3) > 0.1, "the colours change the image");
    for m in [ShadingMethod::Gouraud, ShadingMethod::Flat] {
        let out = render(m).unwrap();
        common::gpu::assert_clean(&ctx, &format!("{m:?} over {vertices} coloured vertices"));
        let d = max_abs_diff(&out.pixels, &phong.pixels, 3);
        assert!(d <= 4.0 / 255.0, "{m:?} with vertex colours differs from Phong by {:.2}/255", d * 255.0);
    }
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "a large mesh");
}
