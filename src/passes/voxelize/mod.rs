//! Voxelization: a scene's triangles into the voxels they cover, exactly, through one of three
//! paths that give the same voxels word for word ([`VoxelPath`]).
//!
//! # The rasterizer path (`glsl/voxelize.{vert,geom,frag}`)
//!
//! 1. **Vertex**: positions to grid units (voxel `(i, j, k)` spans `[i, i+1]³`), one f32 matrix
//!    per draw composed in f64 ([`Grid::model_to_grid`](crate::grid::Grid::model_to_grid)).
//! 2. **Geometry**: the triangle's geometric normal picks the dominant axis (largest `|n|`
//!    component, ties to the lower axis; zero-area and non-finite triangles are dropped and
//!    counted). The triangle is projected onto that grid plane and each edge pushed out by the
//!    pixel square's support (plus 1/64 px for the rasterizer's snapping), so every pixel whose
//!    square touches the triangle gets a fragment. Where the offset edges meet ill-conditioned
//!    (sharp slivers) the triangle's bounding box is rasterized instead, and counted.
//! 3. **Fragment**: discards pixels outside the triangle's 2D box and pixels only the
//!    enlargement reaches, then walks the voxels of its column that the plane's depth range over
//!    the pixel spans (at most 4; `MAX_COLUMN_VOXELS` = 5 with rounding headroom) and runs the
//!    rest of the exact overlap test on each (Schwarz & Seidel's form of the triangle/box test).
//!    Thin mode uses the cube's inscribed octahedron and diamonds instead (the 6-separating
//!    criterion), about one voxel per covered pixel.
//!
//! **Why it is exact**: the enlarged triangle reaches every column the triangle's 2D projection
//! touches, the depth range over a pixel bounds every voxel the plane crosses in that column,
//! and the per-voxel test is the full separating-axis test, evaluated with `precise` grid
//! positions. So the voxel set equals an f64 reference voxelizer's up to ties (voxels within
//! rounding of the separating boundary): `tests/voxelize_exact.rs`.
//!
//! # Attributes
//!
//! Occupancy is one bit per voxel (32 along x per `r32ui` word) set with `imageAtomicOr`; an
//! x-dominant column's bits share one or two words and are set with one OR per word. A
//! contribution first claims a slot in the voxel's count with a compare-and-swap loop bounded
//! by `MAX_CAS_ATTEMPTS`; the count saturates at `COUNT_LIMIT` (2²⁴ − 1) instead of wrapping,
//! and contributions dropped at either bound are counted in [`VoxelizeStats`]. Only a claimed
//! contribution adds its 8-bit quantized albedo, normal and emission to 32-bit sums, which
//! cannot overflow below the count limit, so the mean `sum / count` is exact for any number of
//! fragments (a running mean kept in 8 bits, as usually published, re-rounds at every update and
//! its 8-bit count wraps at 255). Only the contribution that takes the count from 0 sets the
//! occupancy bit.
//!
//! The dense sums are records in a buffer, one per voxel: albedo and normal side by side (six
//! words), emission in a buffer of its own (only its passes read it). Two neighbouring sums that
//! share an aligned 64-bit word are added by one 64-bit atomic (neither carries into the other
//! below the count limit): albedo with normal take three adds, an attribute alone two (an even
//! voxel pairs red with green, an odd one green with blue). Readers load the records through an
//! RGBA32UI texel view (`glsl/dense_sums.glsl`), so a dense grid with albedo and normals is
//! bounded by `maxTexelBufferElements` (refused by name beyond). Emission is stored relative to
//! the scene's brightest emitter; alpha-masked texels produce no voxel, and neither do blended
//! ones below half opacity ([`crate::scene::AlphaMode::Blend`]). One 21-bit sum per
//! 64-bit word (one add per attribute) was rejected: it caps a voxel at 8,224 contributions.
//!
//! [`VoxelOutput::DenseRunningMean`] is the published packed scheme made correct: one `r32ui`
//! word per attribute (RGB8, count in the top byte), a bounded CAS loop storing
//! round(255 · (mean · count + value) / (count + 1)), and a count that stops at
//! `RUNNING_MEAN_COUNT_LIMIT` = 255 (later contributions dropped and counted) instead of wrapping
//! into the colour: 4 bytes per attribute instead of 16.
//!
//! [`VoxelOutput::FragmentList`] appends one 16-byte record per covered voxel and triangle
//! (10-bit x, y, z; RGBA8 albedo, normal and emission, only the attributes asked for), the input
//! of the octree build ([`crate::passes::octree`]). Its counter keeps counting past the
//! capacity, so the host sees an overflow and re-runs with exactly the counted size.
//!
//! Memory: occupancy takes N³/8 bytes; each enabled attribute 12 bytes a voxel plus 4 for the
//! count (exact sums) or 4 bytes (running mean). Attributes not asked for, and emission for
//! scenes without emitters, get no memory and no work.
//!
//! # The compute and hybrid paths (`glsl/voxelize.comp`, [`crate::passes::triangle_split`])
//!
//! The same triangle setup (`setup_triangle` in `glsl/voxelize_common.glsl`) and the same
//! per-column tests and writes (`voxelize_column` in `glsl/voxelize_surface.glsl`, which the
//! fragment shader calls too), with a loop instead of the rasterizer: one invocation per triangle
//! and tile of 8 × 8 pixel columns of its projected box (`VOXELIZE_TILE`). Tiles rather than one
//! invocation per triangle because llvmpipe ends a shader's loops after 65,535 iterations in all.
//! The compute passes read vertices and indices through storage texel buffer views
//! (`glsl/voxelize_vertices.glsl`).
//!
//! The hybrid path (the default) starts with a split pass: one invocation per triangle sorts it
//! by the widest side of its projected box. Wider than the split side (default 48 columns) goes
//! to the rasterizer; wider than the shared side (default 4) is *shared*, voxelized by
//! `SHARED_LANES` = 8 consecutive invocations (`glsl/voxelize_shared.comp`), each taking every
//! eighth column; the rest is *small*, voxelized on the spot by the split pass itself. Each
//! subgroup compacts its listed triangles with a ballot prefix sum and reserves its part of each
//! list with one atomic add; the reservations are the indirect draw and dispatch commands, so
//! the counts never return to the host. Every side classifies with the same `precise` grid
//! positions, so each triangle goes exactly one way. A computed triangle is at most
//! `MAX_COMPUTED_SIDE` = 64 columns wide (below llvmpipe's loop cap), so a larger split is
//! refused with that limit named. The default sides were the fastest of a sweep on lavapipe;
//! the rasterizer costs about twice as much per column of a mid-sized triangle as the shared
//! walk, and for small triangles it is the other way round.
//!
//! Every compute walk first marks, 32 columns at a time, the columns the triangle touches (the
//! cheap depth-independent test) and runs the depth loop, texture samples and writes on the
//! marked ones only (`voxelize_columns`); a column's covered voxels are gathered as a bit mask,
//! so a fragment list is reserved once per column. The draw's material is loaded once per
//! triangle. A box index becomes row and column by one f32 multiply by the box's inverse width,
//! exact below `WALK_INDEX_LIMIT` (2²²).
//!
//! # Pipelines specialized for the grid
//!
//! The mode, the attribute flags and the output are specialization constants (`VOXELIZE_MODE`,
//! `VOXELIZE_ATTRIBUTES`, `VOXELIZE_OUTPUT`), and [`Voxelizer`] compiles each of its four
//! pipelines (rasterize, compute, split, shared) for a combination the first time a grid needs
//! it: a column runs only its grid's code instead of every output's under a lane mask.

mod pipelines;
mod readback;
mod record;
mod storage;
mod types;

pub use crate::voxels::{VoxelMode, VoxelizeStats};
pub use pipelines::Voxelizer;
pub use storage::{VoxelGrid, grid_bytes, running_mean_grid_bytes};
pub use types::{Attributes, VoxelFragment, VoxelOutput, VoxelPath, VoxelizeParams, VoxelizePush};
