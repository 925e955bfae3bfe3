//! Flicker: how much the frame changes from one frame to the next against how much the
//! ray-traced reference of the same frames changes. Over a sequence in which the camera creeps
//! sideways, the first point or spot light slides and the dynamic objects move along the scene's
//! first animation, each by `CREEP_VOXELS` of a leaf voxel per frame, both renderers draw AO and
//! the indirect light of every frame; a frame's change is the mean |frame − previous frame| over
//! the pixels every image sees, relative to the reference's mean there. Change the reference does
//! not have is boiling or popping: the study reports the ratio of voxgi's change to the
//! reference's, summed over the sequence and at its worst frame, and the mean |Δvoxgi − Δreference|
//! (the part of voxgi's change that is not the scene's). The last frame is then drawn again with
//! nothing moved, where any change at all is flicker. The reference's own change includes its
//! sampling noise, which differs from frame to frame as the scene moves; the study gives that
//! noise beside it.

use std::sync::Arc;

use glam::Vec3;
use serde_json::{Value, json};

use super::run::reference_settings;
use crate::error::{Error, Result};
use crate::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene,
    VoxelSettings,
};
use crate::reference::{RayScene, ReferenceBounces, ReferenceOutput, render_with_noise};
use crate::scene::{Animation, Camera, LightKind, Scene};
use crate::vk::{Gpu, Profiler, record_and_wait};

/// How far the camera, the light and the dynamic objects move each frame, in leaf voxels: a
/// quarter voxel, the creep at which voxelized motion turns from smooth to stepwise.
pub const CREEP_VOXELS: f64 = 0.25;

/// Poses sampled for the swept bounds and the objects' width.
const SWEEP_SAMPLES: u32 = 64;

/// Animation time over which the objects' speed is taken, seconds.
const SPEED_INTERVAL: f32 = 0.01;

/// The outputs whose change is measured.
const OUTPUTS: [(Output, ReferenceOutput, &str); 2] =
    [(Output::Indirect, ReferenceOutput::Indirect, "indirect"), (Output::Ao, ReferenceOutput::Ao, "AO")];

/// One output's change over the sequence, as one variant of the frame drew it.
#[derive(Clone, Debug)]
pub struct OutputFlicker {
    /// "indirect" or "AO".
    pub output: &'static str,
    /// "unfiltered", or the temporal filter's "temporal blend B".
    pub variant: String,
    /// voxgi's change of each frame from the one before (frames 1..), relative to the
    /// reference's mean.
    pub change: Vec<f64>,
    /// The reference's change of the same frames.
    pub reference_change: Vec<f64>,
    /// Mean |Δvoxgi − Δreference| of each frame, relative to the reference's mean.
    pub excess: Vec<f64>,
    /// The reference's estimated noise (mean absolute error of one frame) relative to its mean:
    /// about √2 times this of its change is noise.
    pub reference_noise: f64,
    /// voxgi's change when the last frame is drawn again with nothing moved (0: bit-identical).
    pub still_change: f64,
    /// Mean |voxgi − reference| of each frame, relative to the reference's mean: what a
    /// temporal filter's lag costs in accuracy.
    pub error: Vec<f64>,
}

impl OutputFlicker {
    /// Σ voxgi's change / Σ the reference's.
    pub fn ratio(&self) -> f64 {
        self.change.iter().sum::<f64>() / self.reference_change.iter().sum::<f64>().max(1e-30)
    }

    /// The largest frame's voxgi change / the reference's change of that frame.
    pub fn worst_ratio(&self) -> f64 {
        self.change.iter().zip(&self.reference_change).map(|(a, b)| a / b.max(1e-30)).fold(0.0, f64::max)
    }

    /// The mean of [`OutputFlicker::excess`].
    pub fn mean_excess(&self) -> f64 {
        self.excess.iter().sum::<f64>() / self.excess.len().max(1) as f64
    }

    /// The mean of [`OutputFlicker::error`].
    pub fn mean_error(&self) -> f64 {
        self.error.iter().sum::<f64>() / self.error.len().max(1) as f64
    }
}

