//! The capability gate: the engine run against a device with capabilities taken away (features,
//! format uses, subgroup operations, timestamps, limits, memory flags), each expecting the fallback
//! (with the image still right: equal to the unrestricted render, or within a stated tolerance of
//! it) or the error naming what is missing. Every test also fails on any validation message.

mod common;

use illume::compare::max_abs_diff;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding};
use illume::options::{Culling, Shading, ShadingMethod};
use illume::passes::needs::Fallback;
use illume::scene::builtin::{BuiltScene, Builtin};
use illume::vulkan::query::{TimingSource, HOST_TIMED_FRAME};
use illume::vulkan::{Capabilities, Feature, FormatUse};
use illume::{Context, Error, GpuScene, RenderOptions, RenderOutput};

use ash::vk;
use std::sync::atomic::Ordering;

const W: u32 = 160;
const H: u32 = 120;

/// Scenes that reach every pass: many lights (tiled culling), few (the unrolled loop), and a mesh
/// for each shading method.
fn scenes() -> Vec<BuiltScene> {
    vec![
        Builtin::LightField { lights: 48, spheres_per_side: 2, segments: 16 }.build().unwrap(),
        Builtin::SphereOnGround { segments: 24 }.build().unwrap(),
    ]
}

const METHODS: [ShadingMethod; 4] = [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Flat, ShadingMethod::Forward];

fn render(ctx: &Context, built: &BuiltScene, options: &RenderOptions) -> illume::Result<RenderOutput> {
    let gpu = GpuScene::new(ctx, &built.scene)?;
    ctx.render(&built.scene, &gpu, &built.view(W, H), options)
}

fn method(m: ShadingMethod) -> RenderOptions {
    RenderOptions { shading: Shading::All(m), ..Default::default() }
}

/// Renders every scene with every method on both contexts and returns the largest difference.
fn largest_difference(full: &Context, restricted: &Context, options: impl Fn(ShadingMethod) -> RenderOptions) -> f32 {
    let mut worst = 0.0f32;
    for built in scenes() {
        for m in METHODS {
            let (a, b) = (render(full, &built, &options(m)).unwrap(), render(restricted, &built, &options(m)).unwrap());
            let d = max_abs_diff(&a.pixels, &b.pixels, 4);
            assert!(d.is_finite(), "{m:?}: a non-finite pixel");
            worst = worst.max(d);
        }
    }
    common::gpu::assert_clean(full, "the unrestricted renders");
    common::gpu::assert_clean(restricted, "the restricted renders");
    worst
}

#[test]
fn without_subgroup_operations_the_variants_without_them_render_the_same_image() {
    let full = common::gpu::real_context();
    let ctx = common::gpu::real_restricted(|c| c.subgroups.operations = vk::SubgroupFeatureFlags::BASIC);
    assert!(ctx.fallbacks().contains(&Fallback::NoSubgroupOps), "{:?}", ctx.fallbacks());
    // The same loads, without the broadcast: the same light, the same arithmetic, the same pixel.
    assert_eq!(largest_difference(&full, &ctx, method), 0.0);
    // In-pass culling has no such variant: an error naming it and what is missing.
    let built = &scenes()[0];
    let err = render(&ctx, built, &RenderOptions { culling: Culling::InPass, ..Default::default() }).err().expect("an error");
    assert!(matches!(err, Error::Unsupported(_)), "{err}");
    assert!(
        err.to_string().starts_with("in-pass culling needs subgroup arithmetic and ballot operations in compute shaders;"),
        "{err}"
    );
    common::gpu::assert_clean_teardown(ctx, "renders without subgroups");
}

#[test]
fn without_d32_depth_the_g_buffer_uses_d24_and_only_visibility_may_differ() {
    let full = common::gpu::real_context();
    for (taken, expected) in [
        (vec![vk::Format::D32_SFLOAT], vk::Format::X8_D24_UNORM_PACK32),
        (vec![vk::Format::D32_SFLOAT, vk::Format::X8_D24_UNORM_PACK32], vk::Format::D24_UNORM_S8_UINT),
    ] {
        let gone = taken.clone();
        let ctx = common::gpu::real_restricted(move |c| {
            for &f in &gone {
                c.remove_format_uses(f, &[FormatUse::DepthAttachment]);
            }
        });
        assert_eq!(ctx.choices.depth_format, expected);
        assert!(ctx.fallbacks().contains(&Fallback::Depth24(expected)), "{:?}", ctx.fallbacks());
        // Shading reads positions from the G-buffer's own view depth, not the depth buffer: only
        // which surface wins where two nearly touch may change. On these scenes nothing does.
        let mut differing = 0usize;
        let mut total = 0usize;
        for built in scenes() {
            for m in METHODS {
                let (a, b) = (render(&full, &built, &method(m)).unwrap(), render(&ctx, &built, &method(m)).unwrap());
                differing += a.pixels.iter().zip(&b.pixels).filter(|(p, q)| p != q).count();
                total += a.pixels.len();
            }
        }
        assert!(differing as f64 <= 1e-3 * total as f64, "{differing} of {total} pixels differ with {expected:?} depth");
        println!("{expected:?} depth: {differing} of {total} pixels differ from D32_SFLOAT");
        common::gpu::assert_clean_teardown(ctx, "renders with D24 depth");
    }
    // Without any depth format: an error naming the G-buffer's need.
    let none = Context::new(&illume::ContextOptions {
        restrict: Some(illume::vulkan::CapabilityFilter::new(|c| {
            for f in illume::passes::needs::DEPTH_FORMATS {
                c.remove_format_uses(f, &[FormatUse::DepthAttachment]);
            }
        })),
        ..common::gpu::real_options()
    });
    let err = none.err().expect("no depth format is an error");
    assert!(err.to_string().contains("the G-buffer needs a depth attachment format"), "{err}");
}

