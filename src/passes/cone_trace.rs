//! Cone tracing (`glsl/cone_*.comp` with the march in `glsl/cone.glsl`): ambient occlusion and
//! indirect diffuse light from K cones over each G-buffer pixel's hemisphere, and specular light
//! from one cone along the reflected view direction, through the one sampling interface of
//! either structure.
//!
//! # The march
//!
//! Positions are in leaf voxels. A diffuse cone of half-angle θ starts `cone_offset` voxels
//! (default 1) along the normal, the specular cone `specular_offset` (2); at distance t its diameter is d = max(1, 2t·tan θ) and it samples mip
//! m = log2(d) − 1 (the level whose lattice filter, two cells wide, spans d; two levels
//! blended), clamped to the structure's levels. An anisotropic lookup takes the three faces the
//! direction travels along, weighted by the direction's squared components, and combines their
//! opacity as transmittances, ∏(1 − α_f)^w_f (an average would let a wall seen at 45° leak);
//! with lit-side lobes its colour is scaled by the lobe's share toward the cone's origin
//! ([`crate::passes::radiance`]).
//! Samples composite front to back, c += (1 − α)·α_s·c_s and α += (1 − α)·α_s, with α_s
//! corrected for the step length s relative to the sampled voxel size v:
//! α_s = 1 − (1 − α_v)^(s/v). The step is `step` × 2v, at least `MIN_CONE_STEP_VOXELS` = 0.5; the
//! march stops at opacity `CONE_OPACITY_STOP` = 0.995, at the maximum distance, one lattice
//! spacing past the volume's boundary (the lattice fades to empty there, so walls on the boundary
//! are crossed as fully as inner ones), or after `MAX_CONE_STEPS` = 4096 steps, which no setting
//! can reach otherwise. A cone that leaves the volume or reaches the maximum distance sees the
//! sky, where one is set, through the transmittance it has left: the sky map's mean over the
//! cone's solid angle ([`crate::passes::sky`], `glsl/sky.glsl`) times (1 − α). A cone that stops
//! on opacity or on the step cap sees none.
//!
//! # Clipped kernels
//!
//! A sample's filter is not the cone's cross-section: it is axis-aligned and reaches
//! `CONE_KERNEL_REACH` = 1 cell of its level from its centre along each axis (trilinear over
//! corners half a cell apart, each corner a one-cell box), and a fractional mip blends in the
//! next coarser level, whose kernel reaches twice as far. So a cone beside the surface it starts
//! from — the five outer cones of the default layout come within 6° of the horizon — filters
//! that surface's own voxels into its samples, and near the end of the AO radius a sample counts
//! occluders beyond it. Both darken AO by amounts that grow with the radius in voxels (a flat
//! floor under a 3 m radius read 0.79 at 256³). With [`crate::gi::RenderSettings::clip_kernels`]
//! (the default) a sample takes the mip min(m_d, ⌊log2 min(v_s, v_r)⌋), whole levels where the
//! bound applies so that no blended level reaches further: v_s keeps the kernel above the start
//! surface's voxels, `CONE_SURFACE_THICKNESS` = 1 voxel above its plane (h − 1 ≥ v·|n|₁, h the
//! sample's height above the surface, |n|₁ how far an axis-aligned cube reaches along the
//! normal n), and while the cone is inside the AO radius r, v_r keeps it short of r
//! (r − t ≥ v·|u|₁ along the cone's direction u); a sample whose level cannot go finer
//! (`CONE_FINEST_MIP`: v = 2) moves back until its kernel ends at r. Where even the finest
//! kernel would reach below the start surface's plane (the first voxel or two of a grazing
//! cone) the cone takes no sample: the surface would otherwise be its own occluder and light.
//! Over those steps it probes the leaf holding each step's end instead (the octree's nodes, the
//! dense grid's occupancy bits) once that point is higher above the plane than the surface's
//! voxels reach (|n|₁): an occupied leaf there is another surface, a crease's other wall, and
//! the cone stops on it, opaque, with the radiance of its finest lookup there. AO passes the
//! leaf the cone starts in: a pixel on a wall within a voxel of the floor starts every cone
//! inside the floor's voxels, and stopping them there read that band of the wall black where
//! the floor hides half its hemisphere (`tests/gi_analytic.rs`, a wall on a floor); the light
//! still stops, so that the cone takes the crease's radiance.
//! Clipped samples are finer, so their steps are shorter. An open plane's AO is then 1, and
//! occluders just beyond the radius are not counted (`tests/gi_analytic.rs`); a concave crease
//! still darkens, since the other wall is not the start surface.
//!
//! With interleaved cones (below) every diffuse march clips. With one layout for every pixel
//! ([`crate::gi::RenderSettings::interleaved_cones`] off) only a march that gathers AO alone
//! does (the host sets `FRAME_CONE_CLIP_KERNELS` then): there the finer samples beside the
//! surface resolve the nearby walls' radiance into blotches that nothing smooths (on the
//! Cornell box, clipping there raised the indirect MAE from 0.072 to 0.094 while its mean bias
//! fell from −29 % to −14 %). The specular cone keeps cone-wide kernels.
//!
//! # The diffuse layout
//!
//! Malley's method: the unit disk is split into K cells of equal area (a centre disk and rings of
//! annular sectors, or K sectors for K ≤ 4), lifted onto the hemisphere. The disk's area measure
//! is the projected solid angle, so every cell's weight is exactly 1/K and the weights integrate
//! the cosine exactly. Cone k points along its cell's cosine-weighted mean direction with the
//! half-angle of a cone of the cell's solid angle (at most `MAX_CONE_HALF_ANGLE` = 85°). K = 6:
//! one cone along the normal (half-angle 24.1°) and five at 48.9° from it (35.2°). The layout is
//! placed around the normal by a fixed, singularity-free tangent frame (Duff et al. 2017).
//!
//! - **AO** = Σ_k (1/K)(1 − α_k(r)), α_k(r) the opacity cone k gathered within the AO radius r.
//! - **Indirect diffuse** = ρ · Σ_k (1/K) L_k (that is ρ/π · E with E = π Σ_k (1/K) L_k), L_k the
//!   radiance cone k gathered over its whole march. The pass writes the mean incoming radiance
//!   Σ_k (1/K) L_k; the diffuse filter averages it and the composite multiplies by ρ, so the
//!   filter smooths light, not texture.
//! - **Specular**: one cone along the reflected view direction with half-angle α · 90°,
//!   α = roughness² (the GGX width), clamped to [0.5°, 85°], weighted by Schlick's Fresnel with
//!   F0 = mix(0.04, base colour, metallic). A lobe wider than `WIDE_LOBE_START` = 30° blends, up
//!   to `WIDE_LOBE_FULL` = 50°, to the diffuse cones' mean incoming radiance times the share of
//!   the lobe's solid angle above the surface (two spherical caps' overlap): one cone that wide
//!   samples coarse cells along a single axis and lets the sky through them, where the lobe's
//!   directions meet walls.
//!
//! # Interleaved cones
//!
//! A cone's response to a small bright surface is the sample kernel's profile, peaked on its
//! axis and near zero at its rim, so with one layout for every pixel a lamp is imaged as K
//! bright blobs on the surfaces that see it, and the light between the cones' axes is missed.
//! With [`crate::gi::RenderSettings::interleaved_cones`] (the default) each pixel of an
//! `INTERLEAVE_EDGE`² = 4 × 4 tile traces its own copy of the layout ([`interleaved_axes`]):
//! cone k's axis moves to a stratified point of its own cell (R2 points, offset per cone), over
//! the cell's angle and the middle `INTERLEAVE_RADIAL_SPREAD` = half of its area along the
//! radius, keeping the cone's weight and half-angle, so each copy still integrates the cosine
//! exactly. [`crate::passes::diffuse_filter`] then averages the 16 copies back together with
//! depth and normal weights: 6 cones act like 96 directions. The frame stays deterministic (no
//! noise from frame to frame, no temporal filter); what a pixel's rejected neighbours leave of
//! the tile's pattern shows at silhouettes and creases.
//!
//! # Pipelines per traced layout
//!
//! The structure's faces (1, 3 for opacity alone, 6, 7 with lit-side lobes), whether it holds opacity alone, the dynamic
//! lattice's faces and opacity-only flag, and whether the diffuse pass gathers radiance are
//! specialization constants (`glsl/cone_push.glsl`); [`ConeTracePass`] compiles a pipeline for
//! each layout the first time it traces one, so a sample pays only for its layout's fetches.

