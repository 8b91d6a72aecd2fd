//! The graphics passes on a device that allows only what Vulkan 1.3 requires of every device:
//! blending into the lit image (RGBA32F need not blend: VUID-VkGraphicsPipelineCreateInfo-
//! renderPass-06062) and the G-buffer's six colour attachments (every device allows four:
//! VUID-VkPipelineRenderingCreateInfo-colorAttachmentCount-09533). Each fallback's image is compared
//! with the unrestricted render of the same frame, and each refusal with its one-line error. Every
//! test also fails on any validation message.

mod common;

use ash::vk;
use glam::{DVec3, DVec4};
use illume::camera::View;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::options::{GBufferRead, Shading, ShadingMethod};
use illume::passes::gbuffer::GBufferDraws;
use illume::passes::raster::VERTEX_LAYOUT;
use illume::passes::raster_color::BlendTarget;
use illume::scene::{AlphaMode, Material, MaterialInputs, Scene, SceneBuilder, SurfaceVertex};
use illume::vulkan::pipeline::{Blending, GraphicsTargets, Pipeline};
use illume::vulkan::{Capabilities, FormatUse};
use illume::{Context, Error, GpuScene, RenderOptions, RenderOutput};

fn textured() -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/examples/textured.gltf");
    illume::scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn render(ctx: &Context, scene: &Scene, view: &View, options: &RenderOptions, what: &str) -> RenderOutput {
    let gpu = GpuScene::new(ctx, scene).unwrap_or_else(|e| panic!("{what}: upload: {e}"));
    let out = ctx.render(scene, &gpu, view, options).unwrap_or_else(|e| panic!("{what}: {e}"));
    common::gpu::assert_clean(ctx, what);
    out
}

/// Every limit lowered to the least Vulkan 1.3 requires of a device (the graphics passes' among them).
fn required_minimum(c: &mut Capabilities) {
    illume::vulkan::profile::set_required_limits(&mut c.limits);
}

/// RGBA32F without COLOR_ATTACHMENT_BLEND (which the spec does not require of it).
fn no_float32_blend(c: &mut Capabilities) {
    c.remove_format_uses(vk::Format::R32G32B32A32_SFLOAT, &[FormatUse::BlendedColorAttachment]);
}

#[test]
fn blended_meshes_blend_into_a_layer_where_the_lit_image_cannot_blend() {
    // With the required-minimum limits too: under Phong meshes, the G-buffer is drawn in two.
    let restricted = common::gpu::real_restricted(|c| {
        no_float32_blend(c);
        required_minimum(c);
    });
    let full = common::gpu::real_context();
    // The textured example with its red and blue objects half transparent over the opaque rest,
    // deferred and forward underneath.
    let mut scene = textured();
    for m in [0, 2] {
        scene.materials[m].inputs.alpha_mode = AlphaMode::Blend;
        scene.materials[m].inputs.base_color_factor.w = 0.5;
    }
    let view = View::new(&scene.cameras[0], 160, 120);
    for method in [ShadingMethod::Phong, ShadingMethod::Forward] {
        let options = RenderOptions { shading: Shading::All(method), ..Default::default() };
        let want = render(&full, &scene, &view, &options, "blended, lit image");
        let got = render(&restricted, &scene, &view, &options, "blended, layer");
        let unblended = {
            let mut opaque = scene.clone();
            opaque.materials.iter_mut().for_each(|m| m.inputs.alpha_mode = AlphaMode::Opaque);
            render(&full, &opaque, &view, &options, "opaque")
        };
        // The frame blends something at all, and the layer changes only what the blend covers.
        assert!(common::images::max_code_difference(&want.pixels, &unblended.pixels) > 10, "{method:?}: nothing blended");
        let (mut blended, mut same) = (0, 0);
        for (w, g) in want.pixels.iter().zip(&got.pixels) {
            if w == g {
                same += 1;
            } else {
                blended += 1;
            }
        }
        // f16 layers: within one 8-bit code of the lit-image blend.
        let d = common::images::max_code_difference(&want.pixels, &got.pixels);
        println!("{method:?}: {blended} pixels differ in f32, {same} are bit-identical; 8-bit codes differ by at most {d}");
        assert!(d <= 1, "{method:?}: the layer's image is {d} codes off the lit-image blend");
    }
    assert_eq!(BlendTarget::choose(&restricted.device.capabilities).unwrap(), BlendTarget::Layer);
    assert_eq!(BlendTarget::choose(&full.device.capabilities).unwrap(), BlendTarget::LitImage);
}

