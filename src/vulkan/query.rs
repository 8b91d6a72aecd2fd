//! Per-pass queries: every pass brackets itself with two timestamps and, where the device has the
//! pipelineStatisticsQuery feature, one pipeline-statistics query (vertex, fragment and compute shader
//! invocations). Recorded from the start, so profiling is a view on data every frame has. Ticks are
//! masked to timestampValidBits and scaled by timestampPeriod (on lavapipe: CPU nanoseconds, period 1).
//!
//! A queue without timestamps (timestampValidBits 0) gets none written: the frame is then timed as
//! one group, by the host's clock from submission to fence ([`TimingSource::HostWallClock`]).

use super::capabilities::Need;
use super::device::Device;
use crate::error::Result;
use ash::vk;
use std::sync::Arc;
use std::time::Duration;

pub struct TimestampPool {
    device: Arc<Device>,
    /// None where the queue writes no timestamps.
    pool: Option<vk::QueryPool>,
    /// One pipeline-statistics query per pass, if the device supports them.
    statistics: Option<vk::QueryPool>,
    capacity: u32,
    names: Vec<&'static str>,
}

/// The statistics a pass records, in the order Vulkan returns them (ascending flag bits).
const STATISTICS: vk::QueryPipelineStatisticFlags = vk::QueryPipelineStatisticFlags::from_raw(
    vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS.as_raw()
        | vk::QueryPipelineStatisticFlags::COMPUTE_SHADER_INVOCATIONS.as_raw(),
);

/// Where a pass's time comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub enum TimingSource {
    /// Two timestamps around the pass, written by the device.
    #[default]
    DeviceTimestamps,
    /// The host's clock from submission to fence, around the whole frame (one group): the device's
    /// queue writes no timestamps.
    HostWallClock,
}

/// The entry of a frame timed by the host: one group, every pass.
pub const HOST_TIMED_FRAME: &str = "frame (host clock)";

/// What one pass (or, timed by the host, the frame) cost.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct PassStats {
    pub name: &'static str,
    pub ms: f64,
    pub timing: TimingSource,
    /// When it began, in ms after the frame's first timestamp (the gaps between passes are barriers).
    pub start_ms: f64,
    /// None where the device has no pipeline-statistics queries.
    pub vertex_invocations: Option<u64>,
    pub fragment_invocations: Option<u64>,
    pub compute_invocations: Option<u64>,
}

