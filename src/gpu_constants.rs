// Numbers that Rust and GLSL must agree on. build.rs includes this file and writes each constant
// into the generated `constants.glsl`, so the two sides cannot drift.

/// Voxelization keeps every voxel whose closed cube the triangle touches (26-separating).
pub const MODE_CONSERVATIVE: u32 = 0;
/// Voxelization keeps only voxels whose inscribed octahedron the triangle touches (6-separating).
pub const MODE_THIN: u32 = 1;

/// A fragment's voxel count is incremented by a compare-and-swap loop that gives up after this
/// many failed attempts. Contention on one voxel is bounded by the number of fragments in flight
/// that cover it; a give-up is counted in the statistics, never silent.
pub const MAX_CAS_ATTEMPTS: u32 = 1024;

/// The per-voxel fragment count saturates here. Attribute sums are 32-bit words of 8-bit
/// quantized values, so `COUNT_LIMIT * 255 < 2^32` keeps every sum exact below the limit.
pub const COUNT_LIMIT: u32 = (1 << 24) - 1;

/// Along the dominant axis a triangle's plane moves by at most |dz/dx| + |dz/dy| <= 2 voxels over
/// one pixel, so a closed depth range touches at most 4 voxels; one more absorbs rounding. Larger
/// spans (impossible unless the geometry is non-finite) are clipped and counted.
pub const MAX_COLUMN_VOXELS: u32 = 5;
// The voxelizer gathers a column's covered voxels as bits of one 32-bit word, and sets those of
// a column along x in at most two occupancy words.
const _: () = assert!(MAX_COLUMN_VOXELS <= 32 && MAX_COLUMN_VOXELS <= OCCUPANCY_BITS_PER_WORD);

/// Occupancy is bit-packed along x: one 32-bit word holds 32 neighbouring voxels.
pub const OCCUPANCY_BITS_PER_WORD: u32 = 32;

/// Quantization of attribute values before they are summed (8 bits per channel).
pub const ATTRIBUTE_QUANTIZATION: u32 = 255;

/// Bits of `VoxelizeParams::attribute_flags`.
pub const ATTRIBUTE_ALBEDO: u32 = 1;
/// See `ATTRIBUTE_ALBEDO`.
pub const ATTRIBUTE_NORMAL: u32 = 2;
/// See `ATTRIBUTE_ALBEDO`.
pub const ATTRIBUTE_EMISSION: u32 = 4;

/// Where the voxelizer writes: dense images, or one record per covered voxel in a list.
pub const OUTPUT_DENSE: u32 = 0;
/// One record per covered voxel and triangle (the octree's input).
pub const OUTPUT_FRAGMENTS: u32 = 1;
/// Dense images holding each attribute as one packed RGBA8 running mean, its count in alpha.
pub const OUTPUT_DENSE_RUNNING_MEAN: u32 = 2;

/// A packed running mean counts its contributions in its 8-bit alpha; later ones are dropped
/// and counted in `count_saturated`.
pub const RUNNING_MEAN_COUNT_LIMIT: u32 = 255;

/// Invocations per workgroup of the triangle-parallel voxelizer: one triangle each (a multiple
/// of every common subgroup size).
pub const VOXELIZE_GROUP_SIZE: u32 = 64;

/// The compute voxelizer splits each triangle's pixel columns into tiles of this many columns
/// per side, one invocation per triangle and tile: lavapipe (llvmpipe) ends any shader loop
/// after 65,535 iterations in all, and 8 x 8 columns of at most MAX_COLUMN_VOXELS voxels each
/// stay two orders of magnitude below that; a real GPU balances its work better that way too.
pub const VOXELIZE_TILE: u32 = 8;

/// Invocations that share one mid-sized triangle of the hybrid split, each taking every
/// SHARED_LANES-th pixel column of its box: llvmpipe's 256-bit vectors hold 8 lanes of 32 bits,
/// so one vector walks one triangle instead of waiting on the largest of 8 (a GPU's subgroup
/// takes several triangles side by side).
pub const SHARED_LANES: u32 = 8;

/// The widest triangle, in pixel columns, the hybrid split computes (small or shared), and so
/// its largest split side. A small triangle's one invocation walks its whole box without tiles:
/// (64 + 2)² columns with at most 2 + 2 · MAX_COLUMN_VOXELS loop iterations each (marking, the
/// column's work, its depth loop and its fragment bits), 52,272 in all, below the 65,535 after
/// which llvmpipe ends a shader's loops.
pub const MAX_COMPUTED_SIDE: u32 = 64;
const _: () = assert!(
    (MAX_COMPUTED_SIDE + 2) * (MAX_COMPUTED_SIDE + 2) * (2 + 2 * MAX_COLUMN_VOXELS) < 65_535
        && VOXELIZE_GROUP_SIZE % SHARED_LANES == 0
);

