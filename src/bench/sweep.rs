//! Error against run time: every setting of a sweep renders the final frame (timed) and its AO
//! and indirect outputs (and its specular output, for a scene with glossy materials), which are
//! compared with the CPU reference.

use std::sync::Arc;

use serde_json::{Value, json};

use crate::error::{Error, Result};
use crate::gi::{Averaging, Output, RenderSettings, StructureKind, VoxelSettings};
use crate::reference::{Display, ImageError, ReferenceImage, ReferenceOutput, compare};
use crate::runner::{RenderReport, run_render};
use crate::scene::{Camera, Scene};
use crate::vk::{Gpu, PassTiming};

/// One point of a sweep: the voxel structure and the cone settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// How tables and plots name it.
    pub label: String,
    /// Voxels per axis.
    pub resolution: u32,
    /// Dense or octree.
    pub structure: StructureKind,
    /// How a dense grid averages attributes (the octree always sums exactly).
    pub averaging: Averaging,
    /// Diffuse cones per pixel.
    pub cones: u32,
    /// Cone step as a fraction of the diameter (clamped at 0).
    pub step: f32,
    /// Diffuse cones' start offset, leaf voxels.
    pub offset: f32,
    /// Six directional values per voxel, or plain means.
    pub anisotropic: bool,
    /// Octree leaves radiate toward the side they were lit from (see
    /// [`RenderSettings::lit_side_lobes`]).
    pub lit_side_lobes: bool,
    /// Cone samples clip their kernels (see [`RenderSettings::clip_kernels`]).
    pub clip_kernels: bool,
    /// Each pixel of a tile traces its own copy of the layout, filtered (see
    /// [`RenderSettings::interleaved_cones`]).
    pub interleaved_cones: bool,
    /// AO weights occluders by distance (see [`RenderSettings::ao_falloff`]); its AO is compared
    /// with the reference of the same definition.
    pub ao_falloff: bool,
    /// How many times smaller the injection maps are than the shadow maps (see
    /// [`RenderSettings::injection_stride`]).
    pub injection_stride: u32,
    /// Radiance bricks packed to colour alone (see [`RenderSettings::packed_radiance`]).
    pub packed_radiance: bool,
    /// Lights with a size are shadowed by cones (see [`RenderSettings::soft_shadows`]).
    pub soft_shadows: bool,
    /// Bounces (see [`RenderSettings::bounces`]); `None`: the bench's own (1 on the dense grid,
    /// which has none).
    pub bounces: Option<u32>,
}

impl Setting {
    /// The default frame: 128³ octree, 6 cones, step 0.5, offset 1, anisotropic with lit-side
    /// lobes, clipped kernels, interleaved cones.
    pub fn default_frame() -> Self {
        let render = RenderSettings::default();
        Self {
            label: "default".into(),
            resolution: VoxelSettings::default().resolution,
            structure: StructureKind::Octree,
            averaging: Averaging::ExactSums,
            cones: render.cones,
            step: render.step,
            offset: render.cone_offset,
            anisotropic: render.anisotropic,
            lit_side_lobes: render.lit_side_lobes,
            clip_kernels: render.clip_kernels,
            interleaved_cones: render.interleaved_cones,
            ao_falloff: render.ao_falloff,
            injection_stride: render.injection_stride,
            packed_radiance: render.packed_radiance,
            soft_shadows: render.soft_shadows,
            bounces: None,
        }
    }

    fn varied(label: &str, change: impl FnOnce(&mut Self)) -> Self {
        let mut setting = Self { label: label.into(), ..Self::default_frame() };
        change(&mut setting);
        setting
    }

    /// The voxel settings of this setting for frames rendered with `render` (the octree's leaves
    /// keep their surfaces where it bounces the light).
    pub fn voxels(&self, render: &RenderSettings) -> VoxelSettings {
        VoxelSettings {
            resolution: self.resolution,
            structure: self.structure,
            averaging: self.averaging,
            leaf_surfaces: render.needs_leaf_surfaces(),
            ..Default::default()
        }
    }

    /// `base` (size, lights, exposure, AO radius) with this setting's cones.
    pub fn render_settings(&self, base: &RenderSettings) -> RenderSettings {
        RenderSettings {
            cones: self.cones,
            step: self.step,
            cone_offset: self.offset,
            anisotropic: self.anisotropic,
            lit_side_lobes: self.lit_side_lobes,
            clip_kernels: self.clip_kernels,
            interleaved_cones: self.interleaved_cones,
            ao_falloff: self.ao_falloff,
            injection_stride: self.injection_stride,
            packed_radiance: self.packed_radiance,
            soft_shadows: self.soft_shadows,
            bounces: match self.structure {
                StructureKind::Octree => self.bounces.unwrap_or(base.bounces),
                StructureKind::Dense => 1,
            },
            ..base.clone()
        }
    }