use std::f64::consts::PI;
use std::sync::Arc;

use ash::vk;
use glam::DVec3;

use crate::error::{Error, Result};
use crate::gpu_constants::{INTERLEAVED_LAYOUTS, MAX_CONE_HALF_ANGLE, MAX_CONES, PIXEL_GROUP_EDGE};
use crate::grid::Region;
use crate::passes::gbuffer::GBuffer;
use crate::passes::octree::Octree;
use crate::passes::sky::SkyTexture;
use crate::scene::Sky;
use crate::shaders;
use crate::vk::pipeline::{
    Bound, Descriptor, Groups, LazyPipelines, PassObjects, bind, compute_bindings, dispatch,
    specialized_compute_pipeline,
};
use crate::vk::{Access, Buffer, Gpu, Image, PassList, Use};

/// One diffuse cone of the layout, in the normal's frame (z along the normal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeSpec {
    /// Unit axis: the cosine-weighted mean direction of the cone's region.
    pub direction: DVec3,
    /// The region's projected solid angle / pi (the cone's weight in the cosine integral).
    pub weight: f64,
    /// The region's solid angle, steradians.
    pub solid_angle: f64,
    /// The half-angle of a cone of that solid angle, before clamping, radians.
    pub half_angle: f64,
    /// The region: a cell of the unit disk that Malley's method lifts onto the hemisphere.
    pub cell: DiskCell,
}