impl TimestampPool {
    /// Room for `passes` passes (two timestamps each).
    pub fn new(device: &Arc<Device>, passes: u32) -> Result<Self> {
        // Built from None: an error drops the half-made pool, whose Drop destroys what was made.
        let mut pools =
            TimestampPool { device: device.clone(), pool: None, statistics: None, capacity: 2 * passes, names: Vec::new() };
        if device.capabilities.has(&Need::Timestamps) {
            let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2 * passes);
            // SAFETY: valid create-info; destroyed in Drop.
            let pool = device.create("vkCreateQueryPool", || unsafe { device.raw.create_query_pool(&info, None) })?;
            device.name(pool, "pass timestamps");
            pools.pool = Some(pool);
        }
        if device.info.pipeline_statistics_query {
            let info = vk::QueryPoolCreateInfo::default()
                .query_type(vk::QueryType::PIPELINE_STATISTICS)
                .query_count(passes)
                .pipeline_statistics(STATISTICS);
            // SAFETY: the feature was enabled at device creation; destroyed in Drop.
            let stats = device.create("vkCreateQueryPool", || unsafe { device.raw.create_query_pool(&info, None) })?;
            device.name(stats, "pass pipeline statistics");
            pools.statistics = Some(stats);
        }
        Ok(pools)
    }

    /// Where this pool's times come from.
    pub fn timing(&self) -> TimingSource {
        if self.pool.is_some() {
            TimingSource::DeviceTimestamps
        } else {
            TimingSource::HostWallClock
        }
    }

    /// Resets the pool inside the command buffer, before any query is written.
    pub fn reset(&mut self, cmd: vk::CommandBuffer) {
        self.names.clear();
        // SAFETY: `cmd` is recording, outside a render pass instance.
        unsafe {
            if let Some(pool) = self.pool {
                self.device.raw.cmd_reset_query_pool(cmd, pool, 0, self.capacity);
            }
            if let Some(stats) = self.statistics {
                self.device.raw.cmd_reset_query_pool(cmd, stats, 0, self.capacity / 2);
            }
        }
    }

    /// Writes the start timestamp of pass `name` and begins its statistics query; pair with
    /// [`end`](Self::end). Both must be outside a dynamic-rendering instance.
    pub fn begin(&mut self, cmd: vk::CommandBuffer, name: &'static str) {
        let index = 2 * self.names.len() as u32;
        assert!(index < self.capacity, "timestamp pool too small for pass {name}");
        self.names.push(name);
        // ALL_COMMANDS: the timestamp is written once every earlier command has reached this point.
        // SAFETY: `cmd` is recording; the query was reset in this command buffer.
        unsafe {
            if let Some(pool) = self.pool {
                self.device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, pool, index);
            }
            if let Some(stats) = self.statistics {
                self.device.raw.cmd_begin_query(cmd, stats, index / 2, vk::QueryControlFlags::empty());
            }
        }
    }

    pub fn end(&mut self, cmd: vk::CommandBuffer) {
        let index = 2 * self.names.len() as u32 - 1;
        // SAFETY: as in begin(); the statistics query of this pass is active.
        unsafe {
            if let Some(stats) = self.statistics {
                self.device.raw.cmd_end_query(cmd, stats, index / 2);
            }
            if let Some(pool) = self.pool {
                self.device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, pool, index);
            }
        }
    }

    /// Time and invocation counts per pass, after the frame's fence has signalled. Without
    /// timestamps: one entry, [`HOST_TIMED_FRAME`], of `host` (the submission's wall-clock time)
    /// and the passes' invocations summed.
    pub fn read(&self, host: Duration) -> Result<Vec<PassStats>> {
        let passes = self.names.len();
        if passes == 0 {
            return Ok(Vec::new());
        }
        let mut counts = vec![[0u64; 3]; passes];
        if let Some(stats) = self.statistics {
            // SAFETY: all queries were written by a completed submission (WAIT makes it explicit);
            // each returns three u64 (the three statistics flags).
            let read = unsafe {
                self.device.raw.get_query_pool_results(
                    stats,
                    0,
                    &mut counts,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            };
            self.device.vk("vkGetQueryPoolResults", read)?;
        }
        let has = self.statistics.is_some();
        let Some(pool) = self.pool else {
            let sum = |i: usize| has.then(|| counts.iter().map(|c| c[i]).sum());
            return Ok(vec![PassStats {
                name: HOST_TIMED_FRAME,
                ms: host.as_secs_f64() * 1e3,
                start_ms: 0.0,
                timing: TimingSource::HostWallClock,
                vertex_invocations: sum(0),
                fragment_invocations: sum(1),
                compute_invocations: sum(2),
            }]);
        };
        let mut ticks = vec![0u64; 2 * passes];
        // SAFETY: as above.
        let read = unsafe {
            self.device.raw.get_query_pool_results(
                pool,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        };
        self.device.vk("vkGetQueryPoolResults", read)?;
        let bits = self.device.info.timestamp_valid_bits;
        let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 };
        let period = self.device.info.timestamp_period_ns as f64;
        let first = ticks[0] & mask;
        let ms = |from: u64, to: u64| (to.wrapping_sub(from) & mask) as f64 * period * 1e-6;
        Ok(self
            .names
            .iter()
            .enumerate()
            .map(|(i, &name)| {
                let (a, b) = (ticks[2 * i] & mask, ticks[2 * i + 1] & mask);
                let c = counts[i];
                PassStats {
                    name,
                    ms: ms(a, b),
                    start_ms: ms(first, a),
                    timing: TimingSource::DeviceTimestamps,
                    vertex_invocations: has.then_some(c[0]),
                    fragment_invocations: has.then_some(c[1]),
                    compute_invocations: has.then_some(c[2]),
                }
            })
            .collect())
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        // SAFETY: no pending command buffer uses the pool.
        unsafe {
            if let Some(pool) = self.pool {
                self.device.raw.destroy_query_pool(pool, None);
            }
            if let Some(stats) = self.statistics {
                self.device.raw.destroy_query_pool(stats, None);
            }
        }
    }
}
