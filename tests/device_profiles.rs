//! Device profiles: the engine run as the Vulkan 1.3 minimum device and as a discrete GPU described
//! in a Khronos Vulkan Profiles file, on lavapipe. A profile narrows what the engine reads before
//! the device is made, so these check the effective capabilities against the spec's values and the
//! profile's, and that what renders under a profile draws the image the real device draws.

mod common;

use illume::compare::max_abs_diff;
use illume::options::{Shading, ShadingMethod};
use illume::passes::needs::Fallback;
use illume::scene::builtin::{BuiltScene, Builtin};
use illume::vulkan::profile::{self, Bound, DeviceProfile, LIMITS, MINIMUM_KEEPS};
use illume::vulkan::Feature;
use illume::{Context, ContextOptions, GpuScene, RenderOptions, RenderOutput};
use std::path::Path;
use std::sync::atomic::Ordering;

fn profiled(profile: DeviceProfile) -> Context {
    common::gpu::context_with(ContextOptions { device_profile: Some(profile), ..common::gpu::options() })
}

/// A context on the device's own capabilities, whatever ILLUME_DEVICE_PROFILE says.
fn unprofiled() -> Context {
    common::gpu::real_context()
}

fn discrete_gpu() -> DeviceProfile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/device-profiles/discrete-gpu.json");
    DeviceProfile::from_file(&path).unwrap()
}

fn render(ctx: &Context, built: &BuiltScene, m: ShadingMethod) -> RenderOutput {
    let gpu = GpuScene::new(ctx, &built.scene).unwrap();
    let options = RenderOptions { shading: Shading::All(m), ..Default::default() };
    ctx.render(&built.scene, &gpu, &built.view(160, 120), &options).unwrap()
}

#[test]
fn the_minimum_profile_clamps_every_limit_to_the_required_value_and_keeps_one_optional_feature() {
    let real = unprofiled();
    let ctx = profiled(DeviceProfile::minimum());
    let (r, c) = (&real.device.capabilities, &ctx.device.capabilities);
    assert_eq!(c.profile.as_deref(), Some("minimum"));
    for limit in LIMITS {
        let (device, effective) = (profile::read(&r.limits, limit), profile::read(&c.limits, limit));
        for i in 0..3 {
            let expected = match limit.bound {
                Bound::Max => limit.required[i].min(device[i]),
                Bound::Min => limit.required[i].max(device[i]),
            };
            assert_eq!(effective[i], expected, "{}[{i}]: lavapipe {}, required {}", limit.name, device[i], limit.required[i]);
        }
    }
    // Where lavapipe is generous, the minimum is what the engine now sees.
    assert_eq!(c.limits.max_color_attachments, 4);
    assert_eq!(c.limits.max_per_stage_descriptor_storage_buffers, 4);
    assert_eq!(c.limits.max_compute_work_group_invocations, 128);
    assert_eq!(c.limits.max_image_dimension2_d, 4096);
    assert_eq!(c.max_memory_allocation_size, 1 << 30);
    for f in [Feature::PipelineStatisticsQuery, Feature::ShaderStorageImageExtendedFormats, Feature::FullDrawIndexUint32] {
        assert!(r.has_feature(f), "lavapipe has {f:?}, so the minimum visibly takes it away");
        assert!(!c.has_feature(f), "the minimum keeps {f:?}");
    }
    for f in MINIMUM_KEEPS {
        assert!(c.has_feature(f), "the minimum lost {f:?}");
    }
    // The fallbacks a minimum device makes the context take.
    for fallback in [
        Fallback::F16Normals,
        Fallback::NoSubgroupOps,
        Fallback::HostTiming,
        Fallback::NarrowWorkgroups,
        Fallback::SurfaceUniformFetch,
        Fallback::GBufferTwoDraws,
        Fallback::BlendLayer,
    ] {
        assert!(ctx.fallbacks().contains(&fallback), "{fallback:?} not taken: {:?}", ctx.fallbacks());
    }
    assert!(!ctx.device.info.pipeline_statistics_query);
    // lavapipe itself takes none of the passes' fallbacks.
    assert!(real.fallbacks().is_empty(), "lavapipe takes {:?}", real.fallbacks());
    common::gpu::assert_clean_teardown(ctx, "a minimum-profile context");
}