/// The compute walks find a box's column i by dividing in f32 (`walk_column` in
/// glsl/voxelize_surface.glsl), exact for i below this.
const WALK_INDEX_LIMIT: u32 = 1 << 22;
const _: () = assert!(
    (MAX_COMPUTED_SIDE + 2) * (MAX_COMPUTED_SIDE + 2) < WALK_INDEX_LIMIT
        && VOXELIZE_TILE * VOXELIZE_TILE < WALK_INDEX_LIMIT
);

/// A scene vertex as the compute voxelizer reads it: position, normal and uv, 8 floats
/// (`scene::Vertex`, checked at compile time).
pub const VERTEX_FLOATS: u32 = 8;

/// Voxel-fragment positions pack x, y and z into 10 bits each.
pub const FRAGMENT_POSITION_BITS: u32 = 10;

/// Invocations per workgroup of the octree's compute passes (a multiple of every common
/// subgroup size).
pub const OCTREE_WORKGROUP_SIZE: u32 = 64;

/// Invocations of the one workgroup that turns a level's per-workgroup counts of flagged nodes
/// into tile offsets: each sums a run of `groups / 256` counts, so the largest level one
/// dispatch covers (65,535 workgroups, 4.2 million nodes) costs each invocation 256 loads, and
/// the runs' sums take 8 scan steps in shared memory.
pub const TILE_SCAN_WORKGROUP_SIZE: u32 = 256;

const _: () =
    assert!(OCTREE_WORKGROUP_SIZE % 32 == 0, "the allocate pass keeps one bit per invocation in 32-bit words");

/// Octree levels the build supports: the root plus one level per halving of a 1024^3 grid, the
/// largest fragment positions can address.
pub const OCTREE_MAX_LEVELS: u32 = FRAGMENT_POSITION_BITS + 1;

/// Set in a node's child word while the build has flagged it for subdivision.
pub const NODE_FLAG: u32 = 0x8000_0000;

/// A leaf's child word where the leaf holds a fragment (0 where it is an empty sibling): with an
/// interior node's word nonzero exactly when it has children, every node's occupancy is its
/// child word, and tracing needs no other per-node data.
pub const LEAF_OCCUPIED: u32 = 1;

/// The level whose nodes the build also lists in a dense table by cell (8^6 cells, 1 MiB of
/// scratch), for grids finer than it: the leaf write finds a fragment's leaf with one load there
/// and a walk of the levels below, instead of a walk from the root (Sponza 256³ on lavapipe:
/// the walk was a third of the leaf write).
pub const NODE_INDEX_LEVEL: u32 = 6;

/// A leaf accumulator is one 64-bit word per leaf and attribute, so that a fragment adds its
/// count and albedo with one compare-and-swap and its normal and emission with one add each
/// (lavapipe pays for every atomic: five per fragment with 32-bit fields were half the leaf
/// write). The count takes the low `LEAF_COUNT_BITS` bits of the count-and-albedo word;
/// red, green and blue sums of 8-bit quantized values take `LEAF_SUM_BITS` each above it, in
/// every accumulator.
pub const LEAF_COUNT_BITS: u32 = 10;
/// A leaf's packed count stops here. The fragments that find it full are left to the
/// crowded-leaf pass, which moves the leaf's count and albedo sums to a crowded slot
/// (`CROWDED_LEAF_WORDS`, 32-bit fields counting to `COUNT_LIMIT`) and adds theirs there. Only
/// leaves that more than 1022 triangles cross get one (Sponza has some at 128³ and coarser), so
/// the common leaf keeps one word per attribute and every mean stays exact.
pub const LEAF_COUNT_LIMIT: u32 = (1 << LEAF_COUNT_BITS) - 2;
/// The count field of a leaf moved to a crowded slot, whose index fills the bits above it.
pub const LEAF_MOVED: u32 = LEAF_COUNT_LIMIT + 1;
/// Bits of each channel sum in a leaf accumulator word.
pub const LEAF_SUM_BITS: u32 = 18;
// No field carries into its neighbour below the limit, and the fields fit one word.
const _: () = assert!((LEAF_COUNT_LIMIT as u64) * (ATTRIBUTE_QUANTIZATION as u64) < 1 << LEAF_SUM_BITS);
const _: () = assert!(LEAF_COUNT_BITS + 3 * LEAF_SUM_BITS <= 64 && LEAF_MOVED < 1 << LEAF_COUNT_BITS);
/// 64-bit words of a crowded slot: count and red, green and blue albedo sums, normal red and
/// green, normal blue, emission red and green, emission blue (two 32-bit fields a word).
pub const CROWDED_LEAF_WORDS: u32 = 6;

/// A ray crosses at most 3 * 2^k cells of level k, so the cells it can step through on all
/// levels of a 1024^3 octree number below 6 * 1024; every descent enters one of them, which
/// doubles the bound. A trace that reaches it stops and reports so.
pub const TRACE_STEP_LIMIT: u32 = 12 * 1024;

/// Direction components smaller than this are replaced by it (with their sign) before
/// inverting, so axis-parallel rays never produce inf or 0 * inf = NaN in the slab tests.
pub const TRACE_MIN_DIRECTION: f32 = 1e-12;