    fn json(&self) -> Value {
        json!({
            "label": self.label, "resolution": self.resolution,
            "structure": match self.structure { StructureKind::Octree => "octree", StructureKind::Dense => "dense" },
            "averaging": match self.averaging { Averaging::ExactSums => "exact", Averaging::RunningMean => "running_mean" },
            "cones": self.cones, "step": self.step, "offset": self.offset, "anisotropic": self.anisotropic,
            "lit_side_lobes": self.lit_side_lobes, "clip_kernels": self.clip_kernels, "interleaved_cones": self.interleaved_cones, "ao_falloff": self.ao_falloff, "injection_stride": self.injection_stride, "packed_radiance": self.packed_radiance, "soft_shadows": self.soft_shadows, "bounces": self.bounces,
        })
    }
}

/// "1 bounce", "N bounces": a bounce count as the bench's rows and `render` name it.
pub fn bounces_label(bounces: u32) -> String {
    if bounces == 1 { "1 bounce".to_string() } else { format!("{bounces} bounces") }
}

/// The standard sweep: the default frame, each lever moved alone from it (the extremes included:
/// 1 and 64 cones, 16³ voxels, a zero and a negative step; light injected from maps a half and
/// a quarter the shadow maps' side; packed radiance bricks; cone-traced soft shadows, measured
/// where a light has a size), and a few joint moves of voxel resolution and cone count,
/// the two levers that dominate cost. Resolutions above `max_resolution` are left out.
pub fn standard_sweep(max_resolution: u32) -> Vec<Setting> {
    let mut settings = vec![Setting::default_frame()];
    for resolution in [16, 32, 64, 256, 512] {
        settings.push(Setting::varied(&format!("{resolution}^3"), |s| s.resolution = resolution));
    }
    for resolution in [64, 128, 256] {
        settings.push(Setting::varied(&format!("dense {resolution}^3"), |s| {
            s.resolution = resolution;
            s.structure = StructureKind::Dense;
        }));
    }
    for resolution in [64, 128] {
        settings.push(Setting::varied(&format!("dense {resolution}^3 CAS mean"), |s| {
            s.resolution = resolution;
            s.structure = StructureKind::Dense;
            s.averaging = Averaging::RunningMean;
        }));
    }
    for cones in [1, 3, 9, 16, 32, 64] {
        settings.push(Setting::varied(&format!("{cones} cones"), |s| s.cones = cones));
    }
    for step in [-1.0, 0.0, 0.25, 1.0] {
        settings.push(Setting::varied(&format!("step {step}"), |s| s.step = step));
    }
    for offset in [0.5, 2.0, 3.0] {
        settings.push(Setting::varied(&format!("offset {offset}"), |s| s.offset = offset));
    }
    settings.push(Setting::varied("isotropic", |s| s.anisotropic = false));
    settings.push(Setting::varied("no lit-side lobes", |s| s.lit_side_lobes = false));
    settings.push(Setting::varied("unclipped kernels", |s| s.clip_kernels = false));
    settings.push(Setting::varied("fixed cones", |s| s.interleaved_cones = false));
    settings.push(Setting::varied("AO falloff", |s| s.ao_falloff = true));
    settings.push(Setting::varied("fixed, unclipped", |s| {
        s.interleaved_cones = false;
        s.clip_kernels = false;
    }));
    for resolution in [256, 512] {
        settings.push(Setting::varied(&format!("{resolution}^3 unclipped"), |s| {
            s.resolution = resolution;
            s.clip_kernels = false;
        }));
    }
    for stride in [2, 4] {
        settings.push(Setting::varied(&format!("injection stride {stride}"), |s| s.injection_stride = stride));
    }
    settings.push(Setting::varied("packed radiance", |s| s.packed_radiance = true));
    settings.push(Setting::varied("soft shadows", |s| s.soft_shadows = true));
    for bounces in [1, 2, 8] {
        settings.push(Setting::varied(&bounces_label(bounces), |s| s.bounces = Some(bounces)));
    }
    for (resolution, cones) in [(32, 3), (64, 3), (64, 16), (256, 16)] {
        settings.push(Setting::varied(&format!("{resolution}^3, {cones} cones"), |s| {
            s.resolution = resolution;
            s.cones = cones;
        }));
    }
    settings.retain(|s| s.resolution <= max_resolution);
    settings
}