/// One region of the unit disk: radii `r0..r1`, angles `phi0..phi1` (radians, from the tangent
/// frame's x axis towards its y axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskCell {
    /// Inner radius.
    pub r0: f64,
    /// Outer radius.
    pub r1: f64,
    /// First angle.
    pub phi0: f64,
    /// Last angle.
    pub phi1: f64,
}

impl DiskCell {
    /// The cell lifted onto the hemisphere (Malley's method: the disk's area measure is the
    /// hemisphere's projected solid angle).
    fn cone(self) -> ConeSpec {
        let DiskCell { r0, r1, phi0, phi1 } = self;
        let span = phi1 - phi0;
        let cubes = (r1.powi(3) - r0.powi(3)) / 3.0;
        let lift = |r: f64| (1.0 - r * r).max(0.0);
        let mean = DVec3::new(
            cubes * (phi1.sin() - phi0.sin()),
            cubes * (phi0.cos() - phi1.cos()),
            span * (lift(r0).powf(1.5) - lift(r1).powf(1.5)) / 3.0,
        );
        let solid_angle = span * (lift(r0).sqrt() - lift(r1).sqrt());
        ConeSpec {
            direction: mean.normalize(),
            weight: (r1 * r1 - r0 * r0) * span / (2.0 * PI),
            solid_angle,
            half_angle: (1.0 - solid_angle / (2.0 * PI)).clamp(-1.0, 1.0).acos(),
            cell: self,
        }
    }

    /// The point of the cell at fractions (`radial`, `angular`) of its area along its radius
    /// and of its angle, lifted onto the hemisphere.
    fn lifted(self, radial: f64, angular: f64) -> DVec3 {
        let r = (self.r0 * self.r0 + radial * (self.r1 * self.r1 - self.r0 * self.r0)).sqrt();
        let phi = self.phi0 + angular * (self.phi1 - self.phi0);
        DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r * r).max(0.0).sqrt())
    }
}

/// How much of each cell's area, along its radius, the interleaved copies of its cone's axis
/// spread over: the middle half. Over the whole cell, the outer ring's axes come within a few
/// degrees of the horizon, where even the finest kernel of a sample beside the start surface
/// takes in that surface: an emissive square above a floor read 15 % dark, against 2 % with the
/// middle half (whose relative MAE is higher, 0.27 against 0.22: the narrower spread leaves
/// more of the layout's pattern).
pub const INTERLEAVE_RADIAL_SPREAD: f64 = 0.5;

/// Point `n` of Roberts' R2 sequence (the plastic number's low-discrepancy lattice in the unit
/// square): any 16 consecutive points are stratified.
fn r2_point(n: u32) -> (f64, f64) {
    const PLASTIC: f64 = 1.324_717_957_244_746;
    let n = f64::from(n);
    ((0.5 + n / PLASTIC).fract(), (0.5 + n / (PLASTIC * PLASTIC)).fract())
}

/// The axes of cone `index` of `cones` in each of the `INTERLEAVED_LAYOUTS` copies of the layout:
/// stratified over its cell (R2 points, offset per cone so that cones do not move in step), in
/// the cell's middle `INTERLEAVE_RADIAL_SPREAD` along its radius and over its whole angle. The
/// cone keeps its half-angle and weight, so every copy still integrates the cosine exactly. A
/// single cone is the whole hemisphere and stays on the normal.
pub fn interleaved_axes(cones: &[ConeSpec], index: usize) -> Vec<DVec3> {
    let cone = &cones[index];
    (0..INTERLEAVED_LAYOUTS)
        .map(|layout| {
            if cones.len() == 1 {
                return cone.direction;
            }
            let (u, v) = r2_point(layout + INTERLEAVED_LAYOUTS * index as u32);
            cone.cell.lifted(0.5 + INTERLEAVE_RADIAL_SPREAD * (u - 0.5), v)
        })
        .collect()
}

