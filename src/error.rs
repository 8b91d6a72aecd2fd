//! The library's error type. Every message is one line that names the problem, because the command
//! line prints it as-is (`illume: <message>`) and exits non-zero. Each error also has a class
//! ([`Error::class`]) that a batch runner can act on without reading the message: fix the job,
//! try another device, retry with less memory, or start a new context.
//!
//! Messages carry names from files and the environment (paths, manifest values, scene names):
//! every variant's text is shown through [`printable`], so no control or bidirectional character
//! from them reaches a terminal, whichever site built the message. Numbers from the input are
//! printed with [`number`], never with hundreds of digits.

use crate::scene::printable;
use ash::vk;
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene file could not be read, parsed or validated.
    #[error("{}: {}", shown(path), printable(message))]
    Scene { path: PathBuf, message: String },
    /// A scene built in code (or a loaded one) breaks an invariant the renderer needs.
    #[error("invalid scene: {}", printable(.0))]
    InvalidScene(String),
    /// A render option is out of range (resolution, camera, ...).
    #[error("{}", printable(.0))]
    Options(String),
    /// Writing the output image failed.
    #[error("{}: {}", shown(path), printable(message))]
    Output { path: PathBuf, message: String },
    /// Vulkan, the driver or the device cannot do what was asked: the loader or a driver is
    /// missing, or a device lacks a feature, format or limit ("flat shading needs the
    /// geometryShader feature; <device> lacks it").
    #[error("{}", printable(.0))]
    Unsupported(String),
    /// A Vulkan call failed with a result no other variant describes.
    #[error("vulkan: {call} failed: {}", result_name(*result))]
    Vk { call: &'static str, result: vk::Result },
    /// The device was lost (a driver reset, a GPU fault): its context renders no more.
    #[error("vulkan: the device was lost ({call}); this context renders no more, make a new one")]
    DeviceLost { call: &'static str },
    /// A submission did not finish within the context's fence timeout. The device may be hung;
    /// its context renders no more.
    #[error("vulkan: {} did not finish within {:.0} s (ContextOptions::fence_timeout); this context renders no more", printable(what), timeout.as_secs_f64())]
    Timeout { what: String, timeout: Duration },
    /// Memory for `what` could not be had, found before allocating (a limit) or by the driver.
    #[error("{}", printable(&out_of_memory(what, *bytes, heap, *shortage)))]
    OutOfMemory { what: String, bytes: u64, heap: Option<Heap>, shortage: Shortage },
    /// A contradiction inside illume (a shader interface mismatch, resources of another context):
    /// a bug in the caller or in illume, not in the input.
    #[error("{}", printable(.0))]
    Internal(String),
}

/// A memory heap, as an out-of-memory message names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heap {
    pub index: u32,
    pub bytes: u64,
    pub device_local: bool,
}

/// Why an allocation could not be had.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shortage {
    /// Larger than maxMemoryAllocationSize (this many bytes): no allocation that large exists.
    AllocationLimit(u64),
    /// Larger than maxBufferSize (this many bytes).
    BufferLimit(u64),
    /// Larger than the whole heap.
    HeapSize,
    /// The driver returned VK_ERROR_OUT_OF_DEVICE_MEMORY or _HOST_MEMORY: the heap is full now.
    Exhausted(vk::Result),
    /// More host memory than the caller's budget (this many bytes) allows, by an estimate made
    /// before allocating.
    HostBudget(u64),
    /// The host's allocator could not give it.
    HostAllocation,
}