/// The error of one output against its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorSummary {
    /// Mean absolute error.
    pub mae: f64,
    /// Root mean square error.
    pub rmse: f64,
    /// (mean − reference mean) / reference mean.
    pub relative_mean_error: Option<f64>,
    /// MAE / mean |reference|.
    pub relative_mae: Option<f64>,
    /// Pearson correlation with the reference.
    pub correlation: Option<f64>,
    /// Mean FLIP of the display images.
    pub flip: f64,
}

impl From<&ImageError> for ErrorSummary {
    fn from(e: &ImageError) -> Self {
        Self {
            mae: e.mae,
            rmse: e.rmse,
            relative_mean_error: e.relative_mean_error,
            relative_mae: e.relative_mae,
            correlation: e.correlation,
            flip: e.flip,
        }
    }
}

impl ErrorSummary {
    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        json!({
            "mae": self.mae, "rmse": self.rmse, "relative_mean_error": self.relative_mean_error, "relative_mae": self.relative_mae,
            "correlation": self.correlation, "flip": self.flip,
        })
    }
}

/// The references a sweep compares with: AO, indirect, specular and direct light of the same view.
pub struct References {
    /// The reference AO.
    pub ao: ReferenceImage,
    /// The reference AO with distance falloff, for the settings that use it (`None` where none
    /// does).
    pub ao_falloff: Option<ReferenceImage>,
    /// The reference indirect light.
    pub indirect: ReferenceImage,
    /// The reference specular light; `None` for a scene whose every material is too rough for
    /// the specular cone (see [`crate::gi::SPECULAR_ROUGHNESS_CUTOFF`]).
    pub specular: Option<ReferenceImage>,
    /// The reference direct light, where a light has a size (its soft shadows are then a
    /// setting); `None` otherwise.
    pub direct: Option<ReferenceImage>,
    /// Exposure of the tone mapping FLIP sees.
    pub exposure: f32,
}

/// One setting measured.
#[derive(Clone, Debug)]
pub struct SweepRow {
    /// What was measured.
    pub setting: Setting,
    /// What clamping the setting said.
    pub warnings: Vec<String>,
    /// The AO's error against the reference.
    pub ao: ErrorSummary,
    /// The indirect light's error against the reference.
    pub indirect: ErrorSummary,
    /// The specular light's, where the scene has one.
    pub specular: Option<ErrorSummary>,
    /// The direct light's, where a light has a size.
    pub direct: Option<ErrorSummary>,
    /// A frame whose lights changed (every pass), medians summed, ms.
    pub frame_ms: f64,
    /// A frame with the lights unchanged (G-buffer, direct light, cones, composite), ms.
    pub steady_ms: f64,
    /// The static build's host wall clock (upload, capacity search and build), ms.
    pub build_ms: f64,
    /// Structure, light maps and radiance, and frame targets on the GPU.
    pub memory_bytes: u64,
}

impl SweepRow {
    /// The error the budget and the combined front rank by: the mean of the AO and the indirect
    /// FLIP.
    pub fn score(&self) -> f64 {
        0.5 * (self.ao.flip + self.indirect.flip)
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        json!({
            "setting": self.setting.json(), "warnings": self.warnings,
            "ao": self.ao.json(), "indirect": self.indirect.json(),
            "specular": self.specular.as_ref().map(ErrorSummary::json),
            "direct": self.direct.as_ref().map(ErrorSummary::json), "score": self.score(),
            "frame_ms": self.frame_ms, "steady_ms": self.steady_ms, "build_ms": self.build_ms,
            "memory_bytes": self.memory_bytes,
        })
    }
}

/// The summed medians of a report's frame passes (all of them, or those a steady frame runs),
/// in the column that measures on this device.
fn frame_milliseconds(report: &RenderReport, host_is_the_measure: bool, steady_only: bool) -> f64 {
    let timings: &[PassTiming] = if host_is_the_measure { &report.host_timings } else { &report.timings };
    let steady: Vec<&str> =
        report.steady_passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.as_str()).collect();
    timings.iter().filter(|t| !steady_only || steady.contains(&t.name.as_str())).map(|t| t.milliseconds).sum()
}