/// The layout of `count` diffuse cones (see the module documentation).
pub fn diffuse_cones(count: u32) -> Result<Vec<ConeSpec>> {
    if !(1..=MAX_CONES).contains(&count) {
        return Err(Error::Limit {
            what: "diffuse cones",
            requested: u64::from(count),
            limit: u64::from(MAX_CONES),
            why: "between 1 and MAX_CONES cones per pixel (the cone layouts are a fixed-size array)",
        });
    }
    let k = f64::from(count);
    let sectors = |n: u32, r0: f64, r1: f64, stagger: f64| {
        (0..n).map(move |i| {
            let width = 2.0 * PI / f64::from(n);
            let phi0 = width * (f64::from(i) + stagger);
            DiskCell { r0, r1, phi0, phi1: phi0 + width }
        })
    };
    if count <= 4 {
        return Ok(sectors(count, 0.0, 1.0, 0.0).map(DiskCell::cone).collect());
    }
    let mut cells = vec![DiskCell { r0: 0.0, r1: (1.0 / k).sqrt(), phi0: 0.0, phi1: 2.0 * PI }];
    let mut inner_cells = 1;
    for (ring, n) in best_rings(count - 1).into_iter().enumerate() {
        let r0 = (f64::from(inner_cells) / k).sqrt();
        inner_cells += n;
        let r1 = (f64::from(inner_cells) / k).sqrt().min(1.0);
        // Alternate rings start half a sector apart, so cell boundaries do not line up.
        cells.extend(sectors(n, r0, r1, 0.5 * (ring % 2) as f64));
    }
    Ok(cells.into_iter().map(DiskCell::cone).collect())
}

/// How `cells` cells around the centre disk split into rings: of 1 to 8 rings with cells in
/// proportion to each ring's circumference, the split whose least square cell (radial width
/// against arc length) is squarest.
fn best_rings(cells: u32) -> Vec<u32> {
    let k = f64::from(cells + 1);
    let mut best: Option<(f64, Vec<u32>)> = None;
    for ring_count in 1..=cells.min(8) {
        let shares: Vec<f64> = (1..=ring_count).map(|i| f64::from(2 * i + 1)).collect();
        let total: f64 = shares.iter().sum();
        let ideal: Vec<f64> = shares.iter().map(|s| f64::from(cells) * s / total).collect();
        // Largest remainder: floors first, then one more cell to the largest fractions.
        let mut counts: Vec<u32> = ideal.iter().map(|x| x.floor() as u32).collect();
        let mut order: Vec<usize> = (0..counts.len()).collect();
        order.sort_by(|&a, &b| (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor())));
        let missing = cells - counts.iter().sum::<u32>();
        for &i in order.iter().take(missing as usize) {
            counts[i] += 1;
        }
        if counts.contains(&0) {
            continue;
        }
        let mut inner = 1u32;
        let mut worst: f64 = 1.0;
        for &n in &counts {
            let r0 = (f64::from(inner) / k).sqrt();
            inner += n;
            let r1 = (f64::from(inner) / k).sqrt();
            let arc = PI * (r0 + r1) / f64::from(n);
            let width = r1 - r0;
            worst = worst.max((arc / width).max(width / arc));
        }
        if best.as_ref().is_none_or(|(score, _)| worst < *score) {
            best = Some((worst, counts));
        }
    }
    best.map_or_else(|| vec![cells], |(_, counts)| counts)
}

/// A cone of a layout as the shader reads it; twin of `GpuCone` in glsl/cone_diffuse_body.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuCone {
    /// xyz: unit axis in the normal's frame; w: tan(half-angle), the half-angle clamped to
    /// MAX_CONE_HALF_ANGLE.
    pub direction: [f32; 4],
    /// x: the weight.
    pub weight: [f32; 4],
}

/// Entries of the cone layouts' buffer: `INTERLEAVED_LAYOUTS` layouts of up to `MAX_CONES` cones.
pub const GPU_CONE_CAPACITY: usize = (MAX_CONES * INTERLEAVED_LAYOUTS) as usize;

/// The layout buffer's contents for `count` cones: with `interleaved`, the `INTERLEAVED_LAYOUTS`
/// copies one after the other (copy l's cone k at l·count + k); without, the layout itself.
pub fn gpu_cones(count: u32, interleaved: bool) -> Result<Vec<GpuCone>> {
    let cones = diffuse_cones(count)?;
    let gpu_cone = |cone: &ConeSpec, axis: DVec3| {
        let tan = cone.half_angle.min(f64::from(MAX_CONE_HALF_ANGLE)).tan();
        let d = axis.as_vec3();
        GpuCone { direction: [d.x, d.y, d.z, tan as f32], weight: [cone.weight as f32, 0.0, 0.0, 0.0] }
    };
    if !interleaved {
        return Ok(cones.iter().map(|cone| gpu_cone(cone, cone.direction)).collect());
    }
    let axes: Vec<Vec<DVec3>> = (0..cones.len()).map(|k| interleaved_axes(&cones, k)).collect();
    Ok((0..INTERLEAVED_LAYOUTS as usize)
        .flat_map(|layout| cones.iter().zip(&axes).map(move |(cone, axes)| gpu_cone(cone, axes[layout])))
        .collect())
}

