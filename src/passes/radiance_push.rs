//! The push block that light injection, the radiance filter and the dense grid's lattice passes
//! share: one layout for every pass that reads or writes radiance, in a module of its own so the
//! lattice primitives ([`crate::passes::dense_mips`]) and the radiance storage
//! ([`crate::passes::radiance`]) need not import each other.

/// Push constants of the injection and radiance passes; twin of `RadiancePush` in
/// glsl/radiance_types.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RadiancePush {
    /// World position of the grid's minimum corner; w: voxel size.
    pub grid_origin: [f32; 4],
    /// The light view injected.
    pub view: u32,
    /// Its light.
    pub light: u32,
    /// Texels along each side of the light-view injection maps.
    pub map_size: u32,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// The level a filter pass works on.
    pub level: u32,
    /// Stored emission is relative to this.
    pub emission_scale: f32,
    /// Directions per filtered value: 6 (anisotropic) or 1 (isotropic).
    pub faces: u32,
    /// The direction a dense filter pass works on.
    pub face: u32,
    /// 1 when the dense grid's emission is a packed running mean (`VoxelOutput::DenseRunningMean`).
    pub running_mean: u32,
    /// Radiance is stored multiplied by this (see [`crate::gi::radiance_scale`]), so that the
    /// brightest light lands near 1 in the half-float storage whatever its units.
    pub radiance_scale: f32,
    /// Device address of the octree's leaf emission (0 for the dense grid; a placeholder
    /// word for scenes without emitters, whose emission pass is not recorded).
    pub leaf_emitted: u64,
    /// Device address of the octree's tile cells (0 for the dense grid; see `node_cell` in octree_nodes.glsl).
    pub node_cells: u64,
    /// Device address of the octree's leaf radiance (0 for the dense grid).
    pub leaf_radiance: u64,
    /// Device address of the octree's interior radiance (0 for the dense grid).
    pub interior_radiance: u64,
    /// The first texel an injection pass covers (the corner of the rectangle the grid's volume
    /// projects to in its light view).
    pub first_texel: [u32; 2],
    /// The accumulator set an injection pass adds to, and the first one a resolve reads.
    pub sum_set: u32,
    /// Accumulator sets a resolve adds up: one, or one per view of its light where the sums
    /// are kept per view (see [`crate::passes::radiance::Accumulators`]).
    pub sum_sets: u32,
    /// Slots per accumulator set.
    pub sum_stride: u32,
    /// `INJECT_TAKE_BACK`, `INJECT_MARK_CHANGED` (injection into fixed-point sums) and
    /// `RADIANCE_CHANGED_ONLY` (the octree's radiance passes).
    pub flags: u32,
    /// Fixed-point sums (kept per view): units per radiance × weight, and per weight.
    pub sum_scale: [f32; 2],
    /// Device address of the box of leaves changed since the last update ([`crate::passes::radiance::Accumulators::changed`];
    /// 0 without one).
    pub changed_box: u64,
}
