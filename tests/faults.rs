//! The failure model: injected driver failures (failed allocations and creations, a lost device), a
//! fence timeout, resources of another context. Every error is typed and one line; after each, the
//! validation layer — which names every object still alive when the device is destroyed — reports
//! nothing, so no error path leaks a Vulkan object.

mod common;

use illume::error::ErrorClass;
use illume::options::{Shading, ShadingMethod};
use illume::scene::builtin::{BuiltScene, Builtin};
use illume::vulkan::{FaultPlan, FaultTarget, ValidationLog};
use illume::{Context, ContextOptions, Error, FrameTargets, GpuScene, RenderOptions};
use std::time::Duration;

fn sphere() -> BuiltScene {
    Builtin::SphereOnGround { segments: 16 }.build().unwrap()
}

fn field() -> BuiltScene {
    Builtin::LightField { lights: 24, spheres_per_side: 2, segments: 12 }.build().unwrap()
}

/// Uploads `built` and renders it: the first frame of a context makes every kind of object.
fn frame(ctx: &Context, built: &BuiltScene, options: &RenderOptions) -> illume::Result<Pixels> {
    let gpu = GpuScene::new(ctx, &built.scene)?;
    Ok(ctx.render(&built.scene, &gpu, &built.view(64, 48), options)?.pixels)
}

/// Two frames that between them use every pass: Phong with tiled culling, then flat and Gouraud.
type Pixels = Vec<[f32; 4]>;

fn frames(ctx: &Context) -> illume::Result<(Pixels, Pixels)> {
    let phong = frame(ctx, &field(), &RenderOptions::default())?;
    let plan = Shading::Plan(vec![ShadingMethod::Flat, ShadingMethod::Gouraud]);
    let surface = frame(ctx, &sphere(), &RenderOptions { shading: plan, ..Default::default() })?;
    Ok((phong, surface))
}

fn assert_one_line(e: &Error) {
    let text = e.to_string();
    assert!(!text.is_empty() && !text.contains('\n'), "not one line: {text:?}");
}

#[test]
fn fifty_allocations_fail_in_a_row_then_the_context_renders_and_nothing_leaked() {
    let reference = frames(&common::gpu::context()).unwrap();
    let ctx = common::gpu::context();
    ctx.inject_faults(Some(FaultPlan { target: FaultTarget::Allocations, skip: 0, fail: 50 }));
    let mut attempts = 0;
    while ctx.faults_pending() > 0 {
        let pending = ctx.faults_pending();
        let err = frames(&ctx).expect_err("frames rendered while allocations failed");
        assert_eq!(err.class(), ErrorClass::OutOfMemory, "{err}");
        assert!(matches!(err, Error::OutOfMemory { .. }), "{err:?}");
        assert!(err.to_string().starts_with("out of memory: "), "{err}");
        assert_one_line(&err);
        assert!(ctx.faults_pending() < pending, "an attempt that failed no allocation");
        attempts += 1;
    }
    common::gpu::assert_clean(&ctx, "failed allocations");
    assert!(attempts > 1, "{attempts}");
    // The same context, afterwards: the same images as a context that never failed.
    assert_eq!(frames(&ctx).unwrap(), reference);
    common::gpu::assert_clean_teardown(ctx, "50 failed allocations and two frames");
}

#[test]
fn every_creation_of_a_context_and_its_first_frames_failing_in_turn_leaks_nothing() {
    // Creation k (vkCreate*, vkAllocate*, Context::new's own included) fails, for every k until
    // the context and both frames are made without reaching it.
    let mut k = 0;
    loop {
        let log = ValidationLog::default();
        let plan = FaultPlan { target: FaultTarget::Creations, skip: k, fail: 1 };
        let options = ContextOptions { faults: Some(plan), validation_log: Some(log.clone()), ..common::gpu::options() };
        let result = Context::new(&options).and_then(|ctx| {
            let frames = frames(&ctx);
            let pending = ctx.faults_pending();
            drop(ctx);
            frames.map(|_| pending)
        });
        let messages = log.take();
        assert!(messages.is_empty(), "creation {k} failing: validation reported\n{}", messages.join("\n"));
        match result {
            Err(e) => {
                assert_one_line(&e);
                assert!(matches!(e.class(), ErrorClass::OutOfMemory), "creation {k}: {e}");
            }
            Ok(1) => break,
            Ok(pending) => panic!("creation {k}: frames rendered with {pending} injected failures pending"),
        }
        k += 1;
    }
    println!("{k} creations, each failed once");
    assert!(k > 40, "only {k} creations");
}

