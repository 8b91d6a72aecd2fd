//! VkInstance creation: Vulkan 1.3, optionally the Khronos validation layer and a debug messenger.
//! Headless: no surface or window-system extensions are requested.

use super::debug::{messenger_info, ValidationLog};
use super::vk_call;
use crate::error::{Error, Result};
use ash::vk;
use std::ffi::CStr;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

pub struct Instance {
    pub entry: ash::Entry,
    pub raw: ash::Instance,
    pub debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    pub validation: ValidationLog,
}

impl Instance {
    pub fn new(validation: bool) -> Result<Self> {
        Instance::with_log(validation, ValidationLog::default())
    }

    /// As `new`, recording validation messages in `log` (which the caller may keep: messages about
    /// a device's teardown arrive after everything made from the instance is gone).
    pub fn with_log(validation: bool, log: ValidationLog) -> Result<Self> {
        // SAFETY: loading the Vulkan loader library; failure is reported, not assumed away.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| {
            Error::Unsupported(format!(
                "cannot load the Vulkan loader (libvulkan.so.1): {e}; install libvulkan1 and mesa-vulkan-drivers"
            ))
        })?;

        // SAFETY: plain queries on a loaded entry.
        let api = vk_call("vkEnumerateInstanceVersion", unsafe { entry.try_enumerate_instance_version() })?
            .unwrap_or(vk::API_VERSION_1_0);
        if api < vk::API_VERSION_1_3 {
            return Err(Error::Unsupported(format!(
                "the Vulkan loader offers API {}.{}, illume needs 1.3",
                vk::api_version_major(api),
                vk::api_version_minor(api)
            )));
        }
        // SAFETY: plain queries on a loaded entry.
        let (layers, extensions) = unsafe {
            (
                vk_call("vkEnumerateInstanceLayerProperties", entry.enumerate_instance_layer_properties())?,
                vk_call("vkEnumerateInstanceExtensionProperties", entry.enumerate_instance_extension_properties(None))?,
            )
        };
        let has_layer = layers.iter().any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER));
        let has_debug_utils = extensions.iter().any(|e| e.extension_name_as_c_str() == Ok(ash::ext::debug_utils::NAME));
        if validation && !has_layer {
            return Err(Error::Unsupported(
                "validation requested but VK_LAYER_KHRONOS_validation is not installed (apt-get install vulkan-validationlayers)"
                    .into(),
            ));
        }
        // Without debug_utils there is no messenger, and validation messages would go unseen.
        if validation && !has_debug_utils {
            return Err(Error::Unsupported(
                "validation requested but the Vulkan loader offers no VK_EXT_debug_utils to report messages through".into(),
            ));
        }

        let app =
            vk::ApplicationInfo::default().application_name(c"illume").engine_name(c"illume").api_version(vk::API_VERSION_1_3);
        let layer_names = if validation { vec![VALIDATION_LAYER.as_ptr()] } else { vec![] };
        // debug_utils is requested whenever present: object names help RenderDoc even without validation.
        let ext_names = if has_debug_utils { vec![ash::ext::debug_utils::NAME.as_ptr()] } else { vec![] };

        // Chaining the messenger info into VkInstanceCreateInfo also reports problems in
        // vkCreateInstance / vkDestroyInstance themselves.
        let mut instance_messenger = messenger_info(&log);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&ext_names);
        // Synchronization validation checks every barrier against the accesses around it (read-
        // after-write and write-after-write hazards), which core validation does not.
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        if validation && has_debug_utils {
            info = info.push_next(&mut instance_messenger).push_next(&mut features);
        }
        // SAFETY: every pointer in `info` refers to locals that outlive this call.
        let raw = unsafe { entry.create_instance(&info, None) }.map_err(|r| match r {
            // The loader found no driver (no ICD installed, or none that loads).
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::Unsupported(
                "no Vulkan driver found (vkCreateInstance: ERROR_INCOMPATIBLE_DRIVER); install mesa-vulkan-drivers \
                 for lavapipe (CPU Vulkan), or your GPU's Vulkan driver"
                    .into(),
            ),
            r => Error::vk("vkCreateInstance", r),
        })?;

        let debug_utils = has_debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &raw));
        let mut messenger = vk::DebugUtilsMessengerEXT::null();
        if let (true, Some(du)) = (validation, &debug_utils) {
            // SAFETY: the messenger's user data is `log`, kept alive in `self.validation` until Drop
            // destroys the messenger first.
            let created = unsafe { du.create_debug_utils_messenger(&messenger_info(&log), None) };
            messenger = match created {
                Ok(m) => m,
                Err(r) => {
                    // SAFETY: nothing else was made from the instance yet.
                    unsafe { raw.destroy_instance(None) };
                    return Err(Error::vk("vkCreateDebugUtilsMessengerEXT", r));
                }
            };
        }
        Ok(Instance { entry, raw, debug_utils, messenger, validation: log })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the Device (which holds an Arc<Instance>) is gone, so no child object remains;
        // the messenger goes before the instance it belongs to.
        unsafe {
            if let Some(du) = &self.debug_utils {
                if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                    du.destroy_debug_utils_messenger(self.messenger, None);
                }
            }
            self.raw.destroy_instance(None);
        }
    }
}
