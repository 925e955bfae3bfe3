//! Radiance storage and its filter (`glsl/radiance_*.comp`): per-voxel accumulators that light
//! injection fills ([`crate::passes::inject`]), each leaf's resolved radiance plus its
//! emission, filtered up the levels premultiplied by opacity like the albedo. Lookups through
//! the one sampling interface then return filtered radiance and opacity at any level.
//!
//! **Anisotropic** by default: every value is kept for the six axis directions, a parent
//! compositing its two children along each direction front to back and averaging the four pairs
//! (`glsl/opacity.glsl`), so a one-voxel wall stays opaque along its normal at every level where
//! an 8-child mean fades it to ½, ¼, … The isotropic filter (one plain mean) is an option.
//!
//! **Lit-side lobes** ([`crate::gi::RenderSettings::lit_side_lobes`]; anisotropic, unpacked, both
//! structures; on by default), the seed's voxel lobes (a direction, and a spread from its length)
//! evaluated toward the cone's origin, with a clamped ramp rather than a Gaussian: a leaf is one
//! isotropic value, so a one-voxel wall lit on one side would show that side's radiance to the room
//! behind it. Injection also sums each texel's normal weighted like its radiance (three more sums
//! per slot; signed fixed point where sums are kept per view), the resolve turns them into a lobe
//! per leaf (xyz; the dense grid's in an RGBA16F image), and the storage keeps a seventh value per
//! node and brick or lattice point, [`LOBED_FACES`]: the lobe, with the mean of the radiance's
//! channels in w, both averaged over the children like isotropic values, so the mean normal xyz / w
//! shortens where normals disagree (Toksvig's variance from the mean length). A cone sample scales
//! its colour by the lobe's share toward the cone's origin (`lobe_share` in `glsl/opacity.glsl`):
//! all of it for viewers above the lit surface's plane, none for those in or behind it, blended
//! toward all as the mean normal shortens; emitted radiance has no lobe. Opacity is left alone. One
//! more fetch per radiance sample, a seventh more brick memory.
//!
//! Measured (lavapipe): the thin-wall test leaks under 4 % of the lit room's light with lobes
//! (either structure), 22 % without (`tests/gi_leaking.rs`); the sweep's "no lit-side lobes" row
//! shows the rest (`benches/results`).
//!
//! Filtered values live where the sampling interface reads them: the octree's radiance bricks
//! (RGBA16F, the six faces side by side, the layout of [`crate::passes::bricks`]) or, for the
//! dense grid, a **lattice atlas**, every level's corner lattice in one 3D image, so both are one
//! hardware trilinear fetch per face. The brick fill finds a node's 4³ surrounding cells as the
//! geometry brick fill does and reads the child words, leaf and interior radiance through storage
//! texel buffers. Each face is a dispatch of a pipeline specialized for it (`BRICK_FACES`,
//! `BRICK_FACE`, `BRICK_FROM_LEAVES`; the mips `MIP_FACES`, `MIP_FROM_LEAVES`; the dense lattice
//! `LATTICE_FROM_LEAVES`), so its loops unroll with constant indices and the block stays in
//! registers, which llvmpipe does not do for arrays indexed at run time.
//!
//! **The grid's edge.** A lattice point on the grid's boundary filters a cell of its level that
//! reaches outside the grid. Were the outside empty, a face's mean over the cell's cross-section
//! would take in columns that no cone inside the grid can reach: where two walls on the boundary
//! meet, each face sees half a wall (a quarter at a corner), and the wide samples of a cone heading
//! into a room's edges pass through both. The static grid's boundary is the scene's bounds, so
//! there every filter of what cones trace (the directional opacity bricks, the radiance bricks, the
//! dense lattices) takes, along every axis but the one it composites along, the nearest cell
//! inside the grid for each cell outside it (`CLAMP_BLOCK_TO_GRID` in
//! `glsl/octree_neighbours.glsl`, `LATTICE_CLAMPED` in `glsl/dense_lattice_body.glsl`); along
//! that axis the outside stays empty, so a wall on the
//! boundary is not doubled where a cone crosses it (a half-open window there passes half). Measured
//! (lavapipe, 64³, a closed room of emissive walls, `tests/gi_bounces.rs`): with an empty outside
//! the cones kept 8.2 % of their transmittance at the end of the march and the first bounce read
//! 0.909 of Le ρ; with the rule 1.9 % and 0.971; taking the nearest cell along the composited axis
//! too kept 0.2 % and read 0.982, by doubling boundary walls. A dynamic objects' region lies inside
//! other space and keeps its outside empty ([`crate::passes::dense_mips::GridEdge`]).
//!
//! **Packed radiance** ([`crate::gi::RenderSettings::packed_radiance`]; octree, anisotropic):
//! the bricks hold the premultiplied colour alone in R11G11B10F (`PACKED_RADIANCE_FORMAT`, 4
//! bytes a texel instead of 8), since a face's opacity is the same along +a and −a and the
//! directional opacity bricks already hold it per axis. The packed fill premultiplies each
//! sample's colour by the opacity brick's 8-bit value, not its own float opacity, so a colour
//! vanishes wherever its opacity is 0, and a face whose filtered opacity is 0 adds no colour
//! (`glsl/cone_octree.glsl`): without that guard a colour was divided by another face's small
//! opacity.
//!
//! After a dynamic object moved, with sums kept per view, a pass per level lists the nodes whose
//! cell (widened by one cell of its level) meets the box of the leaves the update reached, and
//! the resolve, emission, mip and brick passes dispatch indirectly over those lists alone.

mod filter;
mod storage;

pub use crate::passes::radiance_push::RadiancePush;
pub use filter::RadianceFilter;
pub use storage::{
    ANISOTROPIC_FACES, Accumulators, DenseRadiance, DirectLight, LOBED_FACES, OctreeRadiance, PACKED_RADIANCE_FORMAT,
    RADIANCE_FORMAT, RadianceStorage, RadianceTarget,
};
