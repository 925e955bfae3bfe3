//! Keeping the structures' radiance up to date with the light maps: light injection, emission
//! and the filter up the levels, for the static structure and the dynamic objects' voxels. For
//! a scene with dynamic objects and an octree, the static structure's injection sums are kept
//! per light view in 64-bit fixed point, so that a move takes out and adds back only the parts
//! of the views it changed and filters only the nodes those reach ([`crate::gi::DynamicVoxels`]).

use std::sync::Arc;

use glam::DVec3;

use crate::error::Result;
use crate::gi::lighting::{GpuLight, Lighting};
use crate::gi::scene_lighting::SceneLighting;
use crate::gi::voxel_scene::{VoxelScene, VoxelStructure};
use crate::gpu_constants::{
    FIXED_SUM_TEXEL_LIMIT, INJECT_MARK_CHANGED, INJECT_TAKE_BACK, INJECTION_MIN_COSINE, LIGHT_DIRECTIONAL,
    RADIANCE_CHANGED_ONLY,
};
use crate::grid::Grid;
use crate::passes::bounce::BouncePass;
use crate::passes::cone_trace::TracedStructure;
use crate::passes::inject::InjectPass;
use crate::passes::light_view::LayerArea;
use crate::passes::light_view::LightBuffers;
use crate::passes::radiance::{RadianceFilter, RadiancePush, RadianceStorage, RadianceTarget};
use crate::passes::sky::SkyTexture;
use crate::scene::Light;
use crate::vk::{Buffer, Gpu, PassList};

/// A view's part updated in place costs about this many times its texels (taken out, then
/// added back); where that reaches the texels the whole view injects, it is injected whole.
const IN_PLACE_COST: u64 = 2;

/// The fixed-point scales put one texel's contribution at most at [`FIXED_SUM_TEXEL_LIMIT`]
/// for bounds this many times the closed-form ones, room for the shader's f32 rounding.
const FIXED_SUM_BOUND_MARGIN: f64 = 2.0;

/// One radiance target's injection from the views of `lighting`, counted into `stats`.
#[derive(Clone, Copy)]
pub(crate) struct Injection<'a> {
    pub(crate) stats: &'a Buffer,
    pub(crate) grid: Grid,
    pub(crate) target: RadianceTarget<'a>,
    pub(crate) lighting: &'a Lighting,
    /// The frame's light tables with `lighting`'s maps.
    pub(crate) buffers: LightBuffers<'a>,
}

impl Injection<'_> {
    /// Whether `view`'s set of the target's sums kept per view holds the view's current maps.
    fn holds_current_maps(&self, view: u32) -> bool {
        let revision = self.lighting.revisions()[view as usize];
        revision != 0 && self.target.accumulators().injected.get(view as usize) == Some(&revision)
    }
}

/// The views drawn again in part whose old part was taken out, with their parts' texels.
type RedrawnInPlace<'a> = &'a [(u32, [u32; 4])];

/// The injection, filter and bounce pipelines.
pub(crate) struct RadianceUpdate {
    inject: InjectPass,
    filter: RadianceFilter,
    bounce: BouncePass,
}

