//! Shared set-up for tests that need Vulkan: a context on lavapipe with validation on, and a check that
//! fails the test on any validation warning or error. A missing device fails the test, loudly.

use illume::vulkan::{CacheLocation, DeviceSelector};
use illume::{Context, ContextOptions};

/// A validation-enabled context on lavapipe (ILLUME_TEST_DEVICE overrides the device choice).
pub fn context() -> Context {
    let device =
        std::env::var("ILLUME_TEST_DEVICE").map(|s| DeviceSelector::parse(&s)).unwrap_or(DeviceSelector::Name("llvmpipe".into()));
    // No pipeline cache on disk: a test run leaves nothing in the user's cache directory.
    match Context::new(&ContextOptions { validation: true, device, pipeline_cache: CacheLocation::Disabled, ..Default::default() }) {
        Ok(ctx) => ctx,
        Err(e) => panic!(
            "this test needs Vulkan with lavapipe and the validation layer, and found none: {e}\n\
             install: apt-get install mesa-vulkan-drivers libvulkan1 vulkan-validationlayers"
        ),
    }
}

/// Fails the test if the validation layer reported anything since the last check.
pub fn assert_clean(ctx: &Context, what: &str) {
    let messages = ctx.take_validation_messages();
    assert!(messages.is_empty(), "validation messages during {what}:\n{}", messages.join("\n"));
}