/// What a batch runner can do about an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ErrorClass {
    /// The job is wrong (scene, options): retrying it will fail the same way.
    Input,
    /// The device cannot do it: another device might.
    Unsupported,
    /// Out of memory: the same job later, or a smaller one, might succeed.
    OutOfMemory,
    /// The device was lost or hung: its context is spent; a new context (or process) might work.
    DeviceLost,
    /// The output could not be written.
    Output,
    /// A bug: report it.
    Internal,
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    pub fn scene(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Scene { path: path.into(), message: message.into() }
    }

    /// A failed Vulkan call, as the variant that describes its result.
    pub fn vk(call: &'static str, result: vk::Result) -> Self {
        match result {
            vk::Result::ERROR_DEVICE_LOST => Error::DeviceLost { call },
            _ => Error::Vk { call, result },
        }
    }

    pub fn class(&self) -> ErrorClass {
        match self {
            Error::Scene { .. } | Error::InvalidScene(_) | Error::Options(_) => ErrorClass::Input,
            Error::Output { .. } => ErrorClass::Output,
            Error::Unsupported(_) => ErrorClass::Unsupported,
            Error::DeviceLost { .. } | Error::Timeout { .. } => ErrorClass::DeviceLost,
            Error::OutOfMemory { .. } => ErrorClass::OutOfMemory,
            Error::Internal(_) => ErrorClass::Internal,
            Error::Vk { result, .. } => match *result {
                vk::Result::ERROR_OUT_OF_HOST_MEMORY
                | vk::Result::ERROR_OUT_OF_DEVICE_MEMORY
                | vk::Result::ERROR_OUT_OF_POOL_MEMORY
                | vk::Result::ERROR_FRAGMENTED_POOL
                | vk::Result::ERROR_FRAGMENTATION => ErrorClass::OutOfMemory,
                vk::Result::ERROR_INCOMPATIBLE_DRIVER
                | vk::Result::ERROR_INITIALIZATION_FAILED
                | vk::Result::ERROR_FEATURE_NOT_PRESENT
                | vk::Result::ERROR_EXTENSION_NOT_PRESENT
                | vk::Result::ERROR_LAYER_NOT_PRESENT
                | vk::Result::ERROR_FORMAT_NOT_SUPPORTED => ErrorClass::Unsupported,
                vk::Result::ERROR_DEVICE_LOST => ErrorClass::DeviceLost,
                _ => ErrorClass::Internal,
            },
        }
    }
}

/// A path as a message shows it: lossy UTF-8, control and bidirectional characters escaped.
pub fn shown(path: &Path) -> String {
    printable(&path.to_string_lossy()).into_owned()
}