/// Push constants of the cone passes; twin of `ConePush` in glsl/cone_*_body.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ConePush {
    /// 0: AO only (the traced image holds opacity); 1: AO and indirect light.
    pub gather_radiance: u32,
    /// Directions of the traced structure: 1 (isotropic) or 6 (anisotropic); see
    /// glsl/cone_octree.glsl and glsl/cone_dense.glsl.
    pub faces: u32,
    /// 1 when the traced image holds directional opacity alone (AO from the static structure):
    /// the dense lattice's six faces in red, the octree's bricks along x, y, z in red, green, blue.
    pub opacity_only: u32,
    /// Directions of the dynamic objects' lattice; 0 when the scene has none.
    pub dynamic_faces: u32,
    /// 1 when the dynamic lattice holds opacity alone (in red).
    pub dynamic_opacity_only: u32,
    /// The dynamic grid's voxels are 2^this times the static grid's.
    pub dynamic_shift: u32,
    /// 1 when the traced radiance bricks are packed (colour alone, R11G11B10F) and the opacity
    /// is read from the octree's opacity bricks ([`TracedStructure::packed_opacity`]).
    pub packed_radiance: u32,
    /// The static grid's root is this many levels coarser than the dynamic grid's (which
    /// covers a region of it, see [`crate::grid::Region`]).
    pub dynamic_levels_above: u32,
    /// Device address of the octree's child words (0 for the dense lattice).
    pub nodes: u64,
    /// 1 when cones that leave the volume gather the sky (binding 10).
    pub sky: u32,
    /// Padding to the alignment of `dynamic_offset`.
    pub pad3: u32,
    /// x, y, z: the dynamic grid's minimum corner in its own voxels from the static grid's
    /// origin; w: unused.
    pub dynamic_offset: [u32; 4],
}

impl ConePush {
    /// The push constants that describe `structure` (gathering radiance if `gather_radiance`,
    /// and the sky where cones leave the volume if `sky`).
    pub fn for_structure(structure: &TracedStructure<'_>, gather_radiance: bool, sky: bool) -> Self {
        Self {
            gather_radiance: u32::from(gather_radiance),
            sky: u32::from(sky),
            faces: structure.faces,
            opacity_only: u32::from(structure.opacity_only),
            dynamic_faces: structure.dynamic.map_or(0, |d| d.faces),
            dynamic_opacity_only: u32::from(structure.dynamic.is_some_and(|d| d.opacity_only)),
            dynamic_shift: structure.dynamic.map_or(0, |d| d.region.shift),
            dynamic_levels_above: structure.dynamic.map_or(0, |d| d.region.levels_above),
            dynamic_offset: structure.dynamic.map_or([0; 4], |d| {
                let [x, y, z] = d.region.offset;
                [x, y, z, 0]
            }),
            packed_radiance: u32::from(structure.packed_opacity.is_some()),
            nodes: structure.octree.map_or(0, Octree::node_address),
            ..Default::default()
        }
    }

    /// The traced layout as the cone passes' specialization constants 0..=6 (`CONE_FACES` ...
    /// `CONE_SKY` in glsl/cone_push.glsl), which they read instead of these fields.
    pub(crate) fn specialization(&self) -> [u32; 7] {
        [
            self.faces,
            self.opacity_only,
            self.dynamic_faces,
            self.dynamic_opacity_only,
            self.gather_radiance,
            self.packed_radiance,
            self.sky,
        ]
    }
}

/// The dynamic objects' dense lattice (see [`crate::gi::DynamicVoxels`]), sampled beside the
/// static structure: radiance (premultiplied) and opacity, or opacity alone (in red).
#[derive(Clone, Copy)]
pub struct DynamicTraced<'a> {
    /// The lattice atlas.
    pub image: &'a Image,
    /// Trilinear, clamped.
    pub sampler: vk::Sampler,
    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub faces: u32,
    /// The lattice holds opacity alone.
    pub opacity_only: bool,
    /// Where its grid lies in the static structure's.
    pub region: Region,
}

/// Zero images bound where an input is absent (the shaders test for it before sampling, but
/// every binding they declare must be valid): a 1^3 volume where a scene has no dynamic
/// objects and where the radiance bricks are not packed, a black sky where no sky is set.
pub(crate) struct StandIns {
    gpu: Arc<Gpu>,
    volume: Image,
    sky: SkyTexture,
    sampler: vk::Sampler,
}

impl StandIns {
    pub(crate) fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let one = vk::Extent3D { width: 1, height: 1, depth: 1 };
        let volume =
            Image::zeroed_volume(gpu, "no dynamic objects", one, vk::Format::R8G8B8A8_UNORM, "stand-in", "1^3")?;
        let sky = SkyTexture::new(gpu, &Sky::uniform(glam::Vec3::ZERO)?)?;
        let sampler =
            crate::vk::pipeline::sampler(gpu, vk::Filter::NEAREST, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)?;
        Ok(Self { gpu: gpu.clone(), volume, sky, sampler })
    }

    /// `sky`'s texture, or the stand-in without one.
    fn sky<'a>(&'a self, sky: Option<&'a SkyTexture>) -> Bound<'a> {
        let sky = sky.unwrap_or(&self.sky);
        Bound::texture(sky.image.view, sky.sampler)
    }
}

