//! The frame as a list of passes. Each pass declares the buffers and images it reads and writes;
//! the list derives the barriers between passes from those declarations (precise stages,
//! accesses and image layouts, one `vkCmdPipelineBarrier2` before a pass that needs any), wraps
//! each pass in a debug label and a timestamp pair, and remembers which passes were recorded and
//! which were skipped, and why.
//!
//! Within a list every hazard is tracked exactly. What happened before the list (an earlier
//! submission, or the engine's own commands before voxgi's) is not known: the first use of a
//! resource in a list waits for all earlier commands' writes (`ALL_COMMANDS` / `MEMORY_WRITE`).
//! Images remember their layout between lists ([`Image::layout`]).
//!
//! Images with STORAGE usage stay in GENERAL for storage, sampled and transfer access alike, so
//! a structure that is filled by compute and then sampled every frame never changes layout;
//! other images use the optimal layout of each access.
//!
//! A compute pass declares each resource it binds once, as a [`crate::vk::pipeline::Bound`]:
//! its descriptor (at the binding of its position) and its use come from the one declaration
//! ([`crate::vk::pipeline::bind`]), and only what the shaders reach by buffer device address or
//! as dispatch arguments is declared as a bare [`Use`]: the octree build's steps, which reach the
//! tree by address, each declare what their shader reads and writes; raster passes declare the
//! scenes' vertex buffers they draw (a deforming object's are copied into by a frame) and bind
//! only host-written uniforms and static textures besides, which need no barrier. Because a resource's first use waits
//! on all earlier commands of the queue, frames submitted one after another are ordered on the
//! GPU without waits on the host (see [`crate::gi::FrameTargets`]).

use std::collections::HashMap;

use ash::vk;

use super::gpu::Gpu;
use super::memory::{Buffer, Image};
use super::one_shot::OneShot;
use super::profiler::{PassTiming, Profiler};
use crate::error::Result;

/// How a pass uses a resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Storage or uniform reads in compute shaders.
    ComputeRead,
    /// Storage writes (and reads, atomics) in compute shaders.
    ComputeWrite,
    /// Sampled (filtered or fetched) in compute shaders.
    ComputeSampled,
    /// Storage or uniform reads in the vertex, geometry or fragment stage.
    GraphicsRead,
    /// Storage writes (and reads, atomics) in the geometry or fragment stage.
    GraphicsWrite,
    /// Sampled in fragment shaders.
    FragmentSampled,
    /// Rendered into as a colour attachment.
    ColorAttachment,
    /// Tested and written as the depth attachment.
    DepthAttachment,
    /// Indirect dispatch or draw arguments.
    IndirectArgs,
    /// Read as the index buffer of a draw.
    IndexRead,
    /// Read as a vertex buffer of a draw.
    VertexRead,
    /// Source of a copy.
    TransferRead,
    /// Destination of a copy, clear or fill.
    TransferWrite,
}

/// The synchronization2 terms of an [`Access`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct AccessInfo {
    stages: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
    writes: bool,
}

impl Access {
    fn info(self) -> AccessInfo {
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        let graphics_shaders = S::VERTEX_SHADER | S::GEOMETRY_SHADER | S::FRAGMENT_SHADER;
        let (stages, access, writes) = match self {
            Access::ComputeRead => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::UNIFORM_READ, false),
            Access::ComputeWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, true),
            Access::ComputeSampled => (S::COMPUTE_SHADER, A::SHADER_SAMPLED_READ, false),
            Access::GraphicsRead => (graphics_shaders, A::SHADER_STORAGE_READ | A::UNIFORM_READ, false),
            Access::GraphicsWrite => {
                (S::GEOMETRY_SHADER | S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, true)
            }
            Access::FragmentSampled => (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, false),
            Access::ColorAttachment => {
                (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE, true)
            }
            Access::DepthAttachment => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                true,
            ),
            Access::IndirectArgs => (S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ, false),
            Access::IndexRead => (S::INDEX_INPUT, A::INDEX_READ, false),
            Access::VertexRead => (S::VERTEX_ATTRIBUTE_INPUT, A::VERTEX_ATTRIBUTE_READ, false),
            Access::TransferRead => (S::ALL_TRANSFER, A::TRANSFER_READ, false),
            Access::TransferWrite => (S::ALL_TRANSFER, A::TRANSFER_WRITE, true),
        };
        AccessInfo { stages, access, writes }
    }

    /// The layout an image with `usage` must be in for this access.
    fn layout(self, usage: vk::ImageUsageFlags) -> vk::ImageLayout {
        match self {
            Access::ColorAttachment => vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            Access::DepthAttachment => vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            _ if usage.contains(vk::ImageUsageFlags::STORAGE) => vk::ImageLayout::GENERAL,
            Access::ComputeSampled | Access::FragmentSampled => vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            Access::TransferRead => vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            Access::TransferWrite => vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            _ => vk::ImageLayout::GENERAL,
        }
    }
}

