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
//! **Lit-side lobes** ([`crate::gi::RenderSettings::lit_side_lobes`]; octree, anisotropic, on
//! by default): leaves are isotropic values, so a one-voxel wall lit on one side would show that
//! side's radiance to the room behind it. Injection also sums each texel's normal weighted like
//! its radiance (three more sums per slot; signed fixed point where sums are kept per view), the
//! resolve turns them into a lobe per leaf, and where the level above the leaves composites its
//! faces, each leaf's colour is scaled by its share toward the face's viewer (`lit_side_share`
//! in `glsl/radiance_octree.glsl`): 1 toward the lit side, none behind it, `LOBE_SIDE_SHARE`
//! along it, blended toward 1 as the normals in the voxel disagree (a corner, a two-sided lit
//! surface) and for emitted radiance, which has no lobe. Opacity is left alone. The side share
//! is 1: any less darkens every surface seen obliquely, since a cone sees a floor at 45° half
//! through the faces along it (the Cornell box's indirect light 27 % dark at ½), so the wall's
//! voxel still shows its lit radiance to a ray that runs along the wall inside it
//! (`tests/gi_leaking.rs`).
//!
//! Filtered values live where the sampling interface reads them: the octree's radiance bricks
//! (RGBA16F, the six faces side by side, the layout of [`crate::passes::bricks`]) or, for the
//! dense grid, a **lattice atlas**, every level's corner lattice in one 3D image, so both are one
//! hardware trilinear fetch per face. The brick fill finds a node's 4³ surrounding cells as the
//! geometry brick fill does and reads the child words, leaf and interior radiance through storage
//! texel buffers. Each face is a dispatch of a pipeline specialized for it (`BRICK_FACES`,
//! `BRICK_FACE`, `BRICK_FROM_LEAVES`, `BRICK_LOBES`; the mips `MIP_FACES`, `MIP_FROM_LEAVES`,
//! `MIP_LOBES`; the dense lattice
//! `LATTICE_FROM_LEAVES`), so its loops unroll with constant indices and the block stays in
//! registers, which llvmpipe does not do for arrays indexed at run time.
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
    ANISOTROPIC_FACES, Accumulators, DenseRadiance, OctreeRadiance, PACKED_RADIANCE_FORMAT, RADIANCE_FORMAT,
    RadianceStorage, RadianceTarget,
};
