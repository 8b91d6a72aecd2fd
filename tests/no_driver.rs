//! With the Vulkan loader installed but no driver, the error says what to install (the loader's
//! own ERROR_INCOMPATIBLE_DRIVER is mapped at instance creation). Its own test binary: it points the
//! loader at a driver list that does not exist, for this process only.

use illume::error::ErrorClass;
use illume::{Context, ContextOptions};

#[test]
fn without_a_driver_the_error_names_what_to_install() {
    let nowhere = std::env::temp_dir().join("illume-no-such-driver.json");
    // Both the current and the older loader variable; nothing else in this binary reads them.
    std::env::set_var("VK_DRIVER_FILES", &nowhere);
    std::env::set_var("VK_ICD_FILENAMES", &nowhere);
    for validation in [false, true] {
        let err = Context::new(&ContextOptions { validation, ..Default::default() }).err().expect("no driver: an error");
        assert_eq!(err.class(), ErrorClass::Unsupported);
        let text = err.to_string();
        assert!(text.starts_with("no Vulkan driver found (vkCreateInstance: ERROR_INCOMPATIBLE_DRIVER)"), "{text}");
        assert!(text.contains("install mesa-vulkan-drivers"), "{text}");
        assert!(!text.contains('\n'));
    }
}