impl Drop for StandIns {
    fn drop(&mut self) {
        // SAFETY: the pass that owns it is dropped only after the GPU is done with it.
        unsafe { self.gpu.device.destroy_sampler(self.sampler, None) };
    }
}

/// The structure a cone pass samples: octree bricks (with the nodes) or the dense lattice atlas,
/// the faces side by side. Radiance (premultiplied rgb, and opacity in alpha), or for AO alone
/// the directional opacity (the dense lattice's six faces in red; the octree's bricks hold it
/// along x, y, z in red, green, blue, see glsl/opacity.glsl).
#[derive(Clone, Copy)]
pub struct TracedStructure<'a> {
    /// Bricks or lattice atlas.
    pub image: &'a Image,
    /// Trilinear, clamped.
    pub sampler: vk::Sampler,
    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub faces: u32,
    /// The image holds directional opacity alone (AO from the static structure).
    pub opacity_only: bool,
    /// The octree whose nodes locate the bricks (`None` for the dense lattice).
    pub octree: Option<&'a Octree>,
    /// The dynamic objects' voxels, sampled with the static structure; `None` without them.
    pub dynamic: Option<DynamicTraced<'a>>,
    /// With packed radiance bricks (colour alone): the octree's opacity bricks and their
    /// sampler, which give each face its opacity. `None` where the traced image holds opacity.
    pub packed_opacity: Option<(&'a Image, vk::Sampler)>,
    /// The dense grid's occupancy bits, which a diffuse march probes where its first kernels
    /// would reach its own surface (the octree's cones walk its nodes instead); `None` for the
    /// octree.
    pub occupancy: Option<&'a Image>,
}

impl<'a> TracedStructure<'a> {
    /// The uses and descriptors of a pass that traces the structure: `head`, then the structure,
    /// the `outputs` (overwritten), the dynamic lattice and the opacity bricks of packed radiance
    /// (each absent one `stand_in`), the dense grid's occupancy (absent, the first output's
    /// view, never read) and the sky (absent, a stand-in), the binding order of every cone-tracing shader; and the octree's child
    /// words, which the shaders reach by address (in [`ConePush`]).
    pub(crate) fn bind(
        &self,
        head: &[Bound<'a>],
        outputs: &[&'a Image],
        stand_in: &'a StandIns,
        sky: Option<&'a SkyTexture>,
    ) -> (Vec<Use<'a>>, Vec<Descriptor<'a>>) {
        let mut bound = head.to_vec();
        bound.push(Bound::sampled(self.image, self.sampler));
        bound.extend(outputs.iter().map(|output| Bound::storage_overwritten(output)));
        let absent = Bound::constant_sampled(&stand_in.volume, stand_in.sampler);
        bound.push(self.dynamic.map_or(absent, |dynamic| Bound::sampled(dynamic.image, dynamic.sampler)));
        bound.push(self.packed_opacity.map_or(absent, |(opacity, sampler)| Bound::sampled(opacity, sampler)));
        bound.push(match (self.occupancy, outputs.first()) {
            (Some(occupancy), _) => Bound::storage_read(occupancy),
            (None, Some(output)) => Bound::unread_image(output),
            (None, None) => Bound::unread_image(self.image),
        });
        bound.push(stand_in.sky(sky));
        let (mut uses, descriptors) = bind(&bound);
        uses.extend(self.octree.map(|octree| Use::buffer(octree.node_buffer(), Access::ComputeRead)));
        (uses, descriptors)
    }

    fn variant(&self) -> usize {
        usize::from(self.octree.is_none())
    }
}

/// The cone-tracing pipelines, for both structures. Create once per device.
pub struct ConeTracePass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    diffuse_layout: vk::PipelineLayout,
    specular_layout: vk::PipelineLayout,
    /// Compiled the first time a cone, structure ([`TracedStructure::variant`]) and traced
    /// layout ([`ConePush::specialization`]) meet, then kept.
    pipelines: LazyPipelines<PipelineKey>,
    stand_ins: StandIns,
}

/// A cone, a structure variant and a traced layout.
type PipelineKey = (Cone, usize, [u32; 7]);

/// The two cone passes.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Cone {
    Diffuse,
    Specular,
}