/// The layout a sampled image is in when a pass samples it (see the module documentation).
pub(crate) fn sampled_layout(image: &Image) -> vk::ImageLayout {
    Access::ComputeSampled.layout(image.usage)
}

/// One resource a pass uses, and how.
#[derive(Clone, Copy)]
pub struct Use<'a> {
    target: Target<'a>,
    access: Access,
    discard: bool,
}

#[derive(Clone, Copy)]
enum Target<'a> {
    Buffer(&'a Buffer),
    Image(&'a Image),
}

impl<'a> Use<'a> {
    /// The pass touches `buffer` this way.
    pub fn buffer(buffer: &'a Buffer, access: Access) -> Self {
        Self { target: Target::Buffer(buffer), access, discard: false }
    }

    /// The pass touches `image` this way (and needs the layout `access` implies).
    pub fn image(image: &'a Image, access: Access) -> Self {
        Self { target: Target::Image(image), access, discard: false }
    }

    /// The pass overwrites the resource without reading what was there: an image may start
    /// from UNDEFINED (only the execution dependency on earlier accesses remains).
    pub fn discard(mut self) -> Self {
        self.discard = true;
        self
    }

    fn key(&self) -> u64 {
        use ash::vk::Handle;
        match self.target {
            Target::Buffer(buffer) => buffer.raw.as_raw(),
            Target::Image(image) => image.raw.as_raw(),
        }
    }
}

/// What the list knows of one resource's last accesses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct SyncState {
    /// The last write, not yet overwritten.
    write_stages: vk::PipelineStageFlags2,
    write_access: vk::AccessFlags2,
    /// Stages and accesses the last write has been made visible to.
    visible_stages: vk::PipelineStageFlags2,
    visible_access: vk::AccessFlags2,
    /// Stages that read since the last write (a later write must wait for them).
    read_stages: vk::PipelineStageFlags2,
}

impl SyncState {
    /// Before the list: any earlier command may have written or read the resource.
    const UNKNOWN: SyncState = SyncState {
        write_stages: vk::PipelineStageFlags2::ALL_COMMANDS,
        write_access: vk::AccessFlags2::MEMORY_WRITE,
        visible_stages: vk::PipelineStageFlags2::NONE,
        visible_access: vk::AccessFlags2::NONE,
        read_stages: vk::PipelineStageFlags2::ALL_COMMANDS,
    };
}

/// The dependency one use needs: (src stages, src access) → (dst stages, dst access), with a
/// layout change for images.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Dependency {
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
    layouts: (vk::ImageLayout, vk::ImageLayout),
}