/// The linear output as `channels` values per pixel, checking that every pixel that sees
/// geometry is finite.
fn values_of(linear: &[[f32; 4]], channels: usize, what: &str) -> Result<Vec<f32>> {
    let values: Vec<f32> = linear.iter().flat_map(|p| p[..channels].to_vec()).collect();
    let infinite = values.iter().filter(|v| v.is_infinite()).count();
    if infinite > 0 {
        return Err(Error::InvalidArgument(format!("{what}: {infinite} values are infinite")));
    }
    Ok(values)
}

/// Renders and measures one setting; `frames` timed frames.
pub fn measure_setting(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    camera: &Camera,
    base: &RenderSettings,
    setting: &Setting,
    references: &References,
    frames: u32,
) -> Result<SweepRow> {
    let (render, warnings) = setting.render_settings(base).clamped();
    let final_frame = RenderSettings { output: Output::Final, ..render.clone() };
    let mut report = run_render(gpu, scene, &setting.voxels(&render), camera, &final_frame, frames.max(1))?;
    let host = gpu.is_software();
    let (width, height) = (render.width, render.height);
    let mut error_of = |output: Output, reference: &ReferenceImage, display: Display| -> Result<ErrorSummary> {
        let linear = report.render_again(gpu, camera, &RenderSettings { output, ..render.clone() })?;
        let values = values_of(&linear, output.channels(), &setting.label)?;
        if reference.values.len() != values.len() {
            return Err(Error::InvalidArgument(format!(
                "the reference is {}x{}, the frame {width}x{height}",
                reference.width, reference.height
            )));
        }
        let summary =
            ErrorSummary::from(&compare(&values, &reference.values, output.channels(), (width, height), display));
        let finite = [summary.mae, summary.rmse, summary.flip]
            .into_iter()
            .chain(summary.relative_mean_error)
            .chain(summary.correlation)
            .all(f64::is_finite);
        if !finite {
            return Err(Error::InvalidArgument(format!("{}: a non-finite error measure {summary:?}", setting.label)));
        }
        Ok(summary)
    };
    let ao_reference = match (setting.ao_falloff, &references.ao_falloff) {
        (false, _) => &references.ao,
        (true, Some(falloff)) => falloff,
        (true, None) => {
            return Err(Error::InvalidArgument(format!("{}: no AO falloff reference was rendered", setting.label)));
        }
    };
    let ao = error_of(Output::Ao, ao_reference, ReferenceOutput::Ao.display(references.exposure))?;
    let indirect =
        error_of(Output::Indirect, &references.indirect, ReferenceOutput::Indirect.display(references.exposure))?;
    let specular_display = ReferenceOutput::Specular.display(references.exposure);
    let specular = references.specular.as_ref().map(|r| error_of(Output::Specular, r, specular_display)).transpose()?;
    let direct_display = ReferenceOutput::Direct.display(references.exposure);
    let direct = references.direct.as_ref().map(|r| error_of(Output::Direct, r, direct_display)).transpose()?;
    Ok(SweepRow {
        setting: setting.clone(),
        warnings,
        ao,
        indirect,
        specular,
        direct,
        frame_ms: frame_milliseconds(&report, host, false),
        steady_ms: frame_milliseconds(&report, host, true),
        build_ms: 1000.0 * report.build_seconds,
        memory_bytes: report.structure_bytes + report.lighting_bytes + report.frame_bytes,
    })
}

/// The indices of the rows on the Pareto front of (time, error): no other row is both at least
/// as fast and at least as accurate, and better in one.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0).then(points[a].1.total_cmp(&points[b].1)));
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_exactly_the_undominated_points() {
        let points = [(1.0, 0.5), (2.0, 0.6), (3.0, 0.2), (0.5, 0.9), (3.0, 0.1), (4.0, 0.1)];
        let mut front = pareto_front(&points);
        front.sort();
        assert_eq!(front, vec![0, 3, 4]);
    }

    #[test]
    fn the_standard_sweep_holds_the_extremes() {
        let sweep = standard_sweep(256);
        assert!(sweep.iter().any(|s| s.cones == 1) && sweep.iter().any(|s| s.cones == 64));
        assert!(sweep.iter().any(|s| s.resolution == 16) && sweep.iter().any(|s| s.step < 0.0));
        assert!(sweep.iter().all(|s| s.resolution <= 256));
        assert!(sweep.iter().any(|s| s.injection_stride == 4));
        assert!(sweep.iter().any(|s| s.packed_radiance && s.structure == StructureKind::Octree));
        assert!(sweep.iter().any(|s| s.soft_shadows) && !Setting::default_frame().soft_shadows);
    }
}