#[test]
fn a_lost_device_is_an_error_of_its_class_and_the_context_refuses_all_work_after_it() {
    let ctx = common::gpu::context();
    let built = sphere();
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    let view = built.view(64, 48);
    let targets = FrameTargets::new(&ctx, 64, 48, Default::default()).unwrap();
    ctx.render_into(&built.scene, &gpu, &view, &RenderOptions::default(), &targets).unwrap();
    ctx.inject_faults(Some(FaultPlan { target: FaultTarget::Submissions, skip: 0, fail: 1 }));
    let err = ctx.render_into(&built.scene, &gpu, &view, &RenderOptions::default(), &targets).err().expect("an error");
    assert!(matches!(err, Error::DeviceLost { call: "vkQueueSubmit" }), "{err:?}");
    assert_eq!(err.class(), ErrorClass::DeviceLost);
    assert_one_line(&err);
    assert_eq!(ctx.faults_pending(), 0);
    // Nothing is injected any more, yet every use of the context is refused with the same error.
    let refused = [
        ctx.render_into(&built.scene, &gpu, &view, &RenderOptions::default(), &targets).err(),
        GpuScene::new(&ctx, &built.scene).err(),
        FrameTargets::new(&ctx, 64, 48, Default::default()).err(),
    ];
    for e in refused {
        assert!(matches!(e, Some(Error::DeviceLost { call: "vkQueueSubmit" })), "{e:?}");
    }
    drop((gpu, targets));
    common::gpu::assert_clean_teardown(ctx, "a lost device");
}

/// A frame whose fence wait fails `fails` times in a row with VK_ERROR_OUT_OF_HOST_MEMORY (the
/// injected failure returns without waiting: the GPU may still be running the frame), then the next
/// frame, on the same scene and targets: the validation messages of both, and the images.
fn failed_waits(fails: u32) -> (illume::Result<Pixels>, Pixels, Vec<String>) {
    let ctx = common::gpu::context();
    let built = sphere();
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    let view = built.view(64, 48);
    let targets = FrameTargets::new(&ctx, 64, 48, Default::default()).unwrap();
    ctx.inject_faults(Some(FaultPlan { target: FaultTarget::FenceWaits, skip: 0, fail: fails }));
    let first = ctx.render_into(&built.scene, &gpu, &view, &RenderOptions::default(), &targets).map(|f| f.pixels);
    assert_eq!(ctx.faults_pending(), 0);
    let next = ctx.render_into(&built.scene, &gpu, &view, &RenderOptions::default(), &targets).unwrap().pixels;
    let messages = ctx.take_validation_messages();
    drop((gpu, targets));
    common::gpu::assert_clean_teardown(ctx, "failed fence waits");
    (first, next, messages)
}

#[test]
fn a_failed_fence_wait_is_waited_again_and_nothing_it_used_is_reset_while_pending() {
    let reference = frame(&common::gpu::context(), &sphere(), &RenderOptions::default()).unwrap();
    for fails in [1, 3] {
        let (first, next, messages) = failed_waits(fails);
        // Reusing what a pending frame uses would be, among others, VUID-vkResetDescriptorPool-
        // descriptorPool-00313 and VUID-vkResetCommandPool-commandPool-00040 (the next frame's resets).
        assert!(messages.is_empty(), "{fails} failed waits:\n{}", messages.join("\n"));
        assert_eq!(first.unwrap(), reference, "{fails} failed waits");
        assert_eq!(next, reference);
    }
}

#[test]
fn a_fence_wait_failing_until_the_timeout_stops_the_context_as_a_timeout_does() {
    let log = ValidationLog::default();
    let ctx = common::gpu::context_with(ContextOptions {
        fence_timeout: Duration::from_millis(50),
        validation_log: Some(log.clone()),
        ..common::gpu::options()
    });
    let built = sphere();
    let gpu = GpuScene::new(&ctx, &built.scene).unwrap();
    ctx.inject_faults(Some(FaultPlan { target: FaultTarget::FenceWaits, skip: 0, fail: u32::MAX }));
    let err = ctx.render(&built.scene, &gpu, &built.view(64, 48), &RenderOptions::default()).err().expect("an error");
    assert!(matches!(err, Error::Timeout { .. }), "{err:?}");
    assert_one_line(&err);
    let again = GpuScene::new(&ctx, &built.scene).err();
    assert!(matches!(again, Some(Error::Timeout { .. })), "refused after the timeout: {again:?}");
    drop((gpu, ctx));
    let messages = log.take();
    assert!(messages.is_empty(), "{}", messages.join("\n"));
}

