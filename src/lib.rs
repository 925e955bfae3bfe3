//! voxgi: GPU voxelization and voxel cone tracing for Vulkan engines, on raw `ash`.
//!
//! The library records into the caller's command buffers with the caller's device, queue and
//! allocator (see [`vk::Gpu::from_raw`]); [`vk::Context`] is a standalone setup for tools.

// Every public item is documented; one without docs is a warning, which the no-warnings rule for
// cargo build and clippy catches.
#![warn(missing_docs)]

#[cfg(feature = "tools")]
pub mod bench;
pub mod error;
pub mod gi;
/// Numbers Rust and GLSL share (limits, epsilons, loop caps, enum codes): `build.rs` writes each
/// into the generated `constants.glsl`, so the two sides cannot drift.
pub mod gpu_constants;
pub mod grid;
#[cfg(feature = "tools")]
pub mod output;
pub mod passes;
#[cfg(feature = "tools")]
pub mod reference;
#[cfg(feature = "tools")]
pub mod runner;
pub mod scene;
pub mod vk;
pub mod voxels;

/// Every shader module, compiled from `glsl/` at build time.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

pub use error::{Error, Result};