/// Bricks per row and per column of the brick pool image; layers of W x W bricks stack along z.
/// 128 bricks of 3 texels keep rows at 384 texels, and 1365 layers (the 4096-texel limit of 3D
/// images) hold 22M bricks.
pub const BRICK_POOL_WIDTH: u32 = 128;

/// Samples per brick edge: a node's corners, edge and face midpoints and centre.
pub const BRICK_SIZE: u32 = 3;

/// Bits of `OctreePush::brick_flags`: the pool has an emission / a normal / an albedo image to
/// fill.
pub const BRICK_EMISSION: u32 = 1;
/// See `BRICK_EMISSION`.
pub const BRICK_NORMAL: u32 = 2;
/// See `BRICK_EMISSION`.
pub const BRICK_ALBEDO: u32 = 4;

/// Directions of directional opacity and anisotropic radiance: +x, -x, +y, -y, +z, -z (what a
/// ray travelling that way sees of a cell). Opacity alone is the same along +a and -a (see
/// glsl/opacity.glsl), so the octree and the dense grid keep one per axis (OPACITY_AXES);
/// radiance keeps six.
pub const OPACITY_FACES: u32 = 6;

/// Faces of a lattice or pyramid that holds opacity alone: one per axis, x, y, z (a face count
/// the dense structures and their lookups read as "per axis").
pub const OPACITY_AXES: u32 = 3;

/// Material alpha modes as the shaders see them.
pub const ALPHA_OPAQUE: u32 = 0;
/// See `ALPHA_OPAQUE`.
pub const ALPHA_MASK: u32 = 1;

/// Punctual light kinds as the shaders see them (`GpuLight::kind`).
pub const LIGHT_POINT: u32 = 0;
/// See `LIGHT_POINT`.
pub const LIGHT_SPOT: u32 = 1;
/// See `LIGHT_POINT`.
pub const LIGHT_DIRECTIONAL: u32 = 2;

/// The most lights one frame shades and injects: each takes up to six shadow and light-view
/// layers, and 96 layers of 1024^2 maps already hold 0.75 GiB.
pub const MAX_LIGHTS: u32 = 16;

/// Views a light takes at most (a point light's cube faces, or a wide spot's).
pub const MAX_VIEWS_PER_LIGHT: u32 = 6;

/// The light-view table's entries: the shaders read it as a uniform buffer of this many views,
/// so that a view indexed by a push constant is one load for all invocations, not one per
/// invocation as llvmpipe loads a storage buffer.
pub const MAX_LIGHT_VIEWS: u32 = MAX_LIGHTS * MAX_VIEWS_PER_LIGHT;

/// Bytes of one `GpuLightView` (src/gi/lighting.rs asserts its size), so that the device check
/// can ask for the table's uniform range.
pub const LIGHT_VIEW_BYTES: u32 = 176;

/// The uniform range the light-view table needs: 16,896 bytes, above Vulkan's guaranteed
/// 16,384 (desktop and mobile devices offer 64 KiB or more); the device check asks for it.
pub const LIGHT_VIEW_TABLE_BYTES: u32 = MAX_LIGHT_VIEWS * LIGHT_VIEW_BYTES;

/// What the composite writes into the frame's output images (`FrameConstants::output`).
pub const FRAME_OUTPUT_FINAL: u32 = 0;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_AO: u32 = 1;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_DIRECT: u32 = 2;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_INDIRECT: u32 = 3;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_SPECULAR: u32 = 4;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_ALBEDO: u32 = 5;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_NORMAL: u32 = 6;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_DEPTH: u32 = 7;
/// See `FRAME_OUTPUT_FINAL`.
pub const FRAME_OUTPUT_VOXELS: u32 = 8;

/// The voxel view's cap on cells per ray: a ray crosses at most 3n cells of an n^3 grid, and
/// 4096 is the largest grid side a 3D image holds on the devices voxgi targets (lavapipe's
/// maxImageDimension3D); the walk ends sooner where the ray leaves the grid.
pub const VOXEL_VIEW_MAX_STEPS: u32 = 3 * 4096;
/// The voxel view shows the first cell at least this opaque along the ray: coarse cells over
/// thin surfaces are partly covered. 3/8 lies halfway between the value at the centre of a voxel
/// of a one-voxel wall (1/2) and at the centre of the empty voxel beside it (1/4, from the corner
/// samples it shares with the wall), so the view shows the wall's cells, not a shell around them.
pub const VOXEL_VIEW_MIN_OPACITY: f32 = 0.375;

/// Bits of `FrameConstants::terms`: the final image's terms that are on.
pub const FRAME_TERM_AO: u32 = 1;
/// See `FRAME_TERM_AO`.
pub const FRAME_TERM_INDIRECT: u32 = 2;
/// See `FRAME_TERM_AO`.
pub const FRAME_TERM_SPECULAR: u32 = 4;

/// Edge of the square workgroups of the per-pixel and per-texel passes (64 invocations, a
/// multiple of every common subgroup size).
pub const PIXEL_GROUP_EDGE: u32 = 8;