#[test]
fn without_rg16_snorm_storage_normals_fall_back_to_f16_and_render_as_f16_does() {
    let full = common::gpu::real_context();
    for restrict in [0, 1] {
        let ctx = common::gpu::real_restricted(move |c| match restrict {
            0 => c.remove_format_uses(vk::Format::R16G16_SNORM, &[FormatUse::StorageImage]),
            _ => c.features.retain(|&f| f != Feature::ShaderStorageImageExtendedFormats),
        });
        assert!(ctx.fallbacks().contains(&Fallback::F16Normals));
        let f16 = GBufferLayout { normal: NormalEncoding::F16, ..Default::default() };
        for built in scenes() {
            let out = render(&ctx, &built, &RenderOptions::default()).unwrap();
            assert_eq!(out.layout, f16, "the output says which layout it used");
            // Exactly the image the f16 layout gives on the full device...
            let explicit = render(&full, &built, &RenderOptions { layout: f16, ..Default::default() }).unwrap();
            assert_eq!(max_abs_diff(&out.pixels, &explicit.pixels, 4), 0.0);
            // ...and within 2/255 of the octahedral default (f16 normals are the more precise).
            let oct = render(&full, &built, &RenderOptions::default()).unwrap();
            let d = max_abs_diff(&out.pixels, &oct.pixels, 3);
            assert!(d <= 2.0 / 255.0, "f16 vs oct16 normals differ by {:.2}/255", d * 255.0);
        }
        common::gpu::assert_clean_teardown(ctx, "renders with f16 normals");
    }
}

#[test]
fn without_timestamps_the_frame_is_timed_by_the_host_and_says_so() {
    let full = common::gpu::real_context();
    let ctx = common::gpu::real_restricted(|c| {
        if let Some(q) = &mut c.queue {
            q.timestamp_valid_bits = 0;
        }
    });
    assert!(ctx.fallbacks().contains(&Fallback::HostTiming));
    let built = &scenes()[0];
    let out = render(&ctx, built, &RenderOptions::default()).unwrap();
    assert_eq!(out.timing, TimingSource::HostWallClock);
    assert_eq!(out.passes.len(), 1, "one group: {:?}", out.passes);
    let frame = &out.passes[0];
    assert_eq!((frame.name, frame.timing), (HOST_TIMED_FRAME, TimingSource::HostWallClock));
    assert!(frame.ms > 0.0 && frame.ms.is_finite(), "{}", frame.ms);
    // Invocation counts still come (pipeline statistics are separate queries), summed over the frame.
    assert!(frame.compute_invocations.is_some_and(|n| n > 0), "{:?}", frame.compute_invocations);
    let reference = render(&full, built, &RenderOptions::default()).unwrap();
    assert_eq!(reference.timing, TimingSource::DeviceTimestamps);
    assert!(reference.passes.len() > 1);
    assert_eq!(max_abs_diff(&out.pixels, &reference.pixels, 4), 0.0);
    common::gpu::assert_clean_teardown(ctx, "a host-timed frame");
}

#[test]
fn flat_shading_without_geometry_shader_is_an_error_naming_both_and_the_rest_renders() {
    let ctx = common::gpu::real_restricted(|c| c.features.retain(|&f| f != Feature::GeometryShader));
    assert!(!ctx.device.capabilities.has_feature(Feature::GeometryShader), "the feature is not enabled");
    let built = &scenes()[1];
    let err = render(&ctx, built, &method(ShadingMethod::Flat)).err().expect("an error");
    assert!(err.to_string().starts_with("flat shading needs the geometryShader feature;"), "{err}");
    for m in [ShadingMethod::Phong, ShadingMethod::Gouraud, ShadingMethod::Forward] {
        render(&ctx, built, &method(m)).unwrap();
    }
    common::gpu::assert_clean_teardown(ctx, "renders without geometryShader");
}