/// Advances `state` by a use with `info` that needs the resource in `layouts.1` (it was in
/// `layouts.0`); returns the dependency to record first, if any.
fn dependency(
    state: &mut SyncState,
    info: AccessInfo,
    layouts: (vk::ImageLayout, vk::ImageLayout),
) -> Option<Dependency> {
    let transition = layouts.0 != layouts.1;
    let already_visible = state.visible_stages.contains(info.stages) && state.visible_access.contains(info.access);
    let written_since_visible = !(state.write_access.is_empty() || already_visible);
    let needed = if info.writes || transition {
        // A write (or a layout change, which writes) waits for the last write and every read
        // since, and makes its own result the one to wait for.
        let needed = transition || !state.write_stages.is_empty() || !state.read_stages.is_empty();
        let src = (state.write_stages | state.read_stages, state.write_access);
        *state = if info.writes {
            SyncState {
                write_stages: info.stages,
                write_access: info.access,
                visible_stages: vk::PipelineStageFlags2::NONE,
                visible_access: vk::AccessFlags2::NONE,
                read_stages: vk::PipelineStageFlags2::NONE,
            }
        } else {
            // The transition is the last write, and this read sees it.
            SyncState {
                write_stages: vk::PipelineStageFlags2::NONE,
                write_access: vk::AccessFlags2::NONE,
                visible_stages: info.stages,
                visible_access: info.access,
                read_stages: info.stages,
            }
        };
        needed.then_some(src)
    } else if written_since_visible {
        let src = (state.write_stages, state.write_access);
        state.visible_stages |= info.stages;
        state.visible_access |= info.access;
        state.read_stages |= info.stages;
        Some(src)
    } else {
        state.read_stages |= info.stages;
        None
    };
    needed.map(|src| Dependency { src, dst: (info.stages, info.access), layouts })
}

/// A pass that was recorded, or skipped with the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct PassRecord {
    /// The pass's name, also its debug label and timing name.
    pub name: String,
    /// `None` when the pass was recorded.
    pub skipped: Option<String>,
    /// Host wall-clock milliseconds from submitting the pass alone to its completion, for lists
    /// made by [`PassList::host_timed`]: a measure for drivers whose timestamps miss work
    /// (lavapipe finishes compute after the closing timestamp).
    pub host_milliseconds: Option<f64>,
}

/// The host times of the records a host-timed list made, as named timings.
pub fn host_timings(records: &[PassRecord]) -> Vec<PassTiming> {
    records
        .iter()
        .filter_map(|r| r.host_milliseconds.map(|milliseconds| PassTiming { name: r.name.clone(), milliseconds }))
        .collect()
}

/// Records passes into one command buffer. See the module documentation.
pub struct PassList<'p> {
    gpu: &'p Gpu,
    cmd: vk::CommandBuffer,
    profiler: &'p mut Profiler,
    tracked: HashMap<u64, SyncState>,
    records: Vec<PassRecord>,
    /// Set for [`PassList::host_timed`]: each pass is submitted alone, through this.
    host: Option<OneShot>,
    /// Put before every pass name (see [`PassList::set_prefix`]).
    prefix: String,
}

impl<'p> PassList<'p> {
    /// A list recording into `cmd` (recording, outside a render pass), timing each pass with
    /// `profiler`, whose frame the caller has begun in `cmd`.
    pub fn new(gpu: &'p Gpu, cmd: vk::CommandBuffer, profiler: &'p mut Profiler) -> Self {
        Self { gpu, cmd, profiler, tracked: HashMap::new(), records: Vec::new(), host: None, prefix: String::new() }
    }

    /// A list for tools that submits every pass alone and waits for it, timing it by the host
    /// clock as well as by `profiler`'s timestamps (whose frame it begins). Barriers work as in
    /// one command buffer, since submission order orders the passes.
    pub fn host_timed(gpu: &'p Gpu, profiler: &'p mut Profiler) -> Result<Self> {
        let one_shot = OneShot::new(&gpu.device, gpu.queue_family_index)?;
        let mut list = Self {
            gpu,
            cmd: vk::CommandBuffer::null(),
            profiler,
            tracked: HashMap::new(),
            records: Vec::new(),
            host: Some(one_shot),
            prefix: String::new(),
        };
        list.submit_alone(|list| {
            list.profiler.reset(list.cmd);
            Ok(())
        })?;
        Ok(list)
    }