/// The most cones one diffuse gather may use: the cone layouts are a fixed-size array.
pub const MAX_CONES: u32 = 64;

/// Interleaved cones: each pixel of an `INTERLEAVE_EDGE` x `INTERLEAVE_EDGE` tile traces its own
/// stratified copy of the diffuse layout, and the diffuse filter's window (one pixel wider than
/// the tile, its end rows and columns at half weight) weights every copy equally. 16 copies of
/// 6 cones act like 96 directions; a wider tile needs a wider window, which blurs more.
pub const INTERLEAVE_EDGE: u32 = 4;
/// The layouts of a tile (see `INTERLEAVE_EDGE`).
pub const INTERLEAVED_LAYOUTS: u32 = INTERLEAVE_EDGE * INTERLEAVE_EDGE;

/// A leaf gathers a bounce of light only where the mean of its fragments' unit normals is at
/// least this long: a leaf whose fragments face opposite ways (a wall thinner than a voxel, lit
/// from both sides) has no hemisphere of its own, and keeps its direct light alone. Two faces at
/// a right angle (an edge's leaf) give 0.71; opposite ones 0.
pub const BOUNCE_MIN_NORMAL_LENGTH: f32 = 0.25;
/// The leaves of one tile (2 × 2 × 2 siblings) share one bounce gather where their normals lie
/// within this cosine (18°) of the group's first: a flat wall's leaves face the same way and
/// share it, the leaves of an edge (45° apart) and the two sides of a thin wall do not, and on a
/// sphere eight voxels across the normal turns about 14° over a tile.
pub const BOUNCE_SHARED_NORMAL_COS: f32 = 0.95;

/// The temporal filter takes a history pixel only where its surface lies within this many leaf
/// voxels of the pixel's tangent plane: reprojection onto the same plane is exact whatever the
/// camera did, so the tolerance only has to absorb a curved surface's bulge across a pixel; a
/// surface that moved half a voxel along its normal (a dynamic object) starts its history anew.
pub const TEMPORAL_PLANE_TOLERANCE: f32 = 0.5;
/// The temporal filter trusts a history found with at least this much of its bilinear weight:
/// below it the point lies at the edge of what the history saw, where one corner's value would
/// be smeared over the pixel.
pub const TEMPORAL_MIN_WEIGHT: f32 = 0.25;
/// `TemporalPush::flags`: the history holds a frame (0 for the first frame after an
/// allocation, a resize or `FrameTargets::reset_history`).
pub const TEMPORAL_HISTORY: u32 = 1;
/// `TemporalPush::flags`: the camera is where the history's was, so each pixel takes its own
/// history without resampling.
pub const TEMPORAL_STILL: u32 = 2;

/// The diffuse filter gives a neighbour no weight once it lies this many leaf voxels off the
/// pixel's tangent plane (linearly less up to there): the gathered light varies on the scale of
/// voxels, so points closer than one to the plane share it, and a surface a voxel in front of
/// another (a silhouette) does not.
pub const FILTER_PLANE_TOLERANCE: f32 = 1.0;
/// The diffuse filter weights a neighbour by the cosine between its normal and the pixel's to
/// this power: 0.76 at 15°, 0.32 at 30°, nothing across a right-angled crease.
pub const FILTER_NORMAL_POWER: f32 = 8.0;

/// A cone advances at least this far per step, in leaf voxels (half the finest lattice
/// spacing), so that no aperture or step setting can make it stall.
pub const MIN_CONE_STEP_VOXELS: f32 = 0.5;

/// No cone travels farther than the volume's diagonal (1024 * sqrt(3) < 1774 voxels on the
/// largest grid), and each step advances at least MIN_CONE_STEP_VOXELS, so 3548 steps end any
/// march; the cap makes that bound explicit.
pub const MAX_CONE_STEPS: u32 = 4096;

/// Cone half-angles (radians) are clamped to at most 85 degrees, so that a hemisphere-wide cone
/// (a single diffuse cone, or roughness 1) keeps a finite diameter (tan 85° ≈ 11.4), and to at
/// least 0.5 degrees, the narrowest specular cone (roughness 0).
pub const MAX_CONE_HALF_ANGLE: f32 = 85.0 * std::f32::consts::PI / 180.0;
/// See `MAX_CONE_HALF_ANGLE`.
pub const MIN_CONE_HALF_ANGLE: f32 = 0.5 * std::f32::consts::PI / 180.0;

/// A specular lobe whose half-angle (radians) lies between these blends from its own cone to the
/// diffuse cones' mean incoming radiance, cut to the part of the lobe above the surface; from the
/// second on it traces no cone. A single cone as wide as the diffuse layout's ring (35°) samples
/// as coarsely as those cones do, and wider ones see the sky through coarse cells: Sponza under
/// a uniform sky alone measured specular relative MAE 8.5, +823 %, with one cone for every lobe,
/// and 0.82, −70 % with the blend (the diffuse cones' own error there is −59 %).
pub const WIDE_LOBE_START: f32 = 30.0 * std::f32::consts::PI / 180.0;
/// See `WIDE_LOBE_START`.
pub const WIDE_LOBE_FULL: f32 = 50.0 * std::f32::consts::PI / 180.0;