#[test]
fn the_discrete_gpu_profile_draws_the_same_images_through_non_coherent_memory() {
    let real = unprofiled();
    let ctx = profiled(discrete_gpu());
    let c = &ctx.device.capabilities;
    assert_eq!(c.memory.memory_type_count, 4);
    assert_eq!(c.memory.memory_heap_count, 3);
    use ash::vk::MemoryPropertyFlags as F;
    assert!(c.memory.memory_types[2].property_flags.contains(F::HOST_CACHED));
    assert!(!c.memory.memory_types[2].property_flags.contains(F::HOST_COHERENT));
    // A limit the profile states beyond the device stays the device's.
    assert_eq!(c.limits.max_image_dimension2_d, real.device.capabilities.limits.max_image_dimension2_d.min(32768));
    assert_eq!(c.limits.max_color_attachments, real.device.capabilities.limits.max_color_attachments.min(8));
    let built = Builtin::SphereOnGround { segments: 24 }.build().unwrap();
    for m in [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat, ShadingMethod::Forward] {
        let (a, b) = (render(&real, &built, m), render(&ctx, &built, m));
        let d = max_abs_diff(&a.pixels, &b.pixels, 4);
        assert!(d.is_finite(), "{m:?}: a non-finite pixel");
        assert_eq!(d, 0.0, "{m:?}: the discrete-GPU profile draws another image");
    }
    // Read-back memory is cached and not coherent there: every read invalidated the host's cache,
    // and every upload was flushed.
    let ops = &ctx.device.host_cache_operations;
    assert!(ops.invalidations.load(Ordering::Relaxed) > 0, "no invalidation of non-coherent read-back memory");
    assert!(ops.flushes.load(Ordering::Relaxed) > 0, "no flush of non-coherent upload memory");
    common::gpu::assert_clean(&real, "the unprofiled renders");
    common::gpu::assert_clean_teardown(ctx, "renders under the discrete-GPU profile");
}

#[test]
fn a_profile_file_that_cannot_be_used_is_one_plain_line() {
    let dir = tempfile::tempdir().unwrap();
    let missing = DeviceProfile::from_file(&dir.path().join("none.json")).unwrap_err().to_string();
    assert!(missing.contains("none.json: no such file"), "{missing}");
    std::fs::write(
        dir.path().join("bad.json"),
        r#"{"capabilities": {"a": {"properties": {"VkPhysicalDeviceProperties": {"limits": {"maxColorAttachments": "many"}}}}}}"#,
    )
    .unwrap();
    let ctx_err = Context::new(&ContextOptions {
        device_profile: Some(DeviceProfile::from_file(&dir.path().join("bad.json")).unwrap()),
        ..common::gpu::options()
    })
    .err()
    .expect("a limit that is not a number is refused")
    .to_string();
    assert!(ctx_err.contains("maxColorAttachments is not a non-negative number") && !ctx_err.contains('\n'), "{ctx_err}");
}

