//! The compute passes (lighting, tile culling, surface lighting) on a device with only the limits
//! Vulkan guarantees (the Required Limits table): 4 storage buffers and 4 storage images per stage,
//! 12 uniform buffers, 16 sampled images, 128 resources, 128 invocations per workgroup, 16 KiB of
//! shared memory and of uniform buffer range, 128 bytes of push constants. Every shader variant a
//! pass may take there fits them, and the images are those of the unrestricted device.

mod common;

use illume::camera::View;
use illume::compare::max_abs_diff;
use illume::gpu::reflection::{DescriptorKind, WorkgroupDim, VARIANTS};
use illume::options::{Culling, Shading, ShadingMethod};
use illume::passes::needs::{self, SurfaceFetch};
use illume::scene::builtin::Builtin;
use illume::{Context, GpuScene, RenderOptions, Scene};

/// Vulkan 1.3's required value of every limit (the compute passes' among them).
fn guaranteed(c: &mut illume::vulkan::Capabilities) {
    illume::vulkan::profile::set_required_limits(&mut c.limits);
}

/// Descriptors of `kind` a variant declares.
fn count(v: &illume::gpu::reflection::ShaderVariant, kind: DescriptorKind) -> u32 {
    v.bindings.iter().filter(|b| b.kind == kind).map(|b| b.count).sum()
}

fn compute_variants(file: &str) -> impl Iterator<Item = &'static illume::gpu::reflection::ShaderVariant> + '_ {
    VARIANTS.iter().filter(move |v| v.name.starts_with(&format!("{file}.")))
}

#[test]
fn every_compute_variant_a_pass_takes_on_the_guaranteed_limits_fits_them() {
    let ctx = common::gpu::real_restricted(guaranteed);
    let caps = &ctx.device.capabilities;
    let l = caps.limits;
    let fits = |v: &illume::gpu::reflection::ShaderVariant| {
        let (sb, si) = (count(v, DescriptorKind::StorageBuffer), count(v, DescriptorKind::StorageImage));
        let (ub, tex) = (count(v, DescriptorKind::UniformBuffer), count(v, DescriptorKind::SampledImages));
        let sampled = count(v, DescriptorKind::SampledImage);
        assert!(sb <= l.max_per_stage_descriptor_storage_buffers, "{}: {sb} storage buffers", v.name);
        assert!(si <= l.max_per_stage_descriptor_storage_images, "{}: {si} storage images", v.name);
        assert!(ub <= l.max_per_stage_descriptor_uniform_buffers, "{}: {ub} uniform buffers", v.name);
        assert!(tex + sampled <= l.max_per_stage_descriptor_sampled_images, "{}", v.name);
        assert!(tex <= l.max_per_stage_descriptor_samplers, "{}", v.name);
        assert!(sb + si + ub + tex + sampled <= l.max_per_stage_resources, "{}", v.name);
        for b in v.bindings {
            assert!(b.uniform_bytes.unwrap_or(0) <= l.max_uniform_buffer_range as usize, "{}: {}", v.name, b.name);
        }
        assert!(v.push_constants.map_or(0, |p| p.bytes) <= l.max_push_constants_size as usize, "{}", v.name);
    };
    let mut seen = 0;
    for file in ["lighting.comp", "tile_culling.comp"] {
        for v in compute_variants(file) {
            fits(v);
            seen += 1;
        }
    }
    // Surface lighting: the variant the pass picks for each method and material inputs, with the
    // storage-buffer count the choice assumes equal to what the variant declares.
    for v in compute_variants("surface_lighting.comp") {
        let method = if v.name.contains(".m0") { ShadingMethod::Flat } else { ShadingMethod::Gouraud };
        let inputs = v.name.contains("t1");
        let fetch = match &v.name[v.name.len() - 2..] {
            "f0" => SurfaceFetch::Storage,
            "f1" => SurfaceFetch::Uniform,
            "f2" => SurfaceFetch::UniformMaterials,
            other => panic!("{}: {other}", v.name),
        };
        assert_eq!(count(v, DescriptorKind::StorageBuffer), needs::surface_storage_buffers(method, inputs, fetch), "{}", v.name);
        if needs::surface_fetch(caps, method, inputs, 4, 4).unwrap() == fetch {
            fits(v);
            seen += 1;
        }
    }
    assert_eq!(seen, 36 + 18 + 4);
    // Workgroups: the surface lighting and tile culling passes' fixed 64, the lighting pass's sizes
    // as chosen for this device (specialisation constants) within its limits.
    for v in compute_variants("surface_lighting.comp").chain(compute_variants("tile_culling.comp")) {
        let [x, y, z] = v.workgroup.unwrap().map(|d| if let WorkgroupDim::Fixed(n) = d { n } else { 0 });
        assert!(x * y * z <= 128 && x <= 128, "{}: {x}×{y}×{z}", v.name);
    }
    assert_eq!((needs::narrow_strip(128), needs::tile_rows(128)), (32, 8));
    assert_eq!((needs::narrow_strip(256), needs::tile_rows(256)), (64, 16));
    // In-pass culling's shared memory: its list and the tile's bounds and counts.
    let shared = 4 * (illume::gpu::interface::SHARED_TILE_LIGHTS + 3 + 3 + 1 + 1);
    assert!(shared <= l.max_compute_shared_memory_size, "{shared} bytes of shared memory");
    common::gpu::assert_clean_teardown(ctx, "no render");
}

