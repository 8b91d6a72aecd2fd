//! Fault injection: make the next Vulkan calls of some kind fail as a driver would, so that the
//! error paths can be tested (every object made before the failure is destroyed, the error says what
//! failed, the context keeps working — or, after device loss, refuses to). The calls are checked
//! before they are made, so an injected failure never leaves a half-made object behind.

use crate::error::{Error, Result};
use ash::vk;
use std::sync::Mutex;

/// Which calls an injected fault hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultTarget {
    /// vkAllocateMemory, failing with VK_ERROR_OUT_OF_DEVICE_MEMORY.
    Allocations,
    /// Every call that makes an object (vkCreate*, vkAllocate*), failing with
    /// VK_ERROR_OUT_OF_HOST_MEMORY (vkAllocateMemory with VK_ERROR_OUT_OF_DEVICE_MEMORY).
    Creations,
    /// vkQueueSubmit, failing with VK_ERROR_DEVICE_LOST (nothing is submitted).
    Submissions,
    /// vkWaitForFences, failing with VK_ERROR_OUT_OF_HOST_MEMORY without waiting: the submission
    /// may still be running when the wait returns.
    FenceWaits,
    /// vkQueueSubmit panics instead of being called (nothing is submitted): a bug's stand-in, for
    /// testing the code that contains one.
    Panics,
}

/// Let `skip` calls of `target` through, then fail the next `fail`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultPlan {
    pub target: FaultTarget,
    pub skip: u32,
    pub fail: u32,
}

/// The kind of a checked call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Call {
    Allocate,
    Create,
    Submit,
    Wait,
}

/// The plan in force, shared by everything made on one device.
#[derive(Default)]
pub struct Faults(Mutex<Option<FaultPlan>>);

impl Faults {
    pub fn set(&self, plan: Option<FaultPlan>) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = plan;
    }

    /// Injected failures still to come.
    pub fn pending(&self) -> u32 {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).map_or(0, |p| p.fail)
    }

    /// Fails `call` if the plan says so.
    pub(crate) fn check(&self, call: &'static str, kind: Call) -> Result<()> {
        match self.injected(call, kind) {
            Some(result) => Err(Error::vk(call, result)),
            None => Ok(()),
        }
    }

    /// The result an injected failure of `call` returns, if the plan fails it.
    pub(crate) fn injected(&self, call: &'static str, kind: Call) -> Option<vk::Result> {
        let mut plan = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let p = plan.as_mut()?;
        let hit = match p.target {
            FaultTarget::Allocations => kind == Call::Allocate,
            FaultTarget::Creations => matches!(kind, Call::Allocate | Call::Create),
            FaultTarget::Submissions | FaultTarget::Panics => kind == Call::Submit,
            FaultTarget::FenceWaits => kind == Call::Wait,
        };
        if !hit || p.fail == 0 {
            return None;
        }
        if p.skip > 0 {
            p.skip -= 1;
            return None;
        }
        p.fail -= 1;
        if p.target == FaultTarget::Panics {
            drop(plan);
            panic!("injected panic before {call}");
        }
        let result = match kind {
            Call::Allocate => vk::Result::ERROR_OUT_OF_DEVICE_MEMORY,
            Call::Create | Call::Wait => vk::Result::ERROR_OUT_OF_HOST_MEMORY,
            Call::Submit => vk::Result::ERROR_DEVICE_LOST,
        };
        log::debug!("injected fault: {call} fails with {result:?}");
        Some(result)
    }
}
