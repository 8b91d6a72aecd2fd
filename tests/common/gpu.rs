//! Shared set-up for tests that need Vulkan: a context on lavapipe with validation on, and a check that
//! fails the test on any validation warning or error. A missing device fails the test, loudly.

use illume::vulkan::{CacheLocation, Capabilities, CapabilityFilter, DeviceProfile, DeviceSelector};
use illume::{Context, ContextOptions};

/// The options every test context starts from: validation on, lavapipe (ILLUME_TEST_DEVICE
/// overrides the device choice), no pipeline cache on disk (a test run leaves nothing in the user's
/// cache directory), and the device profile ILLUME_DEVICE_PROFILE names (`minimum` or a Khronos
/// profile file), so that a whole test run can run as the spec's minimum device.
pub fn options() -> ContextOptions {
    let device =
        std::env::var("ILLUME_TEST_DEVICE").map(|s| DeviceSelector::parse(&s)).unwrap_or(DeviceSelector::Name("llvmpipe".into()));
    ContextOptions {
        validation: true,
        device,
        pipeline_cache: CacheLocation::Disabled,
        device_profile: profile_from_env(),
        ..Default::default()
    }
}

/// The device profile ILLUME_DEVICE_PROFILE names, if any; a profile that cannot be read fails
/// the test.
pub fn profile_from_env() -> Option<DeviceProfile> {
    let arg = std::env::var("ILLUME_DEVICE_PROFILE").ok().filter(|s| !s.is_empty())?;
    Some(DeviceProfile::from_arg(&arg).unwrap_or_else(|e| panic!("ILLUME_DEVICE_PROFILE={arg}: {e}")))
}

/// A validation-enabled context on lavapipe.
pub fn context() -> Context {
    context_with(options())
}

/// The options of a test about the device as it is, whatever ILLUME_DEVICE_PROFILE says: tests of
/// what only the real device has (timestamps and pipeline statistics for profiling, subgroup
/// arithmetic for in-pass culling, RG16_SNORM storage for one G-buffer encoding's precision, its
/// own limits and features), and the unprofiled side of a comparison with a profile.
pub fn real_options() -> ContextOptions {
    ContextOptions { device_profile: None, ..options() }
}

/// A context on the device as it is ([`real_options`]).
pub fn real_context() -> Context {
    context_with(real_options())
}

/// A context on the device as it is, less what `restrict` takes away.
pub fn real_restricted(restrict: impl Fn(&mut Capabilities) + Send + Sync + 'static) -> Context {
    context_with(ContextOptions { restrict: Some(CapabilityFilter::new(restrict)), ..real_options() })
}

/// A context made with `options`; fails the test, saying what to install, if there is no device.
pub fn context_with(options: ContextOptions) -> Context {
    match Context::new(&options) {
        Ok(ctx) => ctx,
        Err(e) => panic!(
            "this test needs Vulkan with lavapipe and the validation layer, and found none: {e}\n\
             install: apt-get install mesa-vulkan-drivers libvulkan1 vulkan-validationlayers"
        ),
    }
}

/// A context whose device has lost what `restrict` takes away from its capabilities.
pub fn restricted(restrict: impl Fn(&mut Capabilities) + Send + Sync + 'static) -> Context {
    context_with(ContextOptions { restrict: Some(CapabilityFilter::new(restrict)), ..options() })
}

/// Fails the test if the validation layer reported anything since the last check.
pub fn assert_clean(ctx: &Context, what: &str) {
    let messages = ctx.take_validation_messages();
    assert!(messages.is_empty(), "validation messages during {what}:\n{}", messages.join("\n"));
}

/// Drops the context and fails the test if the validation layer reported anything, including at
/// vkDestroyDevice, where it names every object never destroyed (a leak).
pub fn assert_clean_teardown(ctx: Context, what: &str) {
    let log = ctx.validation_log();
    drop(ctx);
    let messages = log.take();
    assert!(
        messages.is_empty(),
        "validation messages during or after {what} (leaks show at vkDestroyDevice):\n{}",
        messages.join("\n")
    );
}
