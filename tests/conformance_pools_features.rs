//! The material-input shaders pick a texture of their array by the material's texture index. A
//! non-constant index into an array of samplers needs shaderSampledImageArrayDynamicIndexing, which
//! Vulkan does not require (lavapipe lacks it): they pick it by a switch of constant indices
//! (glsl/material_inputs.glsl; passes/needs.rs checks every shader's SPIR-V for it), so a device
//! without the feature draws textured scenes as one with it. The switch needs the index the same
//! over a draw, which one material per mesh range makes it: a scene whose mesh mixes materials
//! under material inputs is refused, naming the mesh.

mod common;

use glam::{DVec2, DVec3, DVec4};
use illume::camera::{framing_camera, View};
use illume::compare::max_abs_diff;
use illume::options::{Shading, ShadingMethod};
use illume::scene::{validate, Material, MaterialInputs, SceneBuilder, Texture, TextureRef};
use illume::vulkan::Feature;
use illume::{Context, GpuScene, RenderOptions, Scene};
use std::path::Path;

const W: u32 = 32;
const H: u32 = 24;
const METHODS: [ShadingMethod; 4] = [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat, ShadingMethod::Forward];

fn render(ctx: &Context, scene: &Scene, method: ShadingMethod) -> illume::Result<Vec<[f32; 4]>> {
    let gpu = GpuScene::new(ctx, scene)?;
    let view = View::new(&framing_camera(scene), W, H);
    let options = RenderOptions { shading: Shading::All(method), ..Default::default() };
    Ok(ctx.render(scene, &gpu, &view, &options)?.pixels)
}

#[test]
fn without_sampled_image_array_dynamic_indexing_textured_scenes_render_the_same_in_every_method() {
    // Not requested (passes/needs.rs checks that no shader needs it); taken away here too, for a
    // device that has it (lavapipe itself reports it absent).
    let full = common::gpu::context();
    assert!(!full.device.capabilities.has_feature(Feature::SampledImageArrayDynamicIndexing), "never enabled");
    let ctx = common::gpu::restricted(|c| c.features.retain(|&f| f != Feature::SampledImageArrayDynamicIndexing));
    let textured = illume::scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/examples/textured.gltf"))
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(textured.has_surface_inputs() && textured.textures.len() > 1, "several textures: several slots are indexed");
    for method in METHODS {
        let (a, b) = (render(&full, &textured, method).unwrap(), render(&ctx, &textured, method).unwrap());
        assert_eq!(max_abs_diff(&a, &b, 4), 0.0, "{method:?}");
    }
    common::gpu::assert_clean(&full, "the unrestricted renders");
    common::gpu::assert_clean_teardown(ctx, "renders without shaderSampledImageArrayDynamicIndexing");
}

#[test]
fn a_mesh_mixing_materials_under_material_inputs_is_refused_naming_the_mesh() {
    let texture = Texture {
        name: "white".into(),
        width: 1,
        height: 1,
        pixels: vec![255; 4],
        color_space: illume::scene::surface::ColorSpace::Srgb,
        sampler: Default::default(),
    };
    let mut b = SceneBuilder::new();
    let t = b.texture(texture);
    let textured = b.material(Material {
        inputs: MaterialInputs { base_color: Some(TextureRef::new(t)), ..Default::default() },
        ..Material::default()
    });
    let plain = b.material(Material::default());
    let uv = [DVec2::ZERO, DVec2::X, DVec2::Y];
    b.textured_quad(DVec3::ZERO, DVec3::X, DVec3::Y, uv, [DVec4::ONE; 3], textured);
    b.quad(DVec3::Z, DVec3::X, DVec3::Y, plain);
    b.scene_mesh_name(0, "the textured quad");
    let mut scene = b.build().expect("one material per mesh is valid");
    // One of the textured quad's vertices takes the other material: its draw's texture index would
    // differ between its triangles.
    scene.vertices[3].material = plain;
    let err = validate::validate(&scene).unwrap_err();
    assert_eq!(
        err,
        "the textured quad: its vertices have materials 0 and 1; with textures or vertex colours a mesh draws with \
         one material (its texture index must be dynamically uniform)"
    );
}