#[test]
fn the_device_is_created_with_exactly_the_features_the_passes_may_use() {
    let ctx = common::gpu::real_context();
    let wanted = illume::vulkan::device::LAYER_FEATURES.iter().chain(&illume::passes::needs::FEATURES);
    let mut expected: Vec<Feature> = wanted.copied().collect();
    expected.sort();
    let mut enabled = ctx.device.capabilities.features.clone();
    enabled.sort();
    assert_eq!(enabled, expected, "lavapipe has all of them");
    // Taken away, a feature is not enabled (and what needs it says so).
    let ctx = common::gpu::real_restricted(|c| c.features.retain(|&f| f != Feature::PipelineStatisticsQuery));
    assert!(!ctx.device.info.pipeline_statistics_query);
    let out = render(&ctx, &scenes()[1], &RenderOptions::default()).unwrap();
    assert!(out.passes.iter().all(|p| p.compute_invocations.is_none()));
    common::gpu::assert_clean_teardown(ctx, "renders without pipeline statistics");
}

#[test]
fn a_small_storage_buffer_range_is_bound_in_windows_and_renders_the_same_image() {
    let full = common::gpu::real_context();
    // 24 KiB bindings with 256-byte offset alignment: the field's ~2,000 vertices take several
    // windows; the tile lists and lights still fit.
    let ctx = common::gpu::real_restricted(|c| {
        c.limits.max_storage_buffer_range = 24 << 10;
        c.limits.min_storage_buffer_offset_alignment = 256;
    });
    let built = &scenes()[0];
    let triangles = built.scene.indices.len() as u64 / 3;
    assert!(triangles * 32 > 24 << 10, "the scene must need windows: {triangles} triangles");
    assert_eq!(largest_difference(&full, &ctx, method), 0.0);
    common::gpu::assert_clean_teardown(ctx, "windowed renders");
}

#[test]
fn a_small_workgroup_count_limit_splits_dispatches_and_renders_the_same_image() {
    let full = common::gpu::real_context();
    let ctx = common::gpu::real_restricted(|c| c.limits.max_compute_work_group_count = [3, 2, 1]);
    assert_eq!(largest_difference(&full, &ctx, method), 0.0);
    // Culling off and in the pass too (other dispatch shapes).
    for culling in [Culling::Off, Culling::InPass] {
        let options = |m| RenderOptions { culling, ..method(m) };
        assert_eq!(largest_difference(&full, &ctx, options), 0.0, "{culling:?}");
    }
    common::gpu::assert_clean_teardown(ctx, "split dispatches");
}

#[test]
fn a_workgroup_larger_than_the_device_allows_is_an_error_naming_both() {
    // Vulkan guarantees 128 invocations, which every pass fits (tests/conformance_compute_limits.rs);
    // with 32 (an emulated device) the lighting pass narrows its workgroups further, but the
    // per-vertex pass's 64 do not fit.
    let ctx = common::gpu::real_restricted(|c| c.limits.max_compute_work_group_invocations = 32);
    let err = render(&ctx, &scenes()[1], &method(ShadingMethod::Gouraud)).err().expect("an error");
    let text = err.to_string();
    assert!(text.starts_with("surface lighting ") && text.contains("needs a 64×1×1 workgroup;"), "{text}");
    assert!(!text.contains(" { ") && !text.contains(": true"), "internal structures in {text}");
    assert!(text.ends_with("and 32 invocations (maxComputeWorkGroupSize, maxComputeWorkGroupInvocations)"), "{text}");
    render(&ctx, &scenes()[1], &RenderOptions::default()).unwrap();
    common::gpu::assert_clean_teardown(ctx, "a workgroup too large");
}

#[test]
fn images_too_large_for_one_allocation_or_the_heap_are_named_before_allocating() {
    let ctx = common::gpu::real_restricted(|c| c.max_memory_allocation_size = 1 << 20);
    let built = &scenes()[1];
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    // 512²: the 4-byte G-buffer images are exactly 1 MiB; the RGBA32F lit image is 4 MiB.
    let err = ctx.render(&built.scene, &gpu, &built.view(512, 512), &RenderOptions::default()).err().expect("an error");
    assert_eq!(err.to_string(), "lit image needs 4.0 MiB, the device allows 1.0 MiB per allocation (maxMemoryAllocationSize)");
    assert_eq!(err.class(), illume::error::ErrorClass::OutOfMemory);
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "a frame too large");

    let ctx = common::gpu::real_restricted(|c| {
        for h in &mut c.memory.memory_heaps {
            h.size = 3 << 20;
        }
    });
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    let err = ctx.render(&built.scene, &gpu, &built.view(512, 512), &RenderOptions::default()).err().expect("an error");
    assert!(err.to_string().starts_with("lit image needs 4.0 MiB, more than the whole of heap 0"), "{err}");
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "a heap too small");
}

