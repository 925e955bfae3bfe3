//! Per-pass GPU timings: a timestamp pair and a debug label around every pass the pass list
//! records, read back as named milliseconds once the frame's submission completed, with query
//! pools per frame in flight. (lavapipe's timestamps miss most compute work; the host-timed pass
//! list submits each pass alone instead.)

use std::ffi::CString;
use std::sync::Arc;

use ash::vk;

use super::gpu::Gpu;
use crate::error::{Error, Result, VkResultExt};

/// The most scopes one frame may open; each takes two timestamp queries. A GI frame over a
/// 1024^3 octree records about 150 (the build alone takes 5 per level plus the bricks); the rest
/// is headroom for an engine's own scopes.
pub const MAX_SCOPES: u32 = 1024;

/// Time the GPU spent in one named pass.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTiming {
    /// The pass's name.
    pub name: String,
    /// Time between its timestamps.
    pub milliseconds: f64,
}

/// Wraps each pass in a debug label and a pair of timestamps, so every recording yields
/// per-pass GPU times. Holds one query pool per frame in flight, so a frame's timings can be
/// read once its own submission completed while the next one records. On a queue without
/// timestamps it still labels, and times nothing.
pub struct Profiler {
    gpu: Arc<Gpu>,
    frames: Vec<FrameQueries>,
    current: usize,
}

struct FrameQueries {
    pool: vk::QueryPool,
    scopes: Vec<String>,
}

/// A scope opened by [`Profiler::begin`]; close it with [`Profiler::end`].
#[must_use = "a scope must be closed with Profiler::end"]
pub struct Scope(u32);

impl Profiler {
    /// A profiler for one recording at a time (the tools' submit-and-wait).
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        Self::with_frames_in_flight(gpu, 1)
    }

    /// A profiler with a query pool for each of `frames` frames in flight.
    pub fn with_frames_in_flight(gpu: &Arc<Gpu>, frames: usize) -> Result<Self> {
        let mut profiler = Self { gpu: gpu.clone(), frames: Vec::new(), current: 0 };
        for _ in 0..frames.max(1) {
            let pool = if gpu.timestamp_valid_bits > 0 {
                let info =
                    vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2 * MAX_SCOPES);
                // SAFETY: valid device and create info; the pool is destroyed in Drop.
                unsafe { gpu.device.create_query_pool(&info, None) }.vk("vkCreateQueryPool")?
            } else {
                vk::QueryPool::null()
            };
            profiler.frames.push(FrameQueries { pool, scopes: Vec::new() });
        }
        Ok(profiler)
    }

    /// Starts a single-frame recording: the same as `begin_frame(cmd, 0)`.
    pub fn reset(&mut self, cmd: vk::CommandBuffer) {
        self.begin_frame(cmd, 0);
    }

    /// Starts recording frame slot `slot` (modulo the frames in flight): forgets that slot's
    /// earlier scopes and resets its queries in `cmd`. The slot's previous submission must have
    /// completed.
    pub fn begin_frame(&mut self, cmd: vk::CommandBuffer, slot: usize) {
        self.current = slot % self.frames.len();
        let frame = &mut self.frames[self.current];
        frame.scopes.clear();
        if frame.pool != vk::QueryPool::null() {
            // SAFETY: cmd is recording outside a render pass; the pool belongs to this device and
            // no pending submission uses this slot's queries.
            unsafe { self.gpu.device.cmd_reset_query_pool(cmd, frame.pool, 0, 2 * MAX_SCOPES) };
        }
    }

    /// Opens a timed scope (a debug label and a timestamp) in `cmd`; a frame holds at most `MAX_SCOPES`.
    pub fn begin(&mut self, cmd: vk::CommandBuffer, name: &str) -> Result<Scope> {
        let frame = &mut self.frames[self.current];
        let index = frame.scopes.len() as u32;
        if index >= MAX_SCOPES {
            return Err(Error::Limit {
                what: "profiler scopes in one frame",
                requested: u64::from(index) + 1,
                limit: u64::from(MAX_SCOPES),
                why: "the timestamp query pool is sized for MAX_SCOPES",
            });
        }
        frame.scopes.push(name.to_owned());
        let label = CString::new(name.replace('\0', " ")).unwrap_or_default();
        self.gpu.begin_label(cmd, &label);
        self.write_timestamp(cmd, 2 * index);
        Ok(Scope(index))
    }

    /// Closes `scope` with its second timestamp and ends its label.
    pub fn end(&mut self, cmd: vk::CommandBuffer, scope: Scope) {
        self.write_timestamp(cmd, 2 * scope.0 + 1);
        self.gpu.end_label(cmd);
    }

    fn write_timestamp(&self, cmd: vk::CommandBuffer, query: u32) {
        let pool = self.frames[self.current].pool;
        if pool != vk::QueryPool::null() {
            // SAFETY: the query was reset in this recording and is written once.
            unsafe { self.gpu.device.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, pool, query) };
        }
    }

    /// The timings of the single-frame recording: `read_frame(0)`.
    pub fn read(&self) -> Result<Vec<PassTiming>> {
        self.read_frame(0)
    }

    /// The timings of frame slot `slot`, in scope order. Call after its submission completed.
    pub fn read_frame(&self, slot: usize) -> Result<Vec<PassTiming>> {
        let frame = &self.frames[slot % self.frames.len()];
        if frame.pool == vk::QueryPool::null() || frame.scopes.is_empty() {
            return Ok(Vec::new());
        }
        let mut ticks = vec![0u64; 2 * frame.scopes.len()];
        // SAFETY: every query in range was written by a completed submission.
        unsafe {
            self.gpu.device.get_query_pool_results(
                frame.pool,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        let mask =
            if self.gpu.timestamp_valid_bits >= 64 { u64::MAX } else { (1u64 << self.gpu.timestamp_valid_bits) - 1 };
        let period_ns = f64::from(self.gpu.properties.limits.timestamp_period);
        Ok(frame
            .scopes
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let elapsed = ticks[2 * i + 1].wrapping_sub(ticks[2 * i]) & mask;
                PassTiming { name: name.clone(), milliseconds: elapsed as f64 * period_ns * 1e-6 }
            })
            .collect())
    }
}

impl Drop for Profiler {
    fn drop(&mut self) {
        for frame in &self.frames {
            // SAFETY: the pool is not in use once its results were read or the work was
            // abandoned; a null pool is ignored.
            unsafe { self.gpu.device.destroy_query_pool(frame.pool, None) };
        }
    }
}
