//! Records a frame's passes into one command buffer: before each pass the barriers its uses need
//! (from the access tracker), then its commands between two timestamps.

use super::Pass;
use crate::vulkan::query::TimestampPool;
use crate::vulkan::{Device, Tracker, Use};
use ash::vk;

pub struct Recorder<'a> {
    device: &'a Device,
    cmd: vk::CommandBuffer,
    tracker: Tracker,
    timestamps: &'a mut TimestampPool,
}

impl<'a> Recorder<'a> {
    /// Starts recording into `cmd`, which is in the recording state; resets the timestamp queries.
    pub fn new(device: &'a Device, cmd: vk::CommandBuffer, timestamps: &'a mut TimestampPool) -> Self {
        timestamps.reset(cmd);
        Recorder { device, cmd, tracker: Tracker::default(), timestamps }
    }

    /// Records `pass` (nothing for a pass the frame does not have: None).
    pub fn run(&mut self, pass: &impl Pass) {
        let name = pass.timestamp();
        self.tracker.transition(self.device, self.cmd, name.unwrap_or("untimed pass"), &pass.uses());
        if let Some(name) = name {
            self.timestamps.begin(self.cmd, name);
        }
        pass.record(self.device, self.cmd);
        if name.is_some() {
            self.timestamps.end(self.cmd);
        }
    }

    /// The barriers for what happens after the command buffer: the host reads after the fence.
    pub fn finish(mut self, after: &[Use]) {
        self.tracker.transition(self.device, self.cmd, "the host", after);
    }
}
