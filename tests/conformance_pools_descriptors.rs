//! The frame's descriptor pools hold what frames take, on a strict driver's terms: each
//! VkDescriptorPool's sets and descriptors of each type are counted, and a set that would exceed its
//! maxSets or a pool size is VK_ERROR_OUT_OF_POOL_MEMORY (vkAllocateDescriptorSets) everywhere,
//! lavapipe included, which itself would allocate beyond. A thousand frames of textured and
//! untextured scenes in changing methods, among them frames of five methods' sets (8 sets and 32
//! storage buffers, more than the first pool holds), keep at most two pools, and one between frames
//! once the pool has grown.

mod common;

use illume::camera::{framing_camera, View};
use illume::gbuffer_layout::GBufferLayout;
use illume::options::{Shading, ShadingMethod};
use illume::scene::builtin::Builtin;
use illume::scene::{AlphaMode, MeshRange};
use illume::{FrameTargets, GpuScene, RenderOptions, Scene};
use std::path::Path;
use std::time::Instant;

const W: u32 = 32;
const H: u32 = 24;
const FRAMES: usize = 1000;

/// The textured example, with a fifth mesh: a copy of its third one with a blended copy of its
/// material. In a plan of flat, Gouraud, Phong and forward for the four, a frame then binds five
/// texture arrays: the G-buffer's, the colour raster pass's for flat, Gouraud and forward, and its
/// blended forward one.
fn textured() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/examples/textured.gltf");
    let mut s = illume::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.meshes.len(), 4, "the example's meshes");
    let m = s.meshes[2].clone();
    let mut material = s.mesh_material(&m).expect("a material").clone();
    material.inputs.alpha_mode = AlphaMode::Blend;
    s.materials.push(material);
    let material = (s.materials.len() - 1) as u32;
    let (first, count) = (m.first_vertex as usize, m.vertex_count as usize);
    let base = s.vertices.len() as u32;
    let vertices: Vec<_> = s.vertices[first..first + count].iter().map(|v| illume::scene::Vertex { material, ..*v }).collect();
    s.vertices.extend(vertices);
    let surface = s.surface[first..first + count].to_vec();
    s.surface.extend(surface);
    let indices: Vec<u32> = s.indices[m.first_index as usize..(m.first_index + m.index_count) as usize]
        .iter()
        .map(|&i| i - m.first_vertex + base)
        .collect();
    s.meshes.push(MeshRange {
        name: "blended copy".into(),
        first_index: s.indices.len() as u32,
        index_count: indices.len() as u32,
        first_vertex: base,
        vertex_count: count as u32,
    });
    s.indices.extend(indices);
    illume::scene::validate::validate(&s).unwrap_or_else(|e| panic!("{e}"));
    s
}

#[test]
fn a_thousand_frames_of_changing_scenes_and_methods_keep_at_most_two_descriptor_pools() {
    let ctx = common::gpu::real_context();
    let textured = textured();
    let plain = Builtin::SphereOnGround { segments: 16 }.build().unwrap().scene;
    let scenes = [(&textured, GpuScene::new(&ctx, &textured).unwrap()), (&plain, GpuScene::new(&ctx, &plain).unwrap())];
    let views = scenes.each_ref().map(|(s, _)| View::new(&framing_camera(s), W, H));
    let targets = FrameTargets::new(&ctx, W, H, GBufferLayout::default()).unwrap();
    use ShadingMethod::{Flat, Forward, Gouraud, Phong};
    // (scene, shading): the three methods on each scene in turn, and the five-array plan.
    let frames: [(usize, Shading); 7] = [
        (0, Shading::All(Phong)),
        (1, Shading::All(Gouraud)),
        (0, Shading::All(Flat)),
        (1, Shading::All(Phong)),
        (0, Shading::All(Gouraud)),
        (1, Shading::All(Flat)),
        (0, Shading::Plan(vec![Flat, Gouraud, Phong, Forward, Phong])),
    ];
    assert_eq!(ctx.descriptor_pools(), 1);
    let (mut most, mut grew_at) = (1, Vec::new());
    let start = Instant::now();
    for frame in 0..FRAMES {
        let (scene, shading) = &frames[frame % frames.len()];
        let options = RenderOptions { shading: shading.clone(), ..Default::default() };
        let (s, gpu) = &scenes[*scene];
        ctx.render_into(s, gpu, &views[*scene], &options, &targets).unwrap_or_else(|e| panic!("frame {frame}: {e}"));
        let pools = ctx.descriptor_pools();
        if pools > 1 {
            grew_at.push(frame);
        }
        most = most.max(pools);
    }
    let took = start.elapsed();
    let first: Vec<_> = grew_at.iter().take(8).collect();
    eprintln!(
        "{FRAMES} frames of {W} × {H} in {took:.1?}; at most {most} pools; more than one after {} frames, the first {first:?}",
        grew_at.len()
    );
    common::gpu::assert_clean(&ctx, "a thousand frames");
    // The first five-array frame outgrows the first pool and takes a second; the next frame starts
    // from one pool that holds it, and no later frame needs more.
    assert_eq!(most, 2, "the pools during the frames");
    assert_eq!(grew_at, [6], "the frames after which there were two pools");
    assert_eq!(ctx.descriptor_pools(), 1, "after the frames");
    common::gpu::assert_clean_teardown(ctx, "a thousand frames");
}