    /// In a host-timed list: records `record` into the list's command buffer, submits it and
    /// waits; returns the host milliseconds from submission to completion.
    fn submit_alone(&mut self, record: impl FnOnce(&mut Self) -> Result<()>) -> Result<f64> {
        let Some(host) = &self.host else { return Ok(0.0) };
        self.cmd = host.begin(&self.gpu.device)?;
        record(self)?;
        let (device, queue) = (&self.gpu.device, self.gpu.queue);
        let Some(host) = &self.host else { return Ok(0.0) };
        host.end(device)?;
        let started = std::time::Instant::now();
        if let Err(e) = host.submit_and_wait(device, queue) {
            // The submission may be pending: the command buffer is neither reused nor destroyed.
            self.host = None;
            return Err(e);
        }
        Ok(started.elapsed().as_secs_f64() * 1e3)
    }

    /// Names the passes recorded from now on "`prefix`: name" (`None`: as they are), so that the
    /// same passes run for another purpose (dynamic objects' voxels) show apart in tables.
    pub fn set_prefix(&mut self, prefix: Option<&str>) {
        self.prefix = prefix.map_or_else(String::new, |p| format!("{p}: "));
    }

    /// The command buffer the list records into (for a host-timed list, the current pass's).
    pub fn command_buffer(&self) -> vk::CommandBuffer {
        self.cmd
    }