/// More than 170 lights (the uniform blocks' capacity) with flat material-input shading and 4
/// storage buffers: an error naming the limit.
#[test]
fn surface_lighting_past_the_uniform_blocks_on_4_storage_buffers_is_an_error_naming_the_limit() {
    let ctx = common::gpu::real_restricted(guaranteed);
    let caps = &ctx.device.capabilities;
    assert_eq!(needs::surface_fetch(caps, ShadingMethod::Flat, true, 256, 170).unwrap(), SurfaceFetch::Uniform);
    assert_eq!(needs::surface_fetch(caps, ShadingMethod::Gouraud, false, 1000, 1000).unwrap(), SurfaceFetch::Storage);
    // Any number of lights where only the materials need a uniform block.
    for (method, inputs) in [(ShadingMethod::Flat, false), (ShadingMethod::Gouraud, true)] {
        assert_eq!(needs::surface_fetch(caps, method, inputs, 256, 5000).unwrap(), SurfaceFetch::UniformMaterials);
        assert!(needs::surface_fetch(caps, method, inputs, 257, 1).is_err());
    }
    let err = needs::surface_fetch(caps, ShadingMethod::Flat, true, 4, 171).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "Flat shading with material inputs of 4 materials and 171 lights needs 6 storage buffers per shader stage \
             (5 with at most 256 materials, 4 with at most 170 lights too); {} has 4 (maxPerStageDescriptorStorageBuffers)",
            caps.name
        )
    );
    let full = common::gpu::real_context();
    assert_eq!(needs::surface_fetch(&full.device.capabilities, ShadingMethod::Flat, true, 4, 4).unwrap(), SurfaceFetch::Storage);
    drop(full);
    common::gpu::assert_clean_teardown(ctx, "no render");
}

fn asset(path: &str) -> (Scene, View) {
    let scene = illume::scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let view = View::new(&scene.cameras[0], 160, 120);
    (scene, view)
}

fn render(ctx: &Context, scene: &Scene, view: &View, options: &RenderOptions) -> Vec<[f32; 4]> {
    let gpu = GpuScene::new(ctx, scene).unwrap();
    ctx.render(scene, &gpu, view, options).unwrap().pixels
}

/// The default scene, the textured example (material inputs: tint and glow images, COLOR_0) and a
/// field of 48 lights (tiled culling), with Phong, Gouraud and flat shading, culling in its own pass,
/// off (strips) and in the lighting pass.
#[test]
fn on_the_guaranteed_limits_every_method_renders_the_unrestricted_image() {
    let full = common::gpu::real_context();
    let ctx = common::gpu::real_restricted(guaranteed);
    assert_eq!(ctx.device.info.max_compute_workgroup_invocations, 128);
    let field = Builtin::LightField { lights: 48, spheres_per_side: 2, segments: 16 }.build().unwrap();
    let scenes =
        [asset("assets/default.gltf"), asset("assets/examples/textured.gltf"), (field.scene.clone(), field.view(160, 120))];
    // The variants these renders take: materials from a uniform block, and for flat shading with
    // material inputs the lights too.
    let caps = &ctx.device.capabilities;
    let fetch = |m, inputs| needs::surface_fetch(caps, m, inputs, 4, 4).unwrap();
    assert_eq!(fetch(ShadingMethod::Flat, true), SurfaceFetch::Uniform);
    assert_eq!(fetch(ShadingMethod::Flat, false), SurfaceFetch::UniformMaterials);
    assert_eq!(fetch(ShadingMethod::Gouraud, true), SurfaceFetch::UniformMaterials);
    assert!(scenes[1].0.has_surface_inputs() && !scenes[0].0.has_surface_inputs());
    for (scene, view) in &scenes {
        for m in [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat] {
            for culling in [Culling::TilePass, Culling::Off, Culling::InPass] {
                let options = RenderOptions { shading: Shading::All(m), culling, ..Default::default() };
                let (a, b) = (render(&full, scene, view, &options), render(&ctx, scene, view, &options));
                let d = max_abs_diff(&a, &b, 4);
                // In-pass culling appends a tile's lights in the order its invocations find them, and a
                // tile of two 16×8 workgroups tests them in another order than one of 16×16: the same
                // lights summed in another order, a difference of f32 rounding.
                let tolerance = if culling == Culling::InPass { 1e-6 } else { 0.0 };
                assert!(d <= tolerance, "{m:?} {culling:?}: {d}");
                if d > 0.0 {
                    println!("{m:?} {culling:?}: largest difference {d:e}");
                }
            }
        }
    }
    common::gpu::assert_clean(&full, "the unrestricted renders");
    common::gpu::assert_clean_teardown(ctx, "renders on the guaranteed limits");
}
