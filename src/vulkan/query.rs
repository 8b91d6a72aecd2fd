//! Timestamp queries: every pass brackets itself with two timestamps from the start, so profiling is
//! a view on data the renderer always records. Ticks are masked to timestampValidBits and scaled by
//! timestampPeriod (on lavapipe: CPU nanoseconds, period 1).

use super::device::Device;
use crate::error::Result;
use ash::vk;
use std::sync::Arc;

pub struct TimestampPool {
    device: Arc<Device>,
    pool: vk::QueryPool,
    capacity: u32,
    names: Vec<&'static str>,
}

impl TimestampPool {
    /// Room for `passes` passes (two timestamps each).
    pub fn new(device: &Arc<Device>, passes: u32) -> Result<Self> {
        let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2 * passes);
        // SAFETY: valid create-info; destroyed in Drop.
        let pool = unsafe { device.raw.create_query_pool(&info, None) }?;
        device.name(pool, "pass timestamps");
        Ok(TimestampPool { device: device.clone(), pool, capacity: 2 * passes, names: Vec::new() })
    }

    /// Resets the pool inside the command buffer, before any query is written.
    pub fn reset(&mut self, cmd: vk::CommandBuffer) {
        self.names.clear();
        // SAFETY: `cmd` is recording, outside a render pass instance.
        unsafe { self.device.raw.cmd_reset_query_pool(cmd, self.pool, 0, self.capacity) };
    }

    /// Writes the start timestamp of pass `name`; pair with [`end`](Self::end).
    pub fn begin(&mut self, cmd: vk::CommandBuffer, name: &'static str) {
        let index = 2 * self.names.len() as u32;
        assert!(index < self.capacity, "timestamp pool too small for pass {name}");
        self.names.push(name);
        // ALL_COMMANDS: the timestamp is written once every earlier command has reached this point.
        // SAFETY: `cmd` is recording; the query was reset in this command buffer.
        unsafe { self.device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, self.pool, index) };
    }

    pub fn end(&mut self, cmd: vk::CommandBuffer) {
        let index = 2 * self.names.len() as u32 - 1;
        // SAFETY: as in begin().
        unsafe { self.device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, self.pool, index) };
    }

    /// Milliseconds per pass, after the frame's fence has signalled.
    pub fn read(&self) -> Result<Vec<(&'static str, f64)>> {
        let count = 2 * self.names.len();
        if count == 0 {
            return Ok(Vec::new());
        }
        let mut ticks = vec![0u64; count];
        // SAFETY: all queries 0..count were written by a completed submission; WAIT makes it explicit.
        unsafe {
            self.device.raw.get_query_pool_results(self.pool, 0, &mut ticks, vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT)
        }?;
        let bits = self.device.info.timestamp_valid_bits;
        let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 };
        let period = self.device.info.timestamp_period_ns as f64;
        Ok(self
            .names
            .iter()
            .enumerate()
            .map(|(i, &name)| {
                let (a, b) = (ticks[2 * i] & mask, ticks[2 * i + 1] & mask);
                (name, b.wrapping_sub(a) as f64 * period * 1e-6)
            })
            .collect())
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        // SAFETY: no pending command buffer uses the pool.
        unsafe { self.device.raw.destroy_query_pool(self.pool, None) };
    }
}