impl RadianceUpdate {
    pub(crate) fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        Ok(Self { inject: InjectPass::new(gpu)?, filter: RadianceFilter::new(gpu)?, bounce: BouncePass::new(gpu)? })
    }

    /// Bounces `bounces` (of 2 to the count; the leaves hold the bounce before the first) of
    /// the light between the static structure's voxels, each filtered up the levels
    /// ([`crate::passes::bounce`]), from the direct light the last update kept, after putting
    /// that light back into the leaves where `restore`; `traced` is the structure's radiance as
    /// the cones see it, `frame` the frame's constants and cone layouts.
    pub(crate) fn record_bounces(
        &self,
        list: &mut PassList<'_>,
        (scene, state): (&VoxelScene, &SceneLighting),
        (restore, bounces): (bool, std::ops::RangeInclusive<u32>),
        frame: (&Buffer, &Buffer),
        traced: TracedStructure<'_>,
        sky: Option<&SkyTexture>,
    ) -> Result<()> {
        let (VoxelStructure::Octree { octree, .. }, Some(storage @ RadianceStorage::Octree(radiance))) =
            (&scene.structure, &state.radiance)
        else {
            return Err(crate::Error::InvalidArgument(
                "bounces above 1 are an octree option: the dense grid keeps no leaf surfaces".into(),
            ));
        };
        let target = radiance_target(scene, storage);
        let push = radiance_push(scene.grid, target, None);
        if restore {
            self.bounce.record_restore_direct(list, radiance)?;
            list.set_prefix(Some("bounce 1"));
            let filtered = self.filter.record_filter(list, target, push);
            list.set_prefix(None);
            filtered?;
        }
        for bounce in bounces {
            self.bounce.record(list, bounce, frame, octree, radiance, traced, sky)?;
            list.set_prefix(Some(&format!("bounce {bounce}")));
            let filtered = self.filter.record_filter(list, target, push);
            list.set_prefix(None);
            filtered?;
        }
        Ok(())
    }

    /// Takes out of `target`'s sums kept per view the contributions of the parts of the views
    /// `areas` draws again in part, where a view's set holds its current maps and the part
    /// costs less in place than the whole view ([`IN_PLACE_COST`]); returns those views with
    /// their parts' injection-map texels, which the injection adds back once drawn.
    pub(crate) fn record_take_back(
        &self,
        list: &mut PassList<'_>,
        into: Injection<'_>,
        areas: &[LayerArea],
    ) -> Result<Vec<(u32, [u32; 4])>> {
        let mut taken = Vec::new();
        for area in areas {
            let Some([_, texels]) = area.texels else { continue };
            let view = area.layer;
            if !into.holds_current_maps(view) {
                continue;
            }
            let push = RadiancePush { flags: INJECT_TAKE_BACK | INJECT_MARK_CHANGED, ..injection_push(into, view) };
            let whole = into.lighting.views[view as usize].texels_seeing(&into.grid, push.map_size);
            let area = |[x0, y0, x1, y1]: [u32; 4]| u64::from(x1.saturating_sub(x0)) * u64::from(y1.saturating_sub(y0));
            if whole.is_none_or(|whole| IN_PLACE_COST * area(texels) >= area(whole)) {
                continue;
            }
            self.inject.record(list, into.target, into.buffers, into.stats, push, texels)?;
            taken.push((view, texels));
        }
        Ok(taken)
    }

    /// Injects every light of `lighting` and the emission into the leaves of the static
    /// structure and of the dynamic objects' voxels (their radiance in `state`), then filters
    /// each up its levels. With `kept`, the static
    /// structure's sums are kept per light view (in fixed point), and only the views whose maps
    /// changed since they were injected are injected again: those `kept` lists (drawn again in
    /// part, that part taken out before the drawing) over their part, the others whole. Where
    /// the storage keeps the direct light for bounces, every leaf is resolved again (a bounce
    /// changes them all) and their direct light copied apart.
    pub(crate) fn record(
        &self,
        list: &mut PassList<'_>,
        (scene, state): (&VoxelScene, &SceneLighting),
        lighting: Option<(&Lighting, LightBuffers<'_>)>,
        lights: &[Light],
        radiance_scale: f32,
        kept: Option<RedrawnInPlace<'_>>,
    ) -> Result<()> {
        let Some(storage) = &state.radiance else { return Ok(()) };
        let stats = state.inject_stats.as_ref().expect("allocated with the radiance");
        self.inject.record_reset(list, stats)?;
        let target = radiance_target(scene, storage);
        let scales = (scene.scene.max_emission, radiance_scale);
        let every_leaf = storage.keeps_direct();
        self.record_target(list, stats, scene.grid, target, scales, (lighting, lights), (kept, every_leaf))?;
        if let RadianceStorage::Octree(radiance @ crate::passes::radiance::OctreeRadiance { direct: Some(_), .. }) =
            storage
        {
            self.bounce.record_keep_direct(list, radiance)?;
        }
        let (Some(dynamic), Some(radiance)) = (&scene.dynamic, &state.dynamic_radiance) else { return Ok(()) };
        let target = dynamic.radiance_target(radiance);
        list.set_prefix(Some("dynamic"));
        let scales = (dynamic.scene.max_emission, radiance_scale);
        let recorded =
            self.record_target(list, stats, dynamic.voxels.grid, target, scales, (lighting, lights), (None, false));
        list.set_prefix(None);
        recorded
    }

    /// The injection, emission and filter of one radiance target over `grid` whose voxels store
    /// emission relative to `emission_scale`, stored multiplied by `radiance_scale`. With `kept`
    /// (the views drawn again in part whose old part was taken out) the target's sums are kept
    /// per light view; where no view is injected whole again, the
    /// filter recomputes only what depends on the leaves the update changed, unless
    /// `every_leaf`. Otherwise one set takes each light's views in turn.
    #[allow(clippy::too_many_arguments)]
    fn record_target(
        &self,
        list: &mut PassList<'_>,
        stats: &Buffer,
        grid: Grid,
        target: RadianceTarget<'_>,
        (emission_scale, radiance_scale): (f32, f32),
        (lighting, lights): (Option<(&Lighting, LightBuffers<'_>)>, &[Light]),
        (kept, every_leaf): (Option<RedrawnInPlace<'_>>, bool),
    ) -> Result<()> {
        let into = lighting.map(|(lighting, buffers)| Injection { stats, grid, target, lighting, buffers });
        let updates: Vec<ViewUpdate> = match (kept, into) {
            (Some(redrawn_in_place), Some(into)) => {
                (0..into.lighting.views.len() as u32).map(|v| view_update(into, redrawn_in_place, v)).collect()
            }
            _ => Vec::new(),
        };
        let changed_only = kept.is_some() && !every_leaf && !updates.iter().any(|u| matches!(u, ViewUpdate::Whole));
        let push =
            RadiancePush { emission_scale, radiance_scale, ..radiance_push(grid, target, lighting.map(|(l, _)| l)) };
        let filter = RadiancePush { flags: if changed_only { RADIANCE_CHANGED_ONLY } else { 0 }, ..push };
        match (into, kept) {
            // Sums kept per view: every view into its own set first, then the leaves over
            // (where only some changed, those alone), then each light's sets resolved.
            (Some(into), Some(_)) => {
                let lighting = into.lighting;
                for view in 0..lighting.views.len() as u32 {
                    self.record_view_update(list, into, view, updates[view as usize])?;
                }
                if changed_only {
                    self.filter.record_changed_nodes(list, target, filter)?;
                }
                self.filter.record_leaves(list, target, filter)?;
                for (light, gpu_light) in lighting.table.iter().enumerate() {
                    let sums = RadiancePush {
                        light: light as u32,
                        sum_set: gpu_light.first_view,
                        sum_sets: gpu_light.view_count,
                        sum_scale: fixed_sum_scales(gpu_light, &grid),
                        ..filter
                    };
                    let name = format!("radiance: resolve light {light} ('{}')", lights[light].name);
                    self.filter.record_resolve(list, &name, target, sums)?;
                }
            }
            // One set: each light cleared, injected and resolved in turn.
            (Some(into), None) => {
                self.filter.record_leaves(list, target, push)?;
                for (light, gpu_light) in into.lighting.table.iter().enumerate() {
                    self.filter.record_clear(list, target, 0..1)?;
                    // The sums are fixed point in this light's units.
                    let light_push =
                        RadiancePush { light: light as u32, sum_scale: fixed_sum_scales(gpu_light, &grid), ..push };
                    for view in gpu_light.first_view..gpu_light.first_view + gpu_light.view_count {
                        self.record_view(list, into, RadiancePush { view, ..light_push })?;
                    }
                    let name = format!("radiance: resolve light {light} ('{}')", lights[light].name);
                    self.filter.record_resolve(list, &name, target, light_push)?;
                }
            }
            (None, _) => {
                self.filter.record_leaves(list, target, push)?;
                list.skip("light injection", "no lights");
            }
        }
        if emission_scale > 0.0 {
            self.filter.record_emission(list, target, filter)?;
        } else {
            list.skip("radiance: emission", "no emissive material");
        }
        self.filter.record_filter(list, target, filter)?;
        self.filter.record_forget_changes(list, target)
    }

    /// Brings `view`'s set of the target's sums kept per view up to date as `update` says.
    fn record_view_update(
        &self,
        list: &mut PassList<'_>,
        into: Injection<'_>,
        view: u32,
        update: ViewUpdate,
    ) -> Result<()> {
        let inject = injection_push(into, view);
        match update {
            ViewUpdate::Kept => list.skip(
                &format!("inject light {} view {view}", inject.light),
                "its sums are kept: the view's maps did not change",
            ),
            ViewUpdate::InPart(texels) => {
                let inject = RadiancePush { flags: INJECT_MARK_CHANGED, ..inject };
                self.inject.record(list, into.target, into.buffers, into.stats, inject, texels)?;
            }
            ViewUpdate::Whole => {
                self.filter.record_clear(list, into.target, view..view + 1)?;
                self.record_view(list, into, inject)?;
            }
        }
        Ok(())
    }

    /// Injects all of view `push.view` that can see the target's grid.
    fn record_view(&self, list: &mut PassList<'_>, into: Injection<'_>, push: RadiancePush) -> Result<()> {
        match into.lighting.views[push.view as usize].texels_seeing(&into.grid, push.map_size) {
            Some(texels) => self.inject.record(list, into.target, into.buffers, into.stats, push, texels),
            None => {
                list.skip(&format!("inject light {} view {}", push.light, push.view), "the grid lies outside the view");
                Ok(())
            }
        }
    }
}

/// What an update of sums kept per view does with a view.
#[derive(Clone, Copy)]
enum ViewUpdate {
    /// Its set holds its current maps.
    Kept,
    /// It was drawn again over these injection-map texels, whose old contributions were taken
    /// out: their new ones are added.
    InPart([u32; 4]),
    /// Its set is cleared and the view injected again whole.
    Whole,
}

/// Whether the static structure's injection sums can be kept per light view
/// ([`crate::gi::RenderSettings::view_sums`]): for scenes with dynamic objects, whose moves
/// change only the maps of the views that see them, and for the octree, whose sums are per
/// occupied leaf (the dense grid's are per voxel of the volume: six sets of them, for a point
/// light, would take 384 MiB at 128³ in fixed point).
pub(crate) fn keeps_view_sums(scene: &VoxelScene) -> bool {
    scene.dynamic.is_some() && matches!(scene.structure, VoxelStructure::Octree { .. })
}

/// What an update of sums kept per view does with `view`, given the views drawn again in part
/// whose old part was taken out.
fn view_update(into: Injection<'_>, redrawn_in_place: RedrawnInPlace<'_>, view: u32) -> ViewUpdate {
    match redrawn_in_place.iter().find(|(v, _)| *v == view) {
        Some(&(_, texels)) => ViewUpdate::InPart(texels),
        None if into.holds_current_maps(view) => ViewUpdate::Kept,
        None => ViewUpdate::Whole,
    }
}

/// What every injection and radiance pass over `grid` and `target` shares.
fn radiance_push(grid: Grid, target: RadianceTarget<'_>, lighting: Option<&Lighting>) -> RadiancePush {
    RadiancePush {
        grid_origin: [grid.origin.x as f32, grid.origin.y as f32, grid.origin.z as f32, grid.voxel_size as f32],
        leaf_level: grid.resolution.trailing_zeros(),
        map_size: lighting.and_then(|l| l.maps.injection_size()).unwrap_or(0),
        sum_sets: 1,
        // Below 2^30: the sets' bytes (slots × sets × 8 at most) fit one storage buffer range.
        sum_stride: target.accumulators().slots as u32,
        ..Default::default()
    }
}

/// The injection of `view` into its own set of the target's sums kept per view.
fn injection_push(into: Injection<'_>, view: u32) -> RadiancePush {
    let light = into.lighting.views[view as usize].light;
    RadiancePush {
        view,
        light,
        sum_set: view,
        sum_scale: fixed_sum_scales(&into.lighting.table[light as usize], &into.grid),
        ..radiance_push(into.grid, into.target, Some(into.lighting))
    }
}

/// The fixed-point scales of `light`'s injection sums (the octree's) over `grid`: units per
/// radiance × weight and per weight, such that one texel adds at most
/// [`FIXED_SUM_TEXEL_LIMIT`] units at [`FIXED_SUM_BOUND_MARGIN`] times the bounds.
/// Radiance × weight is at most ρ/π · I (ρ ≤ 1, the colour maps being UNORM; a point or spot
/// light's 1/d² falls against the weight's d² and the incidence cosine against its inverse; a
/// sun's irradiance the same without the d²); the weight at most d² / [`INJECTION_MIN_COSINE`]
/// with d the distance from the light to the grid's farthest corner (1 /
/// `INJECTION_MIN_COSINE` for a sun's orthographic view).
fn fixed_sum_scales(light: &GpuLight, grid: &Grid) -> [f32; 2] {
    let intensity = light.intensity.iter().fold(0.0f64, |max, &c| max.max(f64::from(c)));
    let value_bound = FIXED_SUM_BOUND_MARGIN * intensity / std::f64::consts::PI;
    let distance_squared = if light.kind == LIGHT_DIRECTIONAL {
        1.0
    } else {
        let position = glam::Vec3::from(light.position).as_dvec3();
        let extent = grid.voxel_size * f64::from(grid.resolution);
        (0..8)
            .map(|corner| {
                let offset = DVec3::new(f64::from(corner & 1), f64::from((corner >> 1) & 1), f64::from(corner >> 2));
                (grid.origin + offset * extent).distance_squared(position)
            })
            .fold(0.0, f64::max)
    };
    let weight_bound = FIXED_SUM_BOUND_MARGIN * distance_squared / f64::from(INJECTION_MIN_COSINE);
    let limit = f64::from(FIXED_SUM_TEXEL_LIMIT);
    let scale = |bound: f64| (limit / bound.max(f64::MIN_POSITIVE)).min(f64::from(f32::MAX)) as f32;
    [scale(value_bound), scale(weight_bound)]
}

pub(crate) fn radiance_target<'a>(scene: &'a VoxelScene, storage: &'a RadianceStorage) -> RadianceTarget<'a> {
    radiance_target_of(&scene.structure, storage)
}

pub(crate) fn radiance_target_of<'a>(
    structure: &'a VoxelStructure,
    storage: &'a RadianceStorage,
) -> RadianceTarget<'a> {
    match (structure, storage) {
        (VoxelStructure::Octree { octree, bricks, .. }, RadianceStorage::Octree(radiance)) => {
            RadianceTarget::Octree { octree, radiance, opacity_bricks: &bricks.opacity }
        }
        (VoxelStructure::Dense { voxels, .. }, RadianceStorage::Dense(radiance)) => {
            RadianceTarget::Dense { voxels, radiance }
        }
        _ => unreachable!("radiance storage is made for the scene's structure"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_sum_scales_put_a_lights_bounds_at_the_texel_limit() {
        let limit = f64::from(FIXED_SUM_TEXEL_LIMIT);
        // A unit grid from the origin; a point light at its minimum corner: the farthest corner
        // lies √3 away.
        let grid = Grid::new(DVec3::ZERO, 0.25, 4).expect("grid");
        let point =
            GpuLight { intensity: [2.0, 1.0, 0.5], kind: crate::gpu_constants::LIGHT_POINT, ..Default::default() };
        let [value, weight] = fixed_sum_scales(&point, &grid).map(f64::from);
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-6;
        assert!(close(value, limit / (FIXED_SUM_BOUND_MARGIN * 2.0 / std::f64::consts::PI)), "{value}");
        assert!(close(weight, limit / (FIXED_SUM_BOUND_MARGIN * 3.0 / f64::from(INJECTION_MIN_COSINE))), "{weight}");
        // A sun: the weight's bound is the incidence floor alone.
        let sun = GpuLight { intensity: [3.0; 3], kind: LIGHT_DIRECTIONAL, ..Default::default() };
        let [value, weight] = fixed_sum_scales(&sun, &grid).map(f64::from);
        assert!(close(value, limit / (FIXED_SUM_BOUND_MARGIN * 3.0 / std::f64::consts::PI)), "{value}");
        assert!(close(weight, limit / (FIXED_SUM_BOUND_MARGIN / f64::from(INJECTION_MIN_COSINE))), "{weight}");
    }
}
