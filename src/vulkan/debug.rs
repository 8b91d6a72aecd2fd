//! VK_EXT_debug_utils: the validation messenger and object names.
//!
//! Every message of severity WARNING or ERROR is recorded in a [`ValidationLog`], which tests check
//! after each render: a validation warning fails the test that caused it. All messages also go to the
//! `log` crate (visible with `RUST_LOG=illume=debug`). Each recorded message starts with its id —
//! the VUID or the SYNC-HAZARD-* name — so that a failure says which rule was broken.

use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

/// Validation warnings and errors reported so far. Shared with the messenger callback.
#[derive(Clone, Debug, Default)]
pub struct ValidationLog(Arc<Mutex<Vec<String>>>);

impl ValidationLog {
    /// Takes the recorded messages, leaving the log empty.
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }

    pub(crate) fn as_user_data(&self) -> *mut c_void {
        Arc::as_ptr(&self.0) as *mut c_void
    }
}

pub(crate) fn messenger_info(log: &ValidationLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(callback))
        .user_data(log.as_user_data())
}

unsafe extern "system" fn callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes a valid callback-data struct whose strings live for this call;
    // user_data is the `Arc<Mutex<Vec<String>>>` pointer of a ValidationLog that the Instance keeps
    // alive until after the messenger is destroyed.
    let message = unsafe {
        let data = &*data;
        let text = |p: *const std::ffi::c_char| if p.is_null() { "".into() } else { CStr::from_ptr(p).to_string_lossy() };
        format_message(severity, types, &text(data.p_message_id_name), &text(data.p_message))
    };
    let important =
        severity.intersects(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING);
    if important {
        log::warn!("vulkan {message}");
        // SAFETY: see above; the Arc's strong count is held by the Instance.
        let log = unsafe { &*(user_data as *const Mutex<Vec<String>>) };
        log.lock().unwrap_or_else(|e| e.into_inner()).push(message);
    } else {
        log::debug!("vulkan {message}");
    }
    vk::FALSE
}

/// One line: the message's id (a VUID, or a SYNC-HAZARD-* name from synchronization validation)
/// first, so that a failing test names the rule that was broken.
fn format_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
    id: &str,
    text: &str,
) -> String {
    let id = if id.is_empty() { "no message id" } else { id };
    format!("[{id}] {severity:?} [{types:?}] {}", text.replace('\n', " "))
}

/// Gives a Vulkan object a debug-utils name (shown by the validation layer and by RenderDoc).
pub fn set_name<H: vk::Handle>(debug: Option<&ash::ext::debug_utils::Device>, handle: H, name: &str) {
    let Some(debug) = debug else { return };
    let Ok(name) = std::ffi::CString::new(name) else { return };
    let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
    // SAFETY: `handle` is a live object of the device `debug` was created for; the name outlives the call.
    unsafe {
        let _ = debug.set_debug_utils_object_name(&info);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_leads_with_its_id_on_one_line() {
        let (error, general) = (vk::DebugUtilsMessageSeverityFlagsEXT::ERROR, vk::DebugUtilsMessageTypeFlagsEXT::GENERAL);
        let m = format_message(error, vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION, "SYNC-HAZARD-WRITE-AFTER-WRITE", "a\nb");
        assert_eq!(m, "[SYNC-HAZARD-WRITE-AFTER-WRITE] ERROR [VALIDATION] a b");
        assert!(format_message(error, general, "", "x").starts_with("[no message id] ERROR"));
    }
}
