//! The thin Vulkan layer: the device handle voxgi works through, memory, barriers, pipelines and
//! the GPU profiler. An engine builds a [`Gpu`] from its own handles; [`Context`] is the
//! standalone setup used by the CLI and the tests.

pub mod barrier;
mod context;
mod gpu;
mod memory;
mod one_shot;
pub mod pass_list;
pub mod pipeline;
mod profiler;
pub mod reflect;

pub(crate) use barrier::color_range;
pub use context::{Context, ContextOptions, ValidationCounts};
pub use gpu::{
    Gpu, GpuDesc, MemoryInUse, REQUIRED_DEVICE_EXTENSIONS, missing_requirements, required_device_features,
    required_vulkan12_features,
};
pub(crate) use memory::color_layers;
pub use memory::{Buffer, Image, ImageDesc, TexelView};
pub use pass_list::{
    Access, PassList, PassRecord, Use, host_timings, record_and_time, record_and_wait, record_host_timed,
};
pub use profiler::{PassTiming, Profiler};