#[test]
fn the_layer_blends_half_transparent_planes_as_computed_by_hand() {
    // Unlit, emission only: an opaque blue plane at z = 0, then half-transparent planes at z = 0.5
    // (green) and z = 1 (red, nearest): c = ½·red + ½·(½·green + ½·blue) = (0.5, 0.25, 0.25).
    let mut b = SceneBuilder::new().background(DVec3::ZERO);
    let flat = |ke: DVec3, alpha: f64, mode: AlphaMode| Material {
        kd: DVec3::ZERO,
        ks: DVec3::ZERO,
        ka: DVec3::ZERO,
        emissive: ke,
        inputs: MaterialInputs { base_color_factor: DVec4::new(1.0, 1.0, 1.0, alpha), alpha_mode: mode, ..Default::default() },
        ..Material::default()
    };
    let (red, green) = (b.material(flat(DVec3::X, 0.5, AlphaMode::Blend)), b.material(flat(DVec3::Y, 0.5, AlphaMode::Blend)));
    let blue = b.material(flat(DVec3::Z, 1.0, AlphaMode::Opaque));
    for (z, m) in [(1.0, red), (0.5, green), (0.0, blue)] {
        b.quad(DVec3::new(-1.0, -1.0, z), DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), m);
    }
    let mut scene = b.build().expect("valid scene");
    scene.surface = vec![SurfaceVertex::default(); scene.vertices.len()];
    let view = View::new(&illume::camera::look_at(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, DVec3::Y, 0.5, 0.1), 32, 32);
    let ctx = common::gpu::real_restricted(no_float32_blend);
    for method in [ShadingMethod::Phong, ShadingMethod::Gouraud] {
        let options = RenderOptions { shading: Shading::All(method), ..Default::default() };
        let out = render(&ctx, &scene, &view, &options, "hand-computed blend");
        let p = out.pixels[16 * 32 + 16];
        let want = [0.5, 0.25, 0.25];
        assert!((0..3).all(|c| (p[c] - want[c]).abs() < 1e-3), "{method:?}: got {p:?}, want {want:?}");
    }
}

#[test]
fn without_a_blendable_format_blending_is_an_error_naming_the_format() {
    let ctx = common::gpu::real_restricted(|c| {
        no_float32_blend(c);
        c.remove_format_uses(vk::Format::R16G16B16A16_SFLOAT, &[FormatUse::BlendedColorAttachment]);
    });
    let mut scene = textured();
    scene.materials[0].inputs.alpha_mode = AlphaMode::Blend;
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let view = View::new(&scene.cameras[0], 32, 24);
    match ctx.render(&scene, &gpu, &view, &RenderOptions::default()) {
        Err(Error::Unsupported(m)) => {
            assert!(m.contains("alpha blending") && m.contains("R16G16B16A16_SFLOAT as") && m.contains("lacks it"), "{m}");
            assert!(!m.contains('\n'), "{m}");
        }
        other => panic!("expected Unsupported, got {:?}", other.map(|_| ())),
    }
    common::gpu::assert_clean(&ctx, "no blendable format");
}