/// `FrameConstants::cone_flags` bit: the diffuse pass's cones clip their kernels (see
/// `RenderSettings::clip_kernels`).
pub const FRAME_CONE_CLIP_KERNELS: u32 = 1;
/// `FrameConstants::cone_flags` bit: each pixel traces the layout copy of its place in the
/// interleave tile (see `RenderSettings::interleaved_cones`).
pub const FRAME_CONE_INTERLEAVED: u32 = 2;
/// `FrameConstants::cone_flags` bit: AO weights each occluder by its distance (see
/// `RenderSettings::ao_falloff`).
pub const FRAME_CONE_AO_FALLOFF: u32 = 4;

/// How far a cone sample's lattice filter reaches from its centre along each axis, in cells of
/// the sampled level: it blends lattice corners half a cell apart trilinearly, and each corner's
/// value is the mean of a one-cell box around it, so 1/2 + 1/2.
pub const CONE_KERNEL_REACH: f32 = 1.0;

/// How far beyond a surface its voxels reach, in leaf voxels: a conservative voxel touching the
/// surface may lie wholly on its far side, one voxel deep.
pub const CONE_SURFACE_THICKNESS: f32 = 1.0;

/// The finest mip a cone sample takes: level leaf − 1, whose bricks interpolate between voxel
/// corners (the octree keeps no bricks for its leaves).
pub const CONE_FINEST_MIP: f32 = 1.0;

/// A cone whose accumulated opacity reaches this sees nothing behind it.
pub const CONE_OPACITY_STOP: f32 = 0.995;

/// A soft-shadow cone starts this many leaf voxels towards its light (beyond the diffuse cones'
/// offset along the normal): from a point beside a crease its first kernels would otherwise
/// take in the other wall, a dark line along every crease of a room. Occluders nearer the
/// receiver than that go unseen (a lamp 1.3 voxels under its ceiling casts no shadow there).
pub const SHADOW_CONE_LIGHT_OFFSET: f32 = 2.0;

/// A soft-shadow cone's step, as a fraction of its sample's filter width (the diffuse cones
/// take `RenderSettings::step`, 0.5): an occluder's coverage is its largest sample, which
/// coarser steps would miss.
pub const SHADOW_CONE_STEP: f32 = 0.25;

/// A soft-shadow cone samples the mip of a cone this much wider than the light's: a sample's
/// trilinear filter has a tent profile across an edge, whose slope at its centre, 1/w for a
/// half-width w, matches that of a disk's covered fraction, 2/(πr), at w = πr/2. With the
/// light's own width the penumbrae came out about half as wide as the reference's.
pub const SHADOW_CONE_WIDENING: f32 = std::f32::consts::FRAC_PI_2;

/// A soft-shadow cone's samples at or below this opacity separate one occluder from the next
/// (see `glsl/direct_light_body.glsl`).
pub const SHADOW_CONE_GAP_OPACITY: f32 = 0.01;

/// Texels of a light-view map that see a surface more edge-on than this cosine count as if at
/// this angle when their radiance is averaged by area: an exactly edge-on texel would stand for
/// an unbounded area.
pub const INJECTION_MIN_COSINE: f32 = 0.05;

/// The largest fixed-point contribution one texel makes to an injection sum kept per light view
/// (the host scales each light's bounds on radiance × weight and on weight to it): sums of
/// every texel of a 32768² map, 2^30 of them, stay below 2^62, and a contribution at its bound
/// keeps 32 bits.
pub const FIXED_SUM_TEXEL_LIMIT: f32 = 4_294_967_296.0;

/// `RadiancePush::flags` of an injection pass that takes its texels' contributions back out of
/// fixed-point sums kept per light view.
pub const INJECT_TAKE_BACK: u32 = 1;
/// `RadiancePush::flags` of an injection pass that grows the box of changed leaves by the
/// leaves its texels reach.
pub const INJECT_MARK_CHANGED: u32 = 2;
/// `RadiancePush::flags` of a radiance pass (leaves, resolve, emission, mip, bricks) that
/// updates only the nodes whose values can depend on a leaf in the box of changed leaves, the
/// others keeping what the last update gave them.
pub const RADIANCE_CHANGED_ONLY: u32 = 4;
/// `RadiancePush::flags` of an injection, leaves or resolve pass into storage that keeps lit-side
/// lobes (`RenderSettings::lit_side_lobes`): injection adds each texel's normal to the lobe
/// sums, the leaves pass clears the leaves' lobes and the resolve adds to them.
pub const RADIANCE_LIT_SIDE_LOBES: u32 = 8;

/// Values per node and brick of anisotropic radiance with lit-side lobes: the six faces and,
/// as face [`LOBE_FACE`], the lobe (xyz the lit surface's normal weighted like its radiance, w
/// the radiance's channel mean, both averaged over the cell).
pub const LOBED_FACES: u32 = OPACITY_FACES + 1;
/// The face of lobed radiance that holds the lobe.
pub const LOBE_FACE: u32 = OPACITY_FACES;