/// A number from the input as a message shows it: as written for ordinary magnitudes (`0.25`,
/// `1500`), in exponent form beyond them (`-1e-300`, `1e300`), so no message runs to hundreds of
/// digits. Rust's `{}` writes every digit of an f64.
pub fn number(x: f64) -> String {
    let magnitude = x.abs();
    if !x.is_finite() || magnitude == 0.0 || (1e-4..1e16).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Numbers from the input as a list, each as [`number`] shows it: `[1, -1e-300, 0.5]`.
pub fn numbers(values: &[f64]) -> String {
    format!("[{}]", values.iter().map(|&x| number(x)).collect::<Vec<_>>().join(", "))
}

/// A Vulkan result by its name in the specification (`ERROR_OUT_OF_DEVICE_MEMORY`), or its number
/// when the name is not known to illume.
fn result_name(result: vk::Result) -> String {
    let name = format!("{result:?}");
    if name.starts_with(|c: char| c.is_ascii_uppercase()) && !name.contains('(') {
        name
    } else {
        format!("VkResult {}", result.as_raw())
    }
}

/// Bytes as people read them: 2.0 GiB, 512.0 MiB, 300 bytes.
pub fn bytes(n: u64) -> String {
    const UNITS: [(&str, u64); 3] = [("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)];
    match UNITS.iter().find(|(_, size)| n >= *size) {
        Some((unit, size)) => format!("{:.1} {unit}", n as f64 / *size as f64),
        None => format!("{n} bytes"),
    }
}

/// Two sizes that would print the same (2.0 GiB against 2.0 GiB) print in bytes as well.
fn compared(need: u64, limit: u64) -> (String, String) {
    let (a, b) = (bytes(need), bytes(limit));
    if a == b {
        (format!("{a} ({need} bytes)"), format!("{b} ({limit} bytes)"))
    } else {
        (a, b)
    }
}

fn out_of_memory(what: &str, need: u64, heap: &Option<Heap>, shortage: Shortage) -> String {
    let kind = |h: &Heap| if h.device_local { "device-local" } else { "host" };
    let heap_name = |h: &Heap| format!("heap {} ({}, {})", h.index, kind(h), bytes(h.bytes));
    match (shortage, heap) {
        (Shortage::AllocationLimit(limit), _) => {
            let (need, limit) = compared(need, limit);
            format!("{what} needs {need}, the device allows {limit} per allocation (maxMemoryAllocationSize)")
        }
        (Shortage::BufferLimit(limit), _) => {
            let (need, limit) = compared(need, limit);
            format!("{what} needs {need}, the device allows {limit} per buffer (maxBufferSize)")
        }
        (Shortage::HostBudget(budget), _) => {
            let (need, budget) = compared(need, budget);
            format!("out of memory: {what} needs about {need} of host memory, more than the {budget} available")
        }
        (Shortage::HostAllocation, _) => {
            format!("out of memory: {what} needs {} of host memory, which could not be had", bytes(need))
        }
        (Shortage::HeapSize, Some(h)) => {
            let (need, size) = compared(need, h.bytes);
            format!("{what} needs {need}, more than the whole of heap {} ({}, {size})", h.index, kind(h))
        }
        (Shortage::HeapSize, None) => format!("{what} needs {}, more than its memory heap holds", bytes(need)),
        (Shortage::Exhausted(result), Some(h)) => {
            format!(
                "out of memory: {what} needs {}, and {} has no room for it ({})",
                bytes(need),
                heap_name(h),
                result_name(result)
            )
        }
        (Shortage::Exhausted(result), None) => format!("out of memory: {what} needs {} ({})", bytes(need), result_name(result)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_one_line_and_name_the_numbers() {
        let e = Error::OutOfMemory {
            what: "the lit image".into(),
            bytes: 2_147_766_336,
            heap: None,
            shortage: Shortage::AllocationLimit(1 << 31),
        };
        assert_eq!(
            e.to_string(),
            "the lit image needs 2.0 GiB (2147766336 bytes), the device allows 2.0 GiB (2147483648 bytes) per allocation \
             (maxMemoryAllocationSize)"
        );
        assert_eq!(e.class(), ErrorClass::OutOfMemory);
        let lost = Error::vk("vkQueueSubmit", vk::Result::ERROR_DEVICE_LOST);
        assert!(matches!(lost, Error::DeviceLost { call: "vkQueueSubmit" }));
        assert_eq!(lost.class(), ErrorClass::DeviceLost);
        let oom = Error::vk("vkCreateImage", vk::Result::ERROR_OUT_OF_HOST_MEMORY);
        assert_eq!(oom.to_string(), "vulkan: vkCreateImage failed: ERROR_OUT_OF_HOST_MEMORY");
        assert_eq!(oom.class(), ErrorClass::OutOfMemory);
        let timeout = Error::Timeout { what: "frame".into(), timeout: Duration::from_secs(600) };
        assert_eq!(timeout.class(), ErrorClass::DeviceLost);
        for e in [e, lost, oom, timeout] {
            assert!(!e.to_string().contains('\n'), "{e}");
        }
        assert_eq!(bytes(300), "300 bytes");
        assert_eq!(
            Error::vk("vkCreateImage", vk::Result::from_raw(-77)).to_string(),
            "vulkan: vkCreateImage failed: VkResult -77"
        );
    }

    #[test]
    fn names_from_the_input_are_escaped_and_numbers_short() {
        let e = Error::scene("o/\u{1b}[2J\u{202e}x.gltf", "camera '\u{1b}]0;t\u{7}' is unknown");
        assert_eq!(e.to_string(), "o/\\u{1b}[2J\\u{202e}x.gltf: camera '\\u{1b}]0;t\\u{7}' is unknown");
        assert_eq!(Error::Options("a\nb\rc".into()).to_string(), "a\\u{a}b\\u{d}c");
        assert_eq!(Error::Output { path: "\u{1b}".into(), message: "x".into() }.to_string(), "\\u{1b}: x");
        assert_eq!(
            [number(-1e-300), number(0.25), number(1500.0), number(1e300), number(0.0)],
            ["-1e-300", "0.25", "1500", "1e300", "0"]
        );
        assert_eq!([number(f64::NAN), number(f64::INFINITY), number(1e-5), number(2e16)], ["NaN", "inf", "1e-5", "2e16"]);
        assert_eq!(numbers(&[1.0, -1e-300, 0.5]), "[1, -1e-300, 0.5]");
        assert_eq!(bytes(3 << 29), "1.5 GiB");
    }
}