impl ConeTracePass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let uniform = vk::DescriptorType::UNIFORM_BUFFER;
        let mut objects = PassObjects::new(gpu);
        let storage = vk::DescriptorType::STORAGE_IMAGE;
        // The head (see record_diffuse and record_specular), then the structure, the output, the
        // dynamic objects' lattice, the opacity bricks of packed radiance, the dense grid's
        // occupancy and the sky (TracedStructure::bind); the specular pass then reads the diffuse
        // cones' light.
        let traced = [sampled, storage, sampled, sampled, storage, sampled];
        let diffuse_head = [uniform, vk::DescriptorType::STORAGE_BUFFER, sampled, sampled];
        let specular_head = [uniform, sampled, sampled, sampled, sampled];
        let diffuse_set = objects.push_set_layout(&compute_bindings(&[&diffuse_head[..], &traced].concat()))?;
        let specular_set =
            objects.push_set_layout(&compute_bindings(&[&specular_head[..], &traced, &[storage]].concat()))?;
        let push = size_of::<ConePush>() as u32;
        let diffuse_layout = objects.compute_layout(&[diffuse_set], push)?;
        let specular_layout = objects.compute_layout(&[specular_set], push)?;
        let stand_ins = StandIns::new(gpu)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            diffuse_layout,
            specular_layout,
            pipelines: LazyPipelines::new(gpu),
            stand_ins,
        })
    }

    /// The zero images bound where a traced input is absent, for other passes that trace cones.
    pub(crate) fn stand_ins(&self) -> &StandIns {
        &self.stand_ins
    }

    /// The pipeline of `cone` tracing `structure` as `push` describes it, compiled on first use.
    fn pipeline(
        &self,
        cone: Cone,
        structure: &TracedStructure<'_>,
        push: &ConePush,
    ) -> Result<(vk::Pipeline, vk::PipelineLayout)> {
        let (layout, octree, dense) = match cone {
            Cone::Diffuse => (self.diffuse_layout, shaders::CONE_DIFFUSE_OCTREE_COMP, shaders::CONE_DIFFUSE_DENSE_COMP),
            Cone::Specular => {
                (self.specular_layout, shaders::CONE_SPECULAR_OCTREE_COMP, shaders::CONE_SPECULAR_DENSE_COMP)
            }
        };
        let constants = push.specialization();
        let pipeline = self.pipelines.get((cone, structure.variant(), constants), || {
            let spirv = if structure.octree.is_some() { octree } else { dense };
            specialized_compute_pipeline(&self.gpu, layout, spirv, &constants)
        })?;
        Ok((pipeline, layout))
    }

    /// Records AO (and, when `gather_radiance`, the mean incoming radiance of indirect diffuse
    /// light, which the composite multiplies by the albedo) into `output` (RGBA32F: rgb light,
    /// a AO), with the cone layouts `cones` (a storage buffer of `GpuCone`s, see [`gpu_cones`]).
    #[allow(clippy::too_many_arguments)]
    pub fn record_diffuse(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        cones: &Buffer,
        gbuffer: &GBuffer,
        structure: TracedStructure<'_>,
        gather_radiance: bool,
        sky: Option<&SkyTexture>,
        output: &Image,
    ) -> Result<()> {
        let nearest = gbuffer.sampler();
        let head = [
            Bound::host_uniform(frame),
            Bound::host_storage(cones),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
        ];
        let sky = sky.filter(|_| gather_radiance);
        let (mut uses, descriptors) = structure.bind(&head, &[output], &self.stand_ins, sky);
        uses.extend(gbuffer.hand_back_uses());
        let name = if gather_radiance { "cones: AO + indirect diffuse" } else { "cones: AO" };
        list.pass(name, &uses, |cmd| {
            let push = ConePush::for_structure(&structure, gather_radiance, sky.is_some());
            let pipeline = self.pipeline(Cone::Diffuse, &structure, &push)?;
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, pipeline, &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })
    }

    /// Records the specular cone into `output` (RGBA32F); lobes wider than `WIDE_LOBE_START`
    /// take the diffuse cones' light from `incoming` (what [`ConeTracePass::record_diffuse`]
    /// gathered, filtered).
    #[allow(clippy::too_many_arguments)]
    pub fn record_specular(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        gbuffer: &GBuffer,
        structure: TracedStructure<'_>,
        sky: Option<&SkyTexture>,
        incoming: &Image,
        output: &Image,
    ) -> Result<()> {
        let nearest = gbuffer.sampler();
        let head = [
            Bound::host_uniform(frame),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
            Bound::sampled(&gbuffer.base, nearest),
            Bound::sampled(&gbuffer.material, nearest),
        ];
        let (mut uses, mut descriptors) = structure.bind(&head, &[output], &self.stand_ins, sky);
        let (incoming_uses, incoming_descriptor) = bind(&[Bound::storage_read(incoming)]);
        uses.extend(incoming_uses);
        descriptors.extend(incoming_descriptor);
        uses.extend(gbuffer.hand_back_uses());
        list.pass("cones: specular", &uses, |cmd| {
            let push = ConePush::for_structure(&structure, true, sky.is_some());
            let pipeline = self.pipeline(Cone::Specular, &structure, &push)?;
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, pipeline, &descriptors, bytemuck::bytes_of(&push), groups);
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    #[test]
    fn every_layout_integrates_the_cosine_exactly() {
        for count in 1..=MAX_CONES {
            let cones = diffuse_cones(count).expect("layout");
            assert_eq!(cones.len(), count as usize);
            let total: f64 = cones.iter().map(|c| c.weight).sum();
            assert!((total - 1.0).abs() < 1e-12, "{count} cones: weights sum to {total}");
            let solid: f64 = cones.iter().map(|c| c.solid_angle).sum();
            assert!((solid - 2.0 * PI).abs() < 1e-9, "{count} cones cover {solid} sr");
            for cone in &cones {
                assert!((cone.weight - 1.0 / f64::from(count)).abs() < 1e-12, "equal weights");
                assert!(cone.direction.z > 0.0 && (cone.direction.length() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn six_cones_are_a_centre_cone_and_a_ring_of_five() {
        let cones = diffuse_cones(6).expect("layout");
        assert!((cones[0].direction.z - 1.0).abs() < 1e-12, "the first cone looks along the normal");
        let tilt = cones[1].direction.z.acos().to_degrees();
        for cone in &cones[1..] {
            assert!((cone.direction.z.acos().to_degrees() - tilt).abs() < 1e-9, "one ring");
        }
        assert!((35.0..60.0).contains(&tilt), "ring tilt {tilt}");
        assert!(cones.iter().all(|c| (20.0..45.0).contains(&c.half_angle.to_degrees())));
    }

    #[test]
    fn interleaved_copies_stay_in_their_cells_and_spread_over_them() {
        for count in 2..=MAX_CONES {
            let cones = diffuse_cones(count).expect("layout");
            for (k, cone) in cones.iter().enumerate() {
                let cell = cone.cell;
                let axes = interleaved_axes(&cones, k);
                assert_eq!(axes.len(), INTERLEAVED_LAYOUTS as usize);
                let (mut lowest, mut highest) = (f64::MAX, f64::MIN);
                for axis in &axes {
                    assert!((axis.length() - 1.0).abs() < 1e-12 && axis.z > 0.0, "{count} cones: {axis}");
                    // Back onto the disk: the fraction of the cell's area inside the axis's radius.
                    let r2 = axis.x * axis.x + axis.y * axis.y;
                    let radial = (r2 - cell.r0 * cell.r0) / (cell.r1 * cell.r1 - cell.r0 * cell.r0);
                    let spread = INTERLEAVE_RADIAL_SPREAD / 2.0;
                    assert!((0.5 - spread - 1e-9..=0.5 + spread + 1e-9).contains(&radial), "{count}/{k}: {radial}");
                    let mut phi = axis.y.atan2(axis.x) - cell.phi0;
                    phi = phi.rem_euclid(2.0 * PI);
                    let angular = phi / (cell.phi1 - cell.phi0);
                    assert!((-1e-9..=1.0 + 1e-9).contains(&angular), "{count}/{k}: angle fraction {angular}");
                    lowest = lowest.min(angular);
                    highest = highest.max(angular);
                }
                // 16 stratified points cover the cell's angle, not a corner of it.
                assert!(lowest < 0.2 && highest > 0.8, "{count}/{k}: angles {lowest}..{highest}");
            }
        }
    }

    #[test]
    fn the_gpu_copies_follow_one_another_and_one_cone_stays_on_the_normal() {
        let layouts = gpu_cones(6, true).expect("layouts");
        assert_eq!(layouts.len(), 6 * INTERLEAVED_LAYOUTS as usize);
        assert!(
            layouts.len() <= GPU_CONE_CAPACITY && gpu_cones(MAX_CONES, true).expect("all").len() == GPU_CONE_CAPACITY
        );
        let cones = diffuse_cones(6).expect("layout");
        for (k, cone) in cones.iter().enumerate() {
            for (copy, axis) in interleaved_axes(&cones, k).iter().enumerate() {
                let gpu = layouts[copy * 6 + k];
                assert!((Vec3::from_slice(&gpu.direction[..3]) - axis.as_vec3()).length() < 1e-6);
                assert_eq!(gpu.weight[0], cone.weight as f32, "every copy keeps the weights");
            }
        }
        assert_eq!(gpu_cones(6, false).expect("fixed").len(), 6);
        let single = diffuse_cones(1).expect("one cone");
        assert!(interleaved_axes(&single, 0).iter().all(|axis| (*axis - DVec3::Z).length() < 1e-12));
    }

    #[test]
    fn one_cone_is_the_hemisphere_and_the_count_is_bounded() {
        let cone = diffuse_cones(1).expect("layout")[0];
        assert!((cone.half_angle - PI / 2.0).abs() < 1e-12 && cone.direction.z == 1.0);
        assert!(diffuse_cones(0).is_err() && diffuse_cones(MAX_CONES + 1).is_err());
    }
}