#[test]
fn a_pipeline_refuses_blending_and_attachments_the_device_lacks() {
    let ctx = common::gpu::real_restricted(|c| {
        no_float32_blend(c);
        required_minimum(c);
    });
    let cache = ctx.pipelines.cache.raw;
    let variant = |name: &str| illume::gpu::reflection::variant(name).unwrap();
    let (vs, fs) = (variant("raster_color.vert.m2t0"), variant("raster_color.frag.m2t0"));
    let depth_format = vk::Format::D32_SFLOAT;
    let make = |formats: &[vk::Format], blending| {
        let targets = GraphicsTargets { color_formats: formats, depth_format, blending };
        Pipeline::graphics(&ctx.device, cache, vs, fs, &VERTEX_LAYOUT, &targets, &[], "test pipeline").map(|_| ())
    };
    let float32 = vk::Format::R32G32B32A32_SFLOAT;
    match make(&[float32], Blending::Over) {
        Err(Error::Unsupported(m)) => assert!(m.contains("VUID-VkGraphicsPipelineCreateInfo-renderPass-06062"), "{m}"),
        other => panic!("blending into RGBA32F: expected Unsupported, got {other:?}"),
    }
    match make(&[float32; 5], Blending::Opaque) {
        Err(Error::Unsupported(m)) => {
            assert!(m.contains("5 colour attachments") && m.contains("colorAttachmentCount-09533"), "{m}")
        }
        other => panic!("five attachments: expected Unsupported, got {other:?}"),
    }
    // What the device has is made as before: opaque RGBA32F, blending into RGBA16F.
    make(&[float32], Blending::Opaque).expect("opaque RGBA32F");
    make(&[vk::Format::R16G16B16A16_SFLOAT], Blending::Over).expect("blending into RGBA16F");
    common::gpu::assert_clean(&ctx, "pipeline checks");
}

#[test]
fn the_gbuffer_in_two_draws_is_the_gbuffer_of_one() {
    let restricted = common::gpu::real_restricted(required_minimum);
    let full = common::gpu::real_context();
    let scene = textured();
    assert!(scene.has_surface_inputs());
    let view = View::new(&scene.cameras[0], 160, 120);
    // The default layout with and without mesh ids, and the widest layout (every first-draw variant
    // is per layout).
    let wide = GBufferLayout { position: PositionEncoding::F32, normal: NormalEncoding::F32 };
    for (read_gbuffer, layout) in [
        (GBufferRead::SurfacesAndMeshes, GBufferLayout::default()),
        (GBufferRead::Surfaces, GBufferLayout::default()),
        (GBufferRead::SurfacesAndMeshes, wide),
    ] {
        let options = RenderOptions { shading: Shading::All(ShadingMethod::Phong), read_gbuffer, layout, ..Default::default() };
        let want = render(&full, &scene, &view, &options, "G-buffer in one draw");
        let got = render(&restricted, &scene, &view, &options, "G-buffer in two draws");
        assert!(want.pixels == got.pixels, "{read_gbuffer:?}: the lit image differs");
        let (w, g) = (want.gbuffer.as_ref().unwrap(), got.gbuffer.as_ref().unwrap());
        assert!(w.tint.is_some() && (read_gbuffer == GBufferRead::Surfaces || w.mesh.is_some()));
        assert!(w.position == g.position && w.normal == g.normal, "{read_gbuffer:?}: positions or normals differ");
        assert!(w.material == g.material && w.mesh == g.mesh, "{read_gbuffer:?}: material words or mesh ids differ");
        assert!(w.tint == g.tint, "{read_gbuffer:?}: tints differ");
        assert!(w.encoded.position == g.encoded.position && w.encoded.normal == g.encoded.normal);
    }
    // Untextured, with mesh ids: four attachments, one more than a draw may write beside the
    // Materials buffer on such a device.
    let mut plain = scene.clone();
    plain.surface.clear();
    plain.textures.clear();
    plain.materials.iter_mut().for_each(|m| m.inputs = MaterialInputs::default());
    assert!(!plain.has_surface_inputs());
    let options = RenderOptions {
        shading: Shading::All(ShadingMethod::Phong),
        read_gbuffer: GBufferRead::SurfacesAndMeshes,
        ..Default::default()
    };
    let want = render(&full, &plain, &view, &options, "untextured G-buffer in one draw");
    let got = render(&restricted, &plain, &view, &options, "untextured G-buffer in two draws");
    let (w, g) = (want.gbuffer.as_ref().unwrap(), got.gbuffer.as_ref().unwrap());
    assert!(want.pixels == got.pixels && w.mesh.is_some() && w.tint.is_none(), "untextured: the lit image differs");
    assert!(w.position == g.position && w.normal == g.normal && w.material == g.material && w.mesh == g.mesh);
    let caps = &restricted.device.capabilities;
    assert_eq!(GBufferDraws::choose(caps, true, true).unwrap(), GBufferDraws::Two);
    assert_eq!(GBufferDraws::choose(caps, false, true).unwrap(), GBufferDraws::Two);
    assert_eq!(GBufferDraws::choose(caps, true, false).unwrap(), GBufferDraws::Two);
    assert_eq!(GBufferDraws::choose(caps, false, false).unwrap(), GBufferDraws::One);
    assert_eq!(GBufferDraws::choose(&full.device.capabilities, true, true).unwrap(), GBufferDraws::One);
}