/// What [`measure_flicker`] measured.
#[derive(Clone, Debug)]
pub struct FlickerStudy {
    /// The static grid's resolution.
    pub resolution: u32,
    /// Frames drawn (changes measured: one fewer).
    pub frames: u32,
    /// Animation time between frames, seconds.
    pub seconds_per_frame: f32,
    /// The light that slides, if any point or spot light does.
    pub moving_light: Option<String>,
    /// Indirect light and AO, unfiltered, then (where the settings blend frames) through the
    /// temporal filter.
    pub outputs: Vec<OutputFlicker>,
}

/// The sequence of the module documentation on `scene` (its first animation drives the dynamic
/// objects) seen from `camera` with `base`'s lights, sky and size, at `resolution`, `frames`
/// frames, the reference taking `samples` directions per pixel and seed; voxgi's frames drawn
/// unfiltered and, where `base` has a temporal blend, through the temporal filter too (each
/// variant and output with targets, and so a history, of its own). `None` where the scene has
/// no animation.
pub fn measure_flicker(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    camera: &Camera,
    base: &RenderSettings,
    (resolution, frames, samples): (u32, u32, u32),
) -> Result<Option<FlickerStudy>> {
    let Some(animation) = scene.animations.first() else { return Ok(None) };
    if frames < 2 {
        return Err(Error::InvalidArgument(format!("flicker: {frames} frames make no change to measure")));
    }
    let (fixed, moving) = scene.split_dynamic(&[], Some(animation))?;
    let mut bounds = fixed.bounds();
    bounds.include(&moving.swept_bounds(Some(animation), SWEEP_SAMPLES));
    let builders = VoxelBuilders::new(gpu)?;
    let settings = VoxelSettings { resolution, leaf_surfaces: base.needs_leaf_surfaces(), ..Default::default() };
    let width = moving.placed_width(Some(animation), SWEEP_SAMPLES);
    let mut voxel_scene = VoxelScene::build_with_dynamic(gpu, &builders, &fixed, &moving, &bounds, width, &settings)?;
    let step = CREEP_VOXELS * voxel_scene.grid.voxel_size;
    let seconds_per_frame = seconds_per_step(&moving, animation, step as f32);
    let lights = base.lights.lights_on(scene);
    let moving_light = lights.iter().position(|l| l.kind != LightKind::Directional);
    let right = camera.forward.cross(camera.up).normalize_or_zero();
    let renderer = GiRenderer::new(gpu)?;
    let mut profiler = Profiler::new(gpu)?;
    let mut lighting = SceneLighting::default();
    let unfiltered = RenderSettings { temporal_blend: None, ..base.clone() };
    let mut variants = vec![("unfiltered".to_string(), unfiltered)];
    variants.extend(base.temporal_blend.map(|blend| (format!("temporal blend {blend}"), base.clone())));
    let mut targets = Vec::new();
    for _ in 0..variants.len() * OUTPUTS.len() {
        targets.push(FrameTargets::new(gpu)?);
    }
    // Frame k: the animation time, the camera and the lights, each moved k steps.
    let frame_at = |k: u32| {
        let offset = (step * f64::from(k)) as f32;
        let mut frame_lights = lights.clone();
        if let Some(i) = moving_light {
            frame_lights[i].position += Vec3::X * offset;
        }
        (
            k as f32 * seconds_per_frame,
            Camera { position: camera.position + right * offset, ..camera.clone() },
            frame_lights,
        )
    };
    // voxgi's images of frame k, one value per pixel, per variant and output.
    let mut draw = |k: u32| -> Result<Vec<Vec<f32>>> {
        let (time, frame_camera, frame_lights) = frame_at(k);
        if let Some(dynamic) = voxel_scene.dynamic.as_mut() {
            dynamic.place(&moving.pose(Some(animation), time))?;
        }
        let mut images = Vec::new();
        let drawn =
            variants.iter().flat_map(|(_, settings)| OUTPUTS.iter().map(move |(output, ..)| (settings, *output)));
        for ((settings, output), targets) in drawn.zip(&mut targets) {
            let render =
                RenderSettings { output, lights: LightSource::Custom(frame_lights.clone()), ..settings.clone() };
            record_and_wait(gpu, &mut profiler, |list| {
                renderer.record_frame(list, &voxel_scene, &mut lighting, targets, &frame_camera, &render)
            })?;
            images.push(values(&targets.read_linear()?, output));
        }
        Ok(images)
    };
    let mut images: Vec<FrameImages> = Vec::new();
    let mut noise = [0.0f64; OUTPUTS.len()];
    for k in 0..frames {
        let gpu_images = draw(k)?;
        let (time, frame_camera, frame_lights) = frame_at(k);
        let posed = posed_scene(scene, animation, time);
        let rays = RayScene::new(&posed);
        let mut reference_images = Vec::new();
        for (o, (_, output, _)) in OUTPUTS.iter().enumerate() {
            let bounces = ReferenceBounces::Count(base.bounces);
            let reference = reference_settings(scene, base, *output, samples, bounces);
            let (image, image_noise) = render_with_noise(&rays, &frame_camera, &frame_lights, &reference, &|_| {});
            let reference_values = luminance(&image.values, image.channels);
            noise[o] += image_noise.mae / mean_abs(&reference_values).max(1e-30) / f64::from(frames);
            reference_images.push(reference_values);
        }
        images.push(FrameImages { voxgi: gpu_images, reference: reference_images });
    }
    // The last frame drawn again, nothing moved.
    let again = draw(frames - 1)?;
    let FrameImages { voxgi: last, reference: last_reference } = images.last().expect("at least two frames");
    let mut outputs = Vec::new();
    for (v, (variant, _)) in variants.iter().enumerate() {
        for (o, (_, _, name)) in OUTPUTS.iter().enumerate() {
            let drawn = v * OUTPUTS.len() + o;
            let (mut change, mut reference_change, mut excess) = (Vec::new(), Vec::new(), Vec::new());
            for pair in images.windows(2) {
                let (gpu_before, reference_before) = (&pair[0].voxgi[drawn], &pair[0].reference[o]);
                let (gpu_now, reference_now) = (&pair[1].voxgi[drawn], &pair[1].reference[o]);
                let seen = seen_everywhere(&[gpu_before, reference_before, gpu_now, reference_now]);
                let relative = |difference: &dyn Fn(usize) -> f32| relative_mean(&seen, reference_now, difference);
                change.push(relative(&|i| gpu_now[i] - gpu_before[i]));
                reference_change.push(relative(&|i| reference_now[i] - reference_before[i]));
                excess.push(relative(&|i| (gpu_now[i] - gpu_before[i]) - (reference_now[i] - reference_before[i])));
            }
            let error = images
                .iter()
                .map(|frame| {
                    let (gpu, reference) = (&frame.voxgi[drawn], &frame.reference[o]);
                    let seen = seen_everywhere(&[gpu, reference]);
                    relative_mean(&seen, reference, &|i| gpu[i] - reference[i])
                })
                .collect();
            let (drawn_last, reference) = (&last[drawn], &last_reference[o]);
            let seen = seen_everywhere(&[&again[drawn], drawn_last, reference]);
            let still_change = relative_mean(&seen, reference, &|i| again[drawn][i] - drawn_last[i]);
            let reference_noise = noise[o];
            let variant = variant.clone();
            outputs.push(OutputFlicker {
                output: name,
                variant,
                change,
                reference_change,
                excess,
                reference_noise,
                still_change,
                error,
            });
        }
    }
    Ok(Some(FlickerStudy {
        resolution,
        frames,
        seconds_per_frame,
        moving_light: moving_light.map(|i| lights[i].name.clone()),
        outputs,
    }))
}