/// A lobe's share of radiance toward a viewer rises from 0 for a viewer in the lit surface's
/// plane to 1 for one this far above it (the cosine between the mean normal and the way back to
/// the viewer; 0.1: 5.7°): a ramp rather than a step, so that a cone turning across a surface's
/// plane does not jump from none of its light to all of it. A viewer in or behind the plane sees
/// none, which keeps a one-voxel wall's lit side out of the room its voxel reaches into. Measured
/// over 0.05, 0.1, 0.2 and 0.5 (cones starting 2 voxels off the surface): wider ramps darken the Cornell box (indirect light 19, 19.5, 21
/// and 25 % dark) and Sponza (15, 16, 19 and 28 %); the first three leak 4.1, 3.7 and 3.1 % in
/// the thin-wall test.
pub const LOBE_RAMP_COSINE: f32 = 0.1;

/// Word of the changed-leaves buffer (`Accumulators::changed`) where the per-level dispatches
/// of the nodes to update begin (x, y, z and a count per level), after the box of changed
/// leaves (six words) and two words of padding.
pub const CHANGED_LEVEL_ARGS_WORD: u32 = 8;
/// Word of the changed-leaves buffer where the lists of nodes to update begin, each level's
/// from its first node's index.
pub const CHANGED_NODES_WORD: u32 = CHANGED_LEVEL_ARGS_WORD + 4 * OCTREE_MAX_LEVELS;

/// Shadow lookups move the receiver this many shadow-map texels along its normal (the normal
/// offset bias): enough to clear the map's own quantization and 2x2 filtering on a surface
/// seen at up to about 70 degrees from the light, small enough not to detach contact shadows.
pub const SHADOW_NORMAL_OFFSET_TEXELS: f32 = 1.5;
/// The auto-exposure histogram (`passes::exposure`) counts pixels in this many bins of log2
/// luminance, `EXPOSURE_BIN_STOPS` wide from `EXPOSURE_LOG2_MIN` up: a quarter stop each, over
/// 64 stops (2e-10 to 4e9), so that light a million times dimmer or brighter than the Cornell
/// box's (whose lit half is near 2^-1) is measured, not clipped at an end.
pub const EXPOSURE_BINS: u32 = 256;
/// See `EXPOSURE_BINS`.
pub const EXPOSURE_BIN_STOPS: f32 = 0.25;
/// See `EXPOSURE_BINS`; darker pixels (black included) count in the first bin, brighter ones
/// in the last.
pub const EXPOSURE_LOG2_MIN: f32 = -32.0;
/// One histogram workgroup covers a tile of this many pixels per side, 8 x 8 per invocation of
/// its 16 x 16: the key pass then sums at most (16,384 / 128)^2 = 16,384 tiles per bin, under
/// lavapipe's 65,535 iterations per shader loop at the largest image side.
pub const EXPOSURE_TILE_EDGE: u32 = 128;
/// See `EXPOSURE_TILE_EDGE`.
pub const EXPOSURE_GROUP_EDGE: u32 = 16;
// Each invocation takes the same number of a tile's pixels.
const _: () = assert!(EXPOSURE_TILE_EDGE % EXPOSURE_GROUP_EDGE == 0);
/// Auto exposure exposes the pixels between these fractions of the luminance order (the
/// brighter half, less the brightest 5 %: lamps, emitters, sunlit highlights) to
/// `EXPOSURE_KEY`: what a picture is about is usually what its light falls on, and a scene
/// mostly in shadow (a point light in a large room) is not exposed for its shadows, which
/// would burn out what the light reaches.
pub const EXPOSURE_LOW_FRACTION: f32 = 0.5;
/// See `EXPOSURE_LOW_FRACTION`.
pub const EXPOSURE_HIGH_FRACTION: f32 = 0.95;
/// The linear value auto exposure brings the geometric mean of the pixels it weighs to: shown
/// at about 0.7 after the ACES fit and sRGB, so that the lit half of a picture sits a little
/// above middle grey and its shadows below (0.18 put sunlit white at 0.56, a dull picture).
pub const EXPOSURE_KEY: f32 = 0.3;

