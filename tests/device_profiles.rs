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
    common::gpu::context_with(ContextOptions { device_profile: None, ..common::gpu::options() })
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
    for fallback in [Fallback::F16Normals, Fallback::NoSubgroupOps, Fallback::HostTiming] {
        assert!(ctx.fallbacks().contains(&fallback), "{fallback:?} not taken: {:?}", ctx.fallbacks());
    }
    assert!(!ctx.device.info.pipeline_statistics_query);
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