/// One frame of the sequence: voxgi's images (per variant, then output) and the reference's
/// (per output), one value per pixel.
struct FrameImages {
    voxgi: Vec<Vec<f32>>,
    reference: Vec<Vec<f32>>,
}

/// The animation time in which the dynamic objects' first instance moves `distance` (world
/// units), from its speed at the start; 0 where it does not move.
fn seconds_per_step(moving: &Scene, animation: &Animation, distance: f32) -> f32 {
    let at = |time: f32| moving.pose(Some(animation), time).first().map_or(Vec3::ZERO, |m| m.w_axis.truncate());
    let speed = at(SPEED_INTERVAL).distance(at(0.0)) / SPEED_INTERVAL;
    if speed > 0.0 { distance / speed } else { 0.0 }
}

/// `scene` with its instances where `animation` puts them at `time`.
fn posed_scene(scene: &Scene, animation: &Animation, time: f32) -> Scene {
    let mut posed = scene.clone();
    for (instance, transform) in posed.instances.iter_mut().zip(scene.pose(Some(animation), time)) {
        instance.transform = transform;
    }
    posed
}

/// One value per pixel of the frame's linear output: AO, or the mean of the colour.
fn values(linear: &[[f32; 4]], output: Output) -> Vec<f32> {
    linear.iter().map(|p| if output.channels() == 1 { p[0] } else { (p[0] + p[1] + p[2]) / 3.0 }).collect()
}