#[test]
fn a_fence_wait_past_the_timeout_stops_the_context_without_destroying_what_the_gpu_may_still_use() {
    let log = ValidationLog::default();
    let ctx = common::gpu::context_with(ContextOptions {
        fence_timeout: Duration::from_nanos(1),
        validation_log: Some(log.clone()),
        ..common::gpu::options()
    });
    // The upload or the frame times out: at 1 ns nothing finishes in time.
    let err = frame(&ctx, &field(), &RenderOptions::default()).expect_err("at 1 ns nothing finishes");
    assert!(matches!(err, Error::Timeout { .. }), "{err:?}");
    assert_eq!(err.class(), ErrorClass::DeviceLost);
    assert!(err.to_string().contains("did not finish within 0 s (ContextOptions::fence_timeout)"), "{err}");
    assert_one_line(&err);
    let again = frame(&ctx, &sphere(), &RenderOptions::default()).expect_err("refused");
    assert!(matches!(again, Error::Timeout { .. }), "refused after the timeout: {again:?}");
    // Its objects are left alive (the GPU may still be using them): no validation message about
    // destroying an object in use, and no leak report, since the device is never destroyed.
    drop(ctx);
    let messages = log.take();
    assert!(messages.is_empty(), "{}", messages.join("\n"));
}

#[test]
fn resources_of_another_context_are_refused() {
    let (a, b) = (common::gpu::context(), common::gpu::context());
    let built = sphere();
    let view = built.view(32, 24);
    let (scene_a, scene_b) = (GpuScene::new(&a, &built.scene).unwrap(), GpuScene::new(&b, &built.scene).unwrap());
    let (targets_a, targets_b) =
        (FrameTargets::new(&a, 32, 24, Default::default()).unwrap(), FrameTargets::new(&b, 32, 24, Default::default()).unwrap());
    let options = RenderOptions::default();
    for (gpu, targets, which) in [(&scene_b, &targets_a, "GpuScene"), (&scene_a, &targets_b, "FrameTargets")] {
        let err = a.render_into(&built.scene, gpu, &view, &options, targets).err().expect("an error");
        assert_eq!(err.to_string(), format!("render_into: the {which} was made on another context (its own device)"));
        assert_eq!(err.class(), ErrorClass::Internal);
    }
    a.render_into(&built.scene, &scene_a, &view, &options, &targets_a).unwrap();
    drop((scene_a, targets_a));
    drop((scene_b, targets_b));
    common::gpu::assert_clean_teardown(a, "another context's resources");
    common::gpu::assert_clean_teardown(b, "another context's resources");
}

/// The oracle itself: an object never destroyed is reported at vkDestroyDevice, with its message
/// id, and so is a synchronisation hazard — so the clean teardowns above mean something.
#[test]
fn validation_names_a_leaked_object_and_a_hazard_by_their_message_ids() {
    use ash::vk;
    let ctx = common::gpu::context();
    let device = ctx.device.clone();
    let info = vk::BufferCreateInfo::default().size(256).usage(vk::BufferUsageFlags::TRANSFER_DST);
    // SAFETY: a valid create-info on a live device; the buffer is deliberately never destroyed.
    let leaked = unsafe { device.raw.create_buffer(&info, None) }.unwrap();
    device.name(leaked, "deliberately leaked buffer");
    // Two fills of one buffer with no barrier between them: a write-after-write hazard.
    let target = illume::vulkan::Buffer::new(
        &device,
        256,
        vk::BufferUsageFlags::TRANSFER_DST,
        illume::vulkan::MemoryLocation::GpuOnly,
        "hazard target",
    )
    .unwrap();
    let mut commands = illume::vulkan::Commands::new(&device).unwrap();
    commands
        .run("hazard", |cmd| {
            // SAFETY: `cmd` is recording; the buffer lives until the submission completes.
            unsafe {
                device.raw.cmd_fill_buffer(cmd, target.raw, 0, 256, 1);
                device.raw.cmd_fill_buffer(cmd, target.raw, 0, 256, 2);
            }
        })
        .unwrap();
    let hazard = ctx.take_validation_messages();
    assert!(hazard.iter().any(|m| m.starts_with("[SYNC-HAZARD-WRITE-AFTER-WRITE]")), "{hazard:?}");
    drop((commands, target, device));
    let log = ctx.validation_log();
    drop(ctx);
    let messages = log.take();
    assert!(
        messages.iter().any(|m| m.starts_with("[VUID-vkDestroyDevice-device-") && m.contains("deliberately leaked buffer")),
        "{messages:?}"
    );
}