/// The GLSL text of every constant above, as `#define`s.
pub fn glsl_header() -> String {
    let constants: &[(&str, u32)] = &[
        ("MODE_CONSERVATIVE", MODE_CONSERVATIVE),
        ("MODE_THIN", MODE_THIN),
        ("MAX_CAS_ATTEMPTS", MAX_CAS_ATTEMPTS),
        ("COUNT_LIMIT", COUNT_LIMIT),
        ("MAX_COLUMN_VOXELS", MAX_COLUMN_VOXELS),
        ("OCCUPANCY_BITS_PER_WORD", OCCUPANCY_BITS_PER_WORD),
        ("ATTRIBUTE_QUANTIZATION", ATTRIBUTE_QUANTIZATION),
        ("ATTRIBUTE_ALBEDO", ATTRIBUTE_ALBEDO),
        ("ATTRIBUTE_NORMAL", ATTRIBUTE_NORMAL),
        ("ATTRIBUTE_EMISSION", ATTRIBUTE_EMISSION),
        ("OUTPUT_DENSE", OUTPUT_DENSE),
        ("OUTPUT_FRAGMENTS", OUTPUT_FRAGMENTS),
        ("OUTPUT_DENSE_RUNNING_MEAN", OUTPUT_DENSE_RUNNING_MEAN),
        ("RUNNING_MEAN_COUNT_LIMIT", RUNNING_MEAN_COUNT_LIMIT),
        ("FRAGMENT_POSITION_BITS", FRAGMENT_POSITION_BITS),
        ("VERTEX_FLOATS", VERTEX_FLOATS),
        ("VOXELIZE_TILE", VOXELIZE_TILE),
        ("SHARED_LANES", SHARED_LANES),
        ("OCTREE_WORKGROUP_SIZE", OCTREE_WORKGROUP_SIZE),
        ("OCTREE_MAX_LEVELS", OCTREE_MAX_LEVELS),
        ("NODE_FLAG", NODE_FLAG),
        ("LEAF_OCCUPIED", LEAF_OCCUPIED),
        ("LEAF_COUNT_BITS", LEAF_COUNT_BITS),
        ("LEAF_COUNT_LIMIT", LEAF_COUNT_LIMIT),
        ("LEAF_SUM_BITS", LEAF_SUM_BITS),
        ("LEAF_MOVED", LEAF_MOVED),
        ("CROWDED_LEAF_WORDS", CROWDED_LEAF_WORDS),
        ("NODE_INDEX_LEVEL", NODE_INDEX_LEVEL),
        ("TRACE_STEP_LIMIT", TRACE_STEP_LIMIT),
        ("BRICK_POOL_WIDTH", BRICK_POOL_WIDTH),
        ("BRICK_SIZE", BRICK_SIZE),
        ("BRICK_EMISSION", BRICK_EMISSION),
        ("BRICK_NORMAL", BRICK_NORMAL),
        ("BRICK_ALBEDO", BRICK_ALBEDO),
        ("ALPHA_OPAQUE", ALPHA_OPAQUE),
        ("ALPHA_MASK", ALPHA_MASK),
        ("LIGHT_POINT", LIGHT_POINT),
        ("LIGHT_SPOT", LIGHT_SPOT),
        ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
        ("MAX_LIGHTS", MAX_LIGHTS),
        ("MAX_LIGHT_VIEWS", MAX_LIGHT_VIEWS),
        ("INJECT_TAKE_BACK", INJECT_TAKE_BACK),
        ("INJECT_MARK_CHANGED", INJECT_MARK_CHANGED),
        ("RADIANCE_CHANGED_ONLY", RADIANCE_CHANGED_ONLY),
        ("RADIANCE_LIT_SIDE_LOBES", RADIANCE_LIT_SIDE_LOBES),
        ("CHANGED_LEVEL_ARGS_WORD", CHANGED_LEVEL_ARGS_WORD),
        ("CHANGED_NODES_WORD", CHANGED_NODES_WORD),
        ("FRAME_OUTPUT_FINAL", FRAME_OUTPUT_FINAL),
        ("FRAME_OUTPUT_AO", FRAME_OUTPUT_AO),
        ("FRAME_OUTPUT_DIRECT", FRAME_OUTPUT_DIRECT),
        ("FRAME_OUTPUT_INDIRECT", FRAME_OUTPUT_INDIRECT),
        ("FRAME_OUTPUT_SPECULAR", FRAME_OUTPUT_SPECULAR),
        ("FRAME_OUTPUT_ALBEDO", FRAME_OUTPUT_ALBEDO),
        ("FRAME_OUTPUT_NORMAL", FRAME_OUTPUT_NORMAL),
        ("FRAME_OUTPUT_DEPTH", FRAME_OUTPUT_DEPTH),
        ("FRAME_OUTPUT_VOXELS", FRAME_OUTPUT_VOXELS),
        ("VOXEL_VIEW_MAX_STEPS", VOXEL_VIEW_MAX_STEPS),
        ("FRAME_TERM_AO", FRAME_TERM_AO),
        ("FRAME_TERM_INDIRECT", FRAME_TERM_INDIRECT),
        ("FRAME_TERM_SPECULAR", FRAME_TERM_SPECULAR),
        ("MAX_CONES", MAX_CONES),
        ("FRAME_CONE_CLIP_KERNELS", FRAME_CONE_CLIP_KERNELS),
        ("FRAME_CONE_INTERLEAVED", FRAME_CONE_INTERLEAVED),
        ("FRAME_CONE_AO_FALLOFF", FRAME_CONE_AO_FALLOFF),
        ("INTERLEAVE_EDGE", INTERLEAVE_EDGE),
        ("MAX_CONE_STEPS", MAX_CONE_STEPS),
        ("OPACITY_FACES", OPACITY_FACES),
        ("OPACITY_AXES", OPACITY_AXES),
        ("LOBED_FACES", LOBED_FACES),
        ("LOBE_FACE", LOBE_FACE),
        ("TEMPORAL_HISTORY", TEMPORAL_HISTORY),
        ("TEMPORAL_STILL", TEMPORAL_STILL),
        ("EXPOSURE_BINS", EXPOSURE_BINS),
        ("EXPOSURE_TILE_EDGE", EXPOSURE_TILE_EDGE),
        ("EXPOSURE_GROUP_EDGE", EXPOSURE_GROUP_EDGE),
    ];
    let floats: &[(&str, f32)] = &[
        ("TRACE_MIN_DIRECTION", TRACE_MIN_DIRECTION),
        ("MIN_CONE_STEP_VOXELS", MIN_CONE_STEP_VOXELS),
        ("CONE_OPACITY_STOP", CONE_OPACITY_STOP),
        ("SHADOW_CONE_LIGHT_OFFSET", SHADOW_CONE_LIGHT_OFFSET),
        ("SHADOW_CONE_STEP", SHADOW_CONE_STEP),
        ("SHADOW_CONE_WIDENING", SHADOW_CONE_WIDENING),
        ("SHADOW_CONE_GAP_OPACITY", SHADOW_CONE_GAP_OPACITY),
        ("CONE_FINEST_MIP", CONE_FINEST_MIP),
        ("CONE_KERNEL_REACH", CONE_KERNEL_REACH),
        ("CONE_SURFACE_THICKNESS", CONE_SURFACE_THICKNESS),
        ("FILTER_PLANE_TOLERANCE", FILTER_PLANE_TOLERANCE),
        ("TEMPORAL_PLANE_TOLERANCE", TEMPORAL_PLANE_TOLERANCE),
        ("TEMPORAL_MIN_WEIGHT", TEMPORAL_MIN_WEIGHT),
        ("FILTER_NORMAL_POWER", FILTER_NORMAL_POWER),
        ("VOXEL_VIEW_MIN_OPACITY", VOXEL_VIEW_MIN_OPACITY),
        ("MAX_CONE_HALF_ANGLE", MAX_CONE_HALF_ANGLE),
        ("MIN_CONE_HALF_ANGLE", MIN_CONE_HALF_ANGLE),
        ("WIDE_LOBE_START", WIDE_LOBE_START),
        ("WIDE_LOBE_FULL", WIDE_LOBE_FULL),
        ("INJECTION_MIN_COSINE", INJECTION_MIN_COSINE),
        ("SHADOW_NORMAL_OFFSET_TEXELS", SHADOW_NORMAL_OFFSET_TEXELS),
        ("FIXED_SUM_TEXEL_LIMIT", FIXED_SUM_TEXEL_LIMIT),
        ("LOBE_RAMP_COSINE", LOBE_RAMP_COSINE),
        ("BOUNCE_MIN_NORMAL_LENGTH", BOUNCE_MIN_NORMAL_LENGTH),
        ("BOUNCE_SHARED_NORMAL_COS", BOUNCE_SHARED_NORMAL_COS),
        ("EXPOSURE_BIN_STOPS", EXPOSURE_BIN_STOPS),
        ("EXPOSURE_LOG2_MIN", EXPOSURE_LOG2_MIN),
        ("EXPOSURE_LOW_FRACTION", EXPOSURE_LOW_FRACTION),
        ("EXPOSURE_HIGH_FRACTION", EXPOSURE_HIGH_FRACTION),
        ("EXPOSURE_KEY", EXPOSURE_KEY),
    ];
    let mut text = String::from("// Generated from src/gpu_constants.rs by build.rs.\n");
    for (name, value) in constants {
        text.push_str(&format!("#define VOXGI_{name} {value}u\n"));
    }
    // Layout qualifiers need a plain integer literal: an unsigned one makes glslang emit
    // LocalSizeId, which needs maintenance4.
    text.push_str(&format!("#define VOXGI_OCTREE_LOCAL_SIZE {OCTREE_WORKGROUP_SIZE}\n"));
    text.push_str(&format!("#define VOXGI_PIXEL_GROUP_EDGE {PIXEL_GROUP_EDGE}\n"));
    text.push_str(&format!("#define VOXGI_TILE_SCAN_LOCAL_SIZE {TILE_SCAN_WORKGROUP_SIZE}\n"));
    text.push_str(&format!("#define VOXGI_VOXELIZE_GROUP_SIZE {VOXELIZE_GROUP_SIZE}\n"));
    text.push_str(&format!("#define VOXGI_EXPOSURE_GROUP_LOCAL_SIZE {EXPOSURE_GROUP_EDGE}\n"));
    text.push_str(&format!("#define VOXGI_EXPOSURE_KEY_LOCAL_SIZE {EXPOSURE_BINS}\n"));
    for (name, value) in floats {
        // {:e} keeps every digit of the f32 and always reads back as a float literal.
        text.push_str(&format!("#define VOXGI_{name} {value:e}\n"));
    }
    text
}