/// One value per pixel of `channels`-valued `values`: the value, or the mean of the colour.
fn luminance(values: &[f32], channels: usize) -> Vec<f32> {
    values.chunks_exact(channels).map(|p| p.iter().sum::<f32>() / channels as f32).collect()
}

fn mean_abs(values: &[f32]) -> f64 {
    let finite: Vec<f64> = values.iter().filter(|v| v.is_finite()).map(|v| f64::from(v.abs())).collect();
    finite.iter().sum::<f64>() / finite.len().max(1) as f64
}

/// The pixels every image sees (finite).
fn seen_everywhere(images: &[&[f32]]) -> Vec<usize> {
    (0..images[0].len()).filter(|&i| images.iter().all(|image| image[i].is_finite())).collect()
}

/// Mean |`difference`| over the pixels `seen`, relative to `reference`'s mean there.
fn relative_mean(seen: &[usize], reference: &[f32], difference: &dyn Fn(usize) -> f32) -> f64 {
    let level = seen.iter().map(|&i| f64::from(reference[i].abs())).sum::<f64>().max(1e-30);
    seen.iter().map(|&i| f64::from(difference(i).abs())).sum::<f64>() / level
}

impl FlickerStudy {
    /// Prints it as a table on stdout.
    pub fn print(&self) {
        println!(
            "flicker at {}^3 over {} frames ({} voxel a frame: camera, {}, dynamic objects {:.4} s of animation):",
            self.resolution,
            self.frames,
            CREEP_VOXELS,
            self.moving_light.as_deref().map_or("no light".to_string(), |l| format!("light '{l}'")),
            self.seconds_per_frame
        );
        println!(
            "  {:<22} {:<9} {:>12} {:>14} {:>7} {:>7} {:>12} {:>16} {:>13} {:>9}",
            "variant",
            "output",
            "voxgi change",
            "reference's",
            "ratio",
            "worst",
            "excess",
            "reference noise",
            "still change",
            "error"
        );
        for o in &self.outputs {
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
            println!(
                "  {:<22} {:<9} {:>12.5} {:>14.5} {:>7.2} {:>7.2} {:>12.5} {:>16.5} {:>13.2e} {:>9.4}",
                o.variant,
                o.output,
                mean(&o.change),
                mean(&o.reference_change),
                o.ratio(),
                o.worst_ratio(),
                o.mean_excess(),
                o.reference_noise,
                o.still_change,
                o.mean_error()
            );
        }
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        let outputs: Vec<Value> = self
            .outputs
            .iter()
            .map(|o| {
                json!({
                    "output": o.output, "variant": o.variant, "change": o.change,
                    "reference_change": o.reference_change, "excess": o.excess, "ratio": o.ratio(),
                    "worst_ratio": o.worst_ratio(), "reference_noise": o.reference_noise,
                    "still_change": o.still_change, "error": o.error, "mean_error": o.mean_error(),
                })
            })
            .collect();
        json!({
            "resolution": self.resolution, "frames": self.frames, "creep_voxels": CREEP_VOXELS,
            "seconds_per_frame": self.seconds_per_frame, "moving_light": self.moving_light, "outputs": outputs,
        })
    }
}