#[test]
fn the_minimum_device_draws_the_images_of_the_real_one_within_one_code() {
    // Every method on the default scene (glTF, four light kinds), the textured example (material
    // inputs: the G-buffer in two draws there, tint and glow as sampled images), a 48-light field
    // (tiled culling, and culling off) and a sphere on a ground plane. The minimum's fallbacks that
    // change arithmetic are f16 normals (RG16_SNORM storage is optional) and, for blended meshes,
    // the RGBA16F blend layer; everything else draws bit-identical images.
    let real = unprofiled();
    let minimum = profiled(DeviceProfile::minimum());
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut scenes: Vec<(String, illume::scene::Scene, illume::camera::View)> = Vec::new();
    for file in ["default.gltf", "examples/textured.gltf"] {
        let scene = illume::scene::load(&assets.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let view = illume::camera::View::new(&scene.cameras[0], 160, 120);
        scenes.push((file.to_string(), scene, view));
    }
    for builtin in
        [Builtin::LightField { lights: 48, spheres_per_side: 2, segments: 16 }, Builtin::SphereOnGround { segments: 24 }]
    {
        let built = builtin.build().unwrap();
        let view = built.view(160, 120);
        scenes.push((format!("{builtin:?}"), built.scene, view));
    }
    let mut worst = 0u8;
    let mut identical = 0;
    let mut renders = 0;
    for (name, scene, view) in &scenes {
        let (gpu_real, gpu_min) = (GpuScene::new(&real, scene).unwrap(), GpuScene::new(&minimum, scene).unwrap());
        for m in [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat, ShadingMethod::Forward] {
            for culling in [illume::options::Culling::default(), illume::options::Culling::Off] {
                let options = RenderOptions { shading: Shading::All(m), culling, ..Default::default() };
                let a = real.render(scene, &gpu_real, view, &options).unwrap_or_else(|e| panic!("{name} {m:?}: {e}"));
                let b = minimum.render(scene, &gpu_min, view, &options).unwrap_or_else(|e| panic!("{name} {m:?} minimum: {e}"));
                assert!(max_abs_diff(&a.pixels, &b.pixels, 4).is_finite(), "{name} {m:?}: a non-finite pixel");
                let d = common::images::max_code_difference(&a.pixels, &b.pixels);
                println!("{name} {m:?} {culling:?}: {d} codes");
                worst = worst.max(d);
                identical += (a.pixels == b.pixels) as usize;
                renders += 1;
            }
        }
    }
    println!("{identical} of {renders} renders bit-identical; the largest difference {worst} codes");
    assert!(worst <= 1, "the minimum device's images are {worst} codes off the real device's");
    common::gpu::assert_clean(&real, "the real device's renders");
    common::gpu::assert_clean_teardown(minimum, "the minimum device's renders");
}

#[test]
fn live_allocations_samplers_and_attachment_sizes_are_checked_against_the_effective_limits() {
    let built = Builtin::SphereOnGround { segments: 8 }.build().unwrap();
    let options = RenderOptions::default();
    // A frame needs more than a handful of allocations alive at once (scene buffers, G-buffer
    // images, the lit image, readback): the one past the limit is refused before the driver sees it.
    let ctx = common::gpu::real_restricted(|c| c.limits.max_memory_allocation_count = 6);
    let err = GpuScene::new(&ctx, &built.scene)
        .and_then(|gpu| ctx.render(&built.scene, &gpu, &built.view(32, 24), &options).map(|_| ()))
        .expect_err("more allocations than the device allows");
    let text = err.to_string();
    assert!(
        text.contains("allows 6 at once (maxMemoryAllocationCount, VUID-vkAllocateMemory-maxMemoryAllocationCount-04101)"),
        "{text}"
    );
    assert_eq!(ctx.device.live.allocations.load(Ordering::Relaxed) as usize, 0, "every allocation freed again");
    common::gpu::assert_clean_teardown(ctx, "an allocation count limit");
    // The textured example makes a sampler per glTF sampler and one for the white texel.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/examples/textured.gltf");
    let scene = illume::scene::load(&path).unwrap();
    let ctx = common::gpu::real_restricted(|c| c.limits.max_sampler_allocation_count = 1);
    let err = GpuScene::new(&ctx, &scene).err().expect("more samplers than the device allows").to_string();
    assert!(
        err.contains("allows 1 at once (maxSamplerAllocationCount, VUID-vkCreateSampler-maxSamplerAllocationCount-04110)"),
        "{err}"
    );
    common::gpu::assert_clean_teardown(ctx, "a sampler count limit");
    // Attachments wider than maxFramebufferWidth, though within maxImageDimension2D.
    let ctx = common::gpu::real_restricted(|c| c.limits.max_framebuffer_width = 100);
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    let err = ctx.render(&built.scene, &gpu, &built.view(160, 24), &options).err().expect("too wide an attachment").to_string();
    assert!(err.contains("an attachment 160 pixels wide") && err.contains("VUID-VkImageCreateInfo-usage-00964"), "{err}");
    ctx.render(&built.scene, &gpu, &built.view(100, 24), &options).unwrap();
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "a framebuffer width limit");
}
