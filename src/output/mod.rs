//! Files a person or another tool can read: NumPy grids with their placement, and pictures; and
//! the sky images the tools read.

mod frame_file;
mod npy;
mod picture;
mod sky_file;

pub use frame_file::{FrameFormat, LinearFrame, read_linear_exr, write_frame};
pub use npy::{write_grid_export, write_npy_u8};
pub use picture::{PanelView, axis_views, octree_axis_views, render_panels};
pub use sky_file::read_sky;