#[test]
fn a_side_past_the_allocation_limit_fails_before_anything_is_allocated_and_names_the_limit() {
    // lavapipe allows 2 GiB per allocation: an 11,600² RGBA32F lit image needs 2.0 GiB and a bit.
    let ctx = common::gpu::real_context();
    let max = ctx.device.capabilities.max_memory_allocation_size;
    let side = ((max / 16) as f64).sqrt().ceil() as u32 + 1;
    assert!(side <= ctx.device.capabilities.limits.max_image_dimension2_d, "{side}");
    let built = &scenes()[1];
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    let err = ctx.render(&built.scene, &gpu, &built.view(side, side), &RenderOptions::default()).err().expect("an error");
    let text = err.to_string();
    assert!(text.starts_with("lit image needs ") && text.ends_with("per allocation (maxMemoryAllocationSize)"), "{text}");
    // The device's side limit, named as the device's.
    let too_wide = ctx.device.capabilities.limits.max_image_dimension2_d + 1;
    let err = ctx.render(&built.scene, &gpu, &built.view(too_wide, 16), &RenderOptions::default()).err().expect("an error");
    assert!(err.to_string().contains("exceeds the device's maximum image side (maxImageDimension2D)"), "{err}");
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "frames too large");
}

#[test]
fn the_largest_side_is_the_devices_not_a_constant() {
    let ctx = common::gpu::real_restricted(|c| c.limits.max_image_dimension2_d = 1000);
    let built = &scenes()[1];
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    let err = ctx.render(&built.scene, &gpu, &built.view(1001, 8), &RenderOptions::default()).err().expect("an error");
    assert_eq!(err.to_string(), "resolution 1001×8 exceeds the device's maximum image side (maxImageDimension2D), 1000");
    ctx.render(&built.scene, &gpu, &built.view(1000, 8), &RenderOptions::default()).unwrap();
    // Before a device is known (the command line's check), the limit is named as illume's own.
    let err = illume::options::check_size(16385, 8, illume::options::MAX_SIDE).unwrap_err();
    assert_eq!(err.to_string(), "resolution 16385×8 exceeds illume's maximum image side, 16384");
    drop(gpu);
    common::gpu::assert_clean_teardown(ctx, "a device with a small side limit");
}

#[test]
fn index_values_past_the_device_limit_are_an_error_naming_the_limit() {
    let ctx = common::gpu::real_restricted(|c| {
        c.features.retain(|&f| f != Feature::FullDrawIndexUint32);
        c.limits.max_draw_indexed_index_value = 100;
    });
    let built = &scenes()[1];
    let err = GpuScene::new(&ctx, &built.scene).err().expect("an error");
    assert!(err.to_string().contains("draws index values up to 100 (maxDrawIndexedIndexValue"), "{err}");
    common::gpu::assert_clean_teardown(ctx, "a scene past the index limit");
}

#[test]
fn host_memory_that_is_not_coherent_is_flushed_and_invalidated_and_renders_the_same_image() {
    let full = common::gpu::real_context();
    let ctx = common::gpu::real_restricted(|c: &mut Capabilities| {
        for t in &mut c.memory.memory_types {
            t.property_flags &= !vk::MemoryPropertyFlags::HOST_COHERENT;
        }
    });
    assert_eq!(largest_difference(&full, &ctx, method), 0.0);
    // lavapipe's memory is coherent in fact, so the image cannot show a missing flush: count them.
    // Every upload's staging buffer and every frame's lights are flushed, every read-back invalidated.
    let ops = |c: &Context| {
        let o = &c.device.host_cache_operations;
        (o.flushes.load(Ordering::Relaxed), o.invalidations.load(Ordering::Relaxed))
    };
    let frames = (scenes().len() * METHODS.len()) as u64;
    let (flushes, invalidations) = ops(&ctx);
    assert!(flushes >= 4 * frames && invalidations >= frames, "{flushes} flushes, {invalidations} invalidations");
    assert_eq!(ops(&full), (0, 0), "coherent memory needs neither");
    // The G-buffer read-back goes through the same invalidate.
    let built = &scenes()[1];
    let options = RenderOptions { read_gbuffer: illume::options::GBufferRead::Surfaces, ..Default::default() };
    let (a, b) = (render(&full, built, &options).unwrap(), render(&ctx, built, &options).unwrap());
    assert_eq!(a.gbuffer.unwrap().material, b.gbuffer.unwrap().material);
    common::gpu::assert_clean_teardown(ctx, "renders through non-coherent memory");
}
