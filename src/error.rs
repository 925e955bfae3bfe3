//! The one error type the library returns.

use std::path::PathBuf;

use ash::vk;

/// Everything that can go wrong inside voxgi that a caller cannot rule out in advance.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A Vulkan entry point returned an error (device loss and out-of-memory included).
    #[error("Vulkan call {call} failed: {result}")]
    Vulkan {
        /// The entry point, e.g. `vkCreateImage`.
        call: &'static str,
        /// What it returned.
        result: vk::Result,
    },
    /// The Vulkan loader (libvulkan) could not be found or opened.
    #[error("could not load the Vulkan library: {0}")]
    Loader(String),
    /// No physical device has what voxgi needs; the message names what is missing.
    #[error("no usable Vulkan device: {0}")]
    NoDevice(String),
    /// `gpu-allocator` could not place a resource.
    #[error("GPU memory allocation for {what} failed: {source}")]
    Allocation {
        /// The resource, by its debug name.
        what: String,
        /// The allocator's reason.
        #[source]
        source: gpu_allocator::AllocationError,
    },
    /// A scene file is malformed or holds what voxgi cannot use.
    #[error("{file}: {element}: {message}")]
    Scene {
        /// The file.
        file: PathBuf,
        /// The element within it (a mesh, an accessor, a node, …).
        element: String,
        /// What is wrong with it.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A request beyond a device or format limit.
    #[error("{what} is {requested}, beyond the limit of {limit}: {why}")]
    Limit {
        /// The quantity requested.
        what: &'static str,
        /// How much was requested.
        requested: u64,
        /// The most there may be.
        limit: u64,
        /// Where the limit comes from.
        why: &'static str,
    },
    /// A request below the least a setting or format allows.
    #[error("{what} is {requested}, below the minimum of {minimum}: {why}")]
    Minimum {
        /// The quantity requested.
        what: &'static str,
        /// How much was requested.
        requested: u64,
        /// The least there may be.
        minimum: u64,
        /// Where the minimum comes from.
        why: &'static str,
    },
    /// A setting or argument that cannot be used, with the reason.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// A shader declares a descriptor its pipeline layout does not bind as it wants (a
    /// programming error inside voxgi, caught when the pipeline is created).
    #[error("shader {shader}: set {set} binding {binding} is {shader_wants} in the shader, {layout_has} in its layout")]
    ShaderInterface {
        /// The shader's source file.
        shader: String,
        /// The descriptor set.
        set: u32,
        /// The binding within it.
        binding: u32,
        /// What the shader declares.
        shader_wants: String,
        /// What the layout binds there.
        layout_has: String,
    },
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Tags a failed `ash` call with the name of the Vulkan entry point.
pub(crate) trait VkResultExt<T> {
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| Error::Vulkan { call, result })
    }
}

impl Error {
    pub(crate) fn scene(file: impl Into<PathBuf>, element: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Scene { file: file.into(), element: element.into(), message: message.into() }
    }
}