    /// Records one pass: the barrier its uses need, then `record` inside a debug label and a
    /// timestamp pair.
    pub fn pass(
        &mut self,
        name: &str,
        uses: &[Use<'_>],
        record: impl FnOnce(vk::CommandBuffer) -> Result<()>,
    ) -> Result<()> {
        let name = &format!("{}{name}", self.prefix);
        let body = |list: &mut Self| {
            list.barrier(uses);
            let scope = list.profiler.begin(list.cmd, name)?;
            let result = record(list.cmd);
            list.profiler.end(list.cmd, scope);
            result
        };
        let host_milliseconds = if self.host.is_some() {
            Some(self.submit_alone(body)?)
        } else {
            body(self)?;
            None
        };
        self.records.push(PassRecord { name: name.to_owned(), skipped: None, host_milliseconds });
        Ok(())
    }

    /// Notes a pass that the frame does not need, with the reason.
    pub fn skip(&mut self, name: &str, reason: impl Into<String>) {
        let name = format!("{}{name}", self.prefix);
        self.records.push(PassRecord { name, skipped: Some(reason.into()), host_milliseconds: None });
    }

    /// Every pass recorded or skipped so far, in order.
    pub fn records(&self) -> &[PassRecord] {
        &self.records
    }

    /// Ends the list: every pass recorded or skipped, in order, with the reasons for skipping.
    pub fn finish(mut self) -> Vec<PassRecord> {
        std::mem::take(&mut self.records)
    }

    /// Records the one barrier that makes `uses` safe after everything recorded before.
    fn barrier(&mut self, uses: &[Use<'_>]) {
        // One use per resource: a pass that uses a resource twice (say, as indirect arguments
        // and as storage) needs the union.
        let mut merged: Vec<(Use<'_>, AccessInfo)> = Vec::with_capacity(uses.len());
        for u in uses {
            let info = u.access.info();
            match merged.iter_mut().find(|(m, _)| m.key() == u.key()) {
                Some((m, combined)) => {
                    combined.stages |= info.stages;
                    combined.access |= info.access;
                    combined.writes |= info.writes;
                    m.discard &= u.discard;
                    // The attachment or storage use decides the layout.
                    if info.writes {
                        m.access = u.access;
                    }
                }
                None => merged.push((*u, info)),
            }
        }
        let mut global = (
            vk::PipelineStageFlags2::NONE,
            vk::AccessFlags2::NONE,
            vk::PipelineStageFlags2::NONE,
            vk::AccessFlags2::NONE,
        );
        let mut image_barriers = Vec::new();
        for (u, info) in merged {
            let state = self.tracked.entry(u.key()).or_insert(SyncState::UNKNOWN);
            match u.target {
                Target::Buffer(_) => {
                    let same = (vk::ImageLayout::UNDEFINED, vk::ImageLayout::UNDEFINED);
                    if let Some(dep) = dependency(state, info, same) {
                        global.0 |= dep.src.0;
                        global.1 |= dep.src.1;
                        global.2 |= dep.dst.0;
                        global.3 |= dep.dst.1;
                    }
                }
                Target::Image(image) => {
                    let new_layout = u.access.layout(image.usage);
                    let old_layout = if u.discard { vk::ImageLayout::UNDEFINED } else { image.layout() };
                    if let Some(dep) = dependency(state, info, (old_layout, new_layout)) {
                        image_barriers.push(
                            vk::ImageMemoryBarrier2::default()
                                .src_stage_mask(dep.src.0)
                                .src_access_mask(dep.src.1)
                                .dst_stage_mask(dep.dst.0)
                                .dst_access_mask(dep.dst.1)
                                .old_layout(dep.layouts.0)
                                .new_layout(dep.layouts.1)
                                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                                .image(image.raw)
                                .subresource_range(image.subresource_range()),
                        );
                    }
                    image.set_layout(new_layout);
                }
            }
        }
        let memory_barriers: Vec<vk::MemoryBarrier2> = if global.2.is_empty() {
            Vec::new()
        } else {
            vec![
                vk::MemoryBarrier2::default()
                    .src_stage_mask(global.0)
                    .src_access_mask(global.1)
                    .dst_stage_mask(global.2)
                    .dst_access_mask(global.3),
            ]
        };
        if memory_barriers.is_empty() && image_barriers.is_empty() {
            return;
        }
        let info =
            vk::DependencyInfo::default().memory_barriers(&memory_barriers).image_memory_barriers(&image_barriers);
        // SAFETY: cmd is recording outside a render pass; every image named is alive (the
        // caller's uses borrow them) and the barrier arrays live through the call.
        unsafe { self.gpu.device.cmd_pipeline_barrier2(self.cmd, &info) };
    }
}

impl Drop for PassList<'_> {
    fn drop(&mut self) {
        if let Some(host) = self.host.take() {
            // Every submission of the list was waited for.
            host.destroy(&self.gpu.device);
        }
    }
}

/// Makes every write recorded before it readable by the host once the submission completes.
fn host_visible(gpu: &Gpu, cmd: vk::CommandBuffer) {
    super::barrier::memory(
        &gpu.device,
        cmd,
        (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::MEMORY_WRITE),
        (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
    );
}

/// Records a pass list into a fresh command buffer with `profiler`'s single frame, submits it
/// and waits, with everything it wrote visible to the host. For uploads, builds and tools; an
/// engine records its lists into its own command buffers.
pub fn record_and_wait<R>(
    gpu: &Gpu,
    profiler: &mut Profiler,
    record: impl FnOnce(&mut PassList<'_>) -> Result<R>,
) -> Result<(R, Vec<PassRecord>)> {
    gpu.submit_and_wait(|cmd| {
        profiler.reset(cmd);
        let mut list = PassList::new(gpu, cmd, profiler);
        let value = record(&mut list)?;
        let records = list.finish();
        host_visible(gpu, cmd);
        Ok((value, records))
    })
}

/// Like [`record_and_wait`], with every pass submitted alone and timed by the host clock too
/// (see [`PassList::host_timed`]).
pub fn record_host_timed<R>(
    gpu: &Gpu,
    profiler: &mut Profiler,
    record: impl FnOnce(&mut PassList<'_>) -> Result<R>,
) -> Result<(R, Vec<PassRecord>)> {
    let mut list = PassList::host_timed(gpu, profiler)?;
    let value = record(&mut list)?;
    list.submit_alone(|list| {
        host_visible(list.gpu, list.cmd);
        Ok(())
    })?;
    Ok((value, list.finish()))
}

/// Records `record`, runs it and returns each pass's time: GPU timestamps, or on a software
/// device (whose timestamps miss compute work) the host clock with each pass submitted alone.
pub fn record_and_time(
    gpu: &Gpu,
    profiler: &mut Profiler,
    record: impl FnOnce(&mut PassList<'_>) -> Result<()>,
) -> Result<Vec<PassTiming>> {
    if gpu.is_software() {
        Ok(host_timings(&record_host_timed(gpu, profiler, record)?.1))
    } else {
        record_and_wait(gpu, profiler, record)?;
        profiler.read()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NONE: vk::ImageLayout = vk::ImageLayout::UNDEFINED;

    fn fresh() -> SyncState {
        SyncState {
            write_stages: vk::PipelineStageFlags2::NONE,
            write_access: vk::AccessFlags2::NONE,
            visible_stages: vk::PipelineStageFlags2::NONE,
            visible_access: vk::AccessFlags2::NONE,
            read_stages: vk::PipelineStageFlags2::NONE,
        }
    }

    #[test]
    fn read_after_write_waits_for_the_write_once() {
        let mut state = fresh();
        assert_eq!(dependency(&mut state, Access::ComputeWrite.info(), (NONE, NONE)), None, "nothing came before");
        let first = dependency(&mut state, Access::ComputeRead.info(), (NONE, NONE)).expect("RAW needs a barrier");
        assert_eq!(first.src, (vk::PipelineStageFlags2::COMPUTE_SHADER, Access::ComputeWrite.info().access));
        assert_eq!(first.dst, (vk::PipelineStageFlags2::COMPUTE_SHADER, Access::ComputeRead.info().access));
        assert_eq!(dependency(&mut state, Access::ComputeRead.info(), (NONE, NONE)), None, "already visible");
        let indirect = dependency(&mut state, Access::IndirectArgs.info(), (NONE, NONE)).expect("new reader stage");
        assert_eq!(indirect.dst.0, vk::PipelineStageFlags2::DRAW_INDIRECT);
    }

    #[test]
    fn a_layout_change_is_recorded_even_without_earlier_accesses() {
        let mut state = fresh();
        let layouts = (vk::ImageLayout::UNDEFINED, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        let dep = dependency(&mut state, Access::ColorAttachment.info(), layouts).expect("a transition");
        assert_eq!(dep.src, (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE));
        assert_eq!(dep.layouts, layouts);
    }

    #[test]
    fn write_after_read_waits_for_the_readers_without_access_flags() {
        let mut state = fresh();
        dependency(&mut state, Access::FragmentSampled.info(), (NONE, NONE));
        let war = dependency(&mut state, Access::ComputeWrite.info(), (NONE, NONE)).expect("WAR needs a barrier");
        assert_eq!(war.src, (vk::PipelineStageFlags2::FRAGMENT_SHADER, vk::AccessFlags2::NONE));
    }

    #[test]
    fn reads_of_untouched_data_need_nothing_and_layout_changes_always_do() {
        let mut state = fresh();
        assert_eq!(dependency(&mut state, Access::ComputeRead.info(), (NONE, NONE)), None);
        let layouts = (vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        let transition = dependency(&mut state, Access::ComputeSampled.info(), layouts).expect("a transition");
        assert_eq!(transition.layouts, layouts);
        assert_eq!(dependency(&mut state, Access::ComputeSampled.info(), (layouts.1, layouts.1)), None);
    }

    #[test]
    fn the_first_use_in_a_list_waits_for_everything_before_it() {
        let mut state = SyncState::UNKNOWN;
        let dep = dependency(&mut state, Access::ComputeRead.info(), (NONE, NONE)).expect("unknown history");
        assert_eq!(dep.src, (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::MEMORY_WRITE));
    }

    #[test]
    fn storage_images_stay_general_and_attachments_use_their_layouts() {
        let storage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let sampled = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED;
        assert_eq!(Access::ComputeSampled.layout(storage), vk::ImageLayout::GENERAL);
        assert_eq!(Access::ComputeSampled.layout(sampled), vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        assert_eq!(Access::ColorAttachment.layout(sampled), vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        assert_eq!(Access::DepthAttachment.layout(sampled), vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
    }
}