#[test]
fn a_gbuffer_that_fits_no_draw_is_an_error_naming_the_limit() {
    let ctx = common::gpu::real_context();
    // Three attachments a draw: position, normal, material word; then tint, glow, mesh ids.
    let mut caps = ctx.device.capabilities.clone();
    caps.limits.max_color_attachments = 3;
    assert_eq!(GBufferDraws::choose(&caps, true, true).unwrap(), GBufferDraws::Two);
    // Two: the first draw alone is too much.
    caps.limits.max_color_attachments = 2;
    match GBufferDraws::choose(&caps, true, true) {
        Err(Error::Unsupported(m)) => {
            assert!(m.contains("needs 3 colour attachments") && m.contains("maxColorAttachments"), "{m}")
        }
        other => panic!("expected Unsupported, got {other:?}"),
    }
    // The combined output resources count the Materials buffer the fragment shader reads too.
    let mut caps = ctx.device.capabilities.clone();
    caps.limits.max_fragment_combined_output_resources = 3;
    match GBufferDraws::choose(&caps, false, false) {
        Err(Error::Unsupported(m)) => assert!(m.contains("maxFragmentCombinedOutputResources"), "{m}"),
        other => panic!("expected Unsupported, got {other:?}"),
    }
}

/// What a test takes away from the device.
type Restriction = fn(&mut Capabilities);

#[test]
fn a_pipeline_refuses_more_descriptors_per_stage_than_the_device_allows() {
    // The forward fragment shader reads colours, materials and lights (3 storage buffers) and, with
    // material inputs, samples its material's 3 textures.
    let variant = |name: &str| illume::gpu::reflection::variant(name).unwrap();
    let (vs, fs) = (variant("raster_color.vert.m2t1"), variant("raster_color.frag.m2t1"));
    let targets = GraphicsTargets {
        color_formats: &[vk::Format::R32G32B32A32_SFLOAT],
        depth_format: vk::Format::D32_SFLOAT,
        blending: Blending::Opaque,
    };
    let restrictions: [(Restriction, &str); 4] = [
        (|c| c.limits.max_per_stage_descriptor_storage_buffers = 2, "3 storage buffer descriptors in the fragment stage"),
        (|c| c.limits.max_per_stage_descriptor_samplers = 2, "3 sampler descriptors in the fragment stage"),
        (|c| c.limits.max_per_stage_resources = 6, "7 resources in the fragment stage"),
        (
            |c| c.limits.max_fragment_combined_output_resources = 3,
            "4 colour attachments, storage buffers and storage images in the fragment stage",
        ),
    ];
    for (restrict, want) in restrictions {
        let ctx = common::gpu::real_restricted(restrict);
        let made =
            Pipeline::graphics(&ctx.device, ctx.pipelines.cache.raw, vs, fs, &VERTEX_LAYOUT, &targets, &[], "test pipeline");
        match made.map(|_| ()) {
            Err(Error::Unsupported(m)) => assert!(m.contains(want) && m.contains("max") && !m.contains('\n'), "{m}"),
            other => panic!("{want}: expected Unsupported, got {other:?}"),
        }
        common::gpu::assert_clean(&ctx, want);
    }
}
