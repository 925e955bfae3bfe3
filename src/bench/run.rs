//! One benchmark run of a scene and view, as `voxgi bench` and `cargo bench --bench gi` do it:
//! the references, the per-pass table, the sweep with the reference's own error against its
//! time beside it, and the scaling curves, written as a table on stdout, JSON, CSV and plots.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use serde_json::{Value, json};

use super::path_tracing::{PathTracingFront, measure_path_tracing};
use super::plot;
use super::progress::bar;
use super::scaling::{ScalingSeries, against_resolution, against_triangles};
use super::sweep::{References, Setting, SweepRow, bounces_label, measure_setting, pareto_front};
use super::{PassTable, pass_table};
use crate::error::{Error, Result};
use crate::gi::{LightSource, RenderSettings, SPECULAR_ROUGHNESS_CUTOFF};
use crate::passes::exposure::measure_exposure;
use crate::reference::{
    RayScene, ReferenceBounces, ReferenceImage, ReferenceNoise, ReferenceOutput, ReferenceSettings, render_with_noise,
};
use crate::scene::{Camera, LightKind, Scene};
use crate::vk::Gpu;

/// What to run and where to write it.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Where the JSON, CSV and plots go.
    pub out_dir: PathBuf,
    /// Size, exposure, AO radius, lights, sky and bounces of every frame.
    pub base: RenderSettings,
    /// The diffuse reflections every reference follows (`base.bounces`, or every one).
    pub reference_bounces: ReferenceBounces,
    /// Timed frames (and rebuilds) per setting.
    pub frames: u32,
    /// Reference directions per pixel per seed.
    pub samples: u32,
    /// Time every pass of the default setting.
    pub passes: bool,
    /// The sweep's settings; empty skips it.
    pub sweep: Vec<Setting>,
    /// With the sweep, the reference's own error against its run time on the same plot (see
    /// [`super::path_tracing`]).
    pub path_tracing: bool,
    /// Scaling up to this resolution; `None` skips it.
    pub scaling_max_resolution: Option<u32>,
    /// Exact sums against the CAS running mean on the dense grid at this resolution.
    pub averaging_resolution: Option<u32>,
    /// The GPU, CPU-reference and Open3D voxelizers side by side at this resolution.
    pub peer_resolution: Option<u32>,
    /// Radiance stored as each candidate format would, against the stored RGBA16F.
    pub radiance_formats: bool,
    /// The dynamic objects' grid over the whole volume against their own region, at this
    /// resolution, for a scene with an animation; `None` skips it.
    pub dynamic_resolution: Option<u32>,
    /// Flicker over a creeping sequence (see [`super::flicker`]) at this resolution and this
    /// many frames, for a scene with an animation; `None` skips it.
    pub flicker: Option<(u32, u32)>,
    /// The flicker sequence is also drawn through the temporal filter with this blend (see
    /// [`RenderSettings::temporal_blend`]); every other study's frames stand alone.
    pub flicker_temporal_blend: Option<f32>,
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|source| Error::Io { file: path.to_owned(), source })?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The reference of `scene` lit by `lights` (the frame's own: [`LightSource::lights_on`]), its
/// noise and the seconds it took, with a progress bar over its rows.
pub fn reference_with_progress(
    scene: &Scene,
    camera: &Camera,
    lights: &LightSource,
    settings: &ReferenceSettings,
) -> (ReferenceImage, ReferenceNoise, f64) {
    let started = Instant::now();
    let rays = RayScene::new(scene);
    let progress = bar(2 * u64::from(settings.height), &format!("reference {:?}", settings.output));
    let lights = lights.lights_on(scene);
    let (image, noise) = render_with_noise(&rays, camera, &lights, settings, &|rows| progress.inc(rows));
    progress.finish_and_clear();
    (image, noise, started.elapsed().as_secs_f64())
}

/// The reference's settings for `output` of a frame of `scene` that `base` renders: the same size,
/// AO radius and sky, `samples` directions per pixel and seed, `bounces`.
pub(super) fn reference_settings(
    scene: &Scene,
    base: &RenderSettings,
    output: ReferenceOutput,
    samples: u32,
    bounces: ReferenceBounces,
) -> ReferenceSettings {
    ReferenceSettings {
        width: base.width,
        height: base.height,
        output,
        samples,
        seed: 1,
        ao_radius: base.ao_radius_within(&scene.bounds()) as f32,
        sky: base.sky.sky(&base.lights, &scene.lights),
        bounces,
    }
}

/// The reference image of `output` for the view, with its noise, timed.
fn reference(
    scene: &Scene,
    camera: &Camera,
    options: &BenchOptions,
    output: ReferenceOutput,
) -> (ReferenceImage, Value) {
    let base = &options.base;
    let settings = reference_settings(scene, base, output, options.samples, options.reference_bounces);
    let (image, noise, seconds) = reference_with_progress(scene, camera, &base.lights, &settings);
    println!(
        "reference {output:?}: {} directions per pixel × 2 seeds, {seconds:.1} s, noise RMSE {:.5} MAE {:.5}",
        options.samples, noise.rmse, noise.mae
    );
    (
        image,
        json!({ "samples_per_seed": options.samples, "seconds": seconds, "noise_rmse": noise.rmse, "noise_mae": noise.mae }),
    )
}

fn sweep_csv(device: &str, rows: &[SweepRow], fronts: &[Vec<usize>; 2]) -> String {
    let mut text = String::from(
        "device,label,resolution,structure,averaging,cones,step,offset,anisotropic,frame_ms,steady_ms,build_ms,memory_mib,\
         ao_mae,ao_rmse,ao_mean_error,ao_correlation,ao_flip,indirect_mae,indirect_relative_mae,indirect_rmse,indirect_mean_error,\
         indirect_correlation,indirect_flip,specular_relative_mae,specular_mean_error,specular_flip,direct_relative_mae,\
         direct_mean_error,direct_flip,ao_front,indirect_front\n",
    );
    let optional = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for (i, r) in rows.iter().enumerate() {
        let s = &r.setting;
        text += &format!(
            "\"{device}\",\"{}\",{},{:?},{:?},{},{},{},{},{},{},{},{:.2},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            s.label,
            s.resolution,
            s.structure,
            s.averaging,
            s.cones,
            s.step,
            s.offset,
            s.anisotropic,
            r.frame_ms,
            r.steady_ms,
            r.build_ms,
            r.memory_bytes as f64 / (1 << 20) as f64,
            r.ao.mae,
            r.ao.rmse,
            optional(r.ao.relative_mean_error),
            optional(r.ao.correlation),
            r.ao.flip,
            r.indirect.mae,
            optional(r.indirect.relative_mae),
            r.indirect.rmse,
            optional(r.indirect.relative_mean_error),
            optional(r.indirect.correlation),
            r.indirect.flip,
            optional(r.specular.and_then(|e| e.relative_mae)),
            optional(r.specular.and_then(|e| e.relative_mean_error)),
            optional(r.specular.map(|e| e.flip)),
            optional(r.direct.and_then(|e| e.relative_mae)),
            optional(r.direct.and_then(|e| e.relative_mean_error)),
            optional(r.direct.map(|e| e.flip)),
            fronts[0].contains(&i),
            fronts[1].contains(&i),
        );
    }
    text
}

fn print_sweep(rows: &[SweepRow], fronts: &[Vec<usize>; 2]) {
    println!(
        "{:<18} {:>9} {:>9} {:>9} {:>8} | {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7}",
        "setting", "frame ms", "steady", "build ms", "MiB", "AO MAE", "AO FLIP", "mean", "ind MAE", "ind FLIP", "mean"
    );
    let percent = |v: Option<f64>| v.map_or("n/a".into(), |v| format!("{:+.0}%", 100.0 * v));
    for (i, r) in rows.iter().enumerate() {
        let mark = |front: &Vec<usize>| if front.contains(&i) { "*" } else { " " };
        println!(
            "{:<18} {:>9.1} {:>9.1} {:>9.0} {:>8.1} | {:>7.4} {:>6.4}{} {:>7} | {:>7.4} {:>6.4}{} {:>7}",
            r.setting.label,
            r.frame_ms,
            r.steady_ms,
            r.build_ms,
            r.memory_bytes as f64 / (1 << 20) as f64,
            r.ao.mae,
            r.ao.flip,
            mark(&fronts[0]),
            percent(r.ao.relative_mean_error),
            r.indirect.mae,
            r.indirect.flip,
            mark(&fronts[1]),
            percent(r.indirect.relative_mean_error),
        );
        for warning in &r.warnings {
            println!("  warning: {warning}");
        }
    }
    println!("* on the Pareto front of FLIP against the steady frame's time (lights unchanged)");
    if rows.iter().any(|r| r.direct.is_some()) {
        println!(
            "{:<18} {:>9} | {:>7} {:>7} {:>7}  (direct light, lights with a size)",
            "setting", "steady", "rel MAE", "FLIP", "mean"
        );
        for r in rows.iter().filter(|r| r.setting.soft_shadows || r.setting.label == "default") {
            let Some(direct) = r.direct else { continue };
            let relative = direct.relative_mae.map_or("n/a".into(), |v| format!("{v:.4}"));
            println!(
                "{:<18} {:>9.1} | {:>7} {:>7.4} {:>7}",
                r.setting.label,
                r.steady_ms,
                relative,
                direct.flip,
                percent(direct.relative_mean_error)
            );
        }
    }
}

/// The frame's lights and sky in words, for the report: "the lamp (point) and no sky".
fn light_description(scene: &Scene, base: &RenderSettings, reference_bounces: ReferenceBounces) -> String {
    let lights: Vec<String> = base
        .lights
        .lights_on(scene)
        .iter()
        .map(|light| match light.kind {
            LightKind::Directional => {
                let d = light.direction;
                format!("'{}' (sun along {:.2},{:.2},{:.2})", light.name, d.x, d.y, d.z)
            }
            LightKind::Point => format!("'{}' (point)", light.name),
            LightKind::Spot { .. } => format!("'{}' (spot)", light.name),
        })
        .collect();
    let lights = if lights.is_empty() { "no lights".to_string() } else { lights.join(", ") };
    let sky = match base.sky.sky(&base.lights, &scene.lights) {
        Some(sky) => format!("the {} at {}", sky.map.name, sky.intensity),
        None => "no sky".to_string(),
    };
    let bounces = match (base.bounces, reference_bounces) {
        (1, ReferenceBounces::Count(1)) => String::new(),
        (gpu, ReferenceBounces::Count(reference)) if gpu == reference => format!(", {}", bounces_label(gpu)),
        (gpu, ReferenceBounces::Count(reference)) => format!(", {} (the reference {reference})", bounces_label(gpu)),
        (gpu, ReferenceBounces::All) => format!(", {} (the reference every one)", bounces_label(gpu)),
    };
    format!("{lights} and {sky}{bounces}")
}

/// The reference's error against its run time for AO, indirect light and, on a glossy scene,
/// specular light, with the speed-up at the default row's error, printed.
fn path_tracing_fronts(
    scene: &Scene,
    camera: &Camera,
    options: &BenchOptions,
    rows: &[SweepRow],
    exposure: f32,
    glossy: bool,
) -> Vec<PathTracingFront> {
    let rays = RayScene::new(scene);
    let lights = options.base.lights.lights_on(scene);
    let default = rows.iter().find(|r| r.setting.label == "default");
    let mut outputs = vec![ReferenceOutput::Ao, ReferenceOutput::Indirect];
    if glossy {
        outputs.push(ReferenceOutput::Specular);
    }
    let fronts: Vec<PathTracingFront> = outputs
        .into_iter()
        .map(|output| {
            let settings = reference_settings(scene, &options.base, output, 1, options.reference_bounces);
            measure_path_tracing(&rays, camera, &lights, &settings, exposure, default)
        })
        .collect();
    for front in &fronts {
        let points: Vec<String> = front
            .points
            .iter()
            .map(|p| format!("{} dirs {:.2} s FLIP {:.4}", p.samples, p.seconds, p.error.flip))
            .collect();
        println!(
            "path tracing {:?}: {}; speed-up at the default's FLIP {:?}",
            front.output,
            points.join(", "),
            front.speed_up
        );
    }
    fronts
}

/// Runs what `options` asks for on `scene` seen by `camera` and writes it to `options.out_dir`.
pub fn run_bench(gpu: &Arc<Gpu>, scene: &Scene, camera: &Camera, options: &BenchOptions) -> Result<Value> {
    // Every setting's display is scored at one exposure: with auto exposure, the one measured
    // from the reference's indirect light; the timed frames measure none.
    let auto_exposure = options.base.auto_exposure;
    let options =
        &BenchOptions { base: RenderSettings { auto_exposure: false, ..options.base.clone() }, ..options.clone() };
    std::fs::create_dir_all(&options.out_dir).map_err(|source| Error::Io { file: options.out_dir.clone(), source })?;
    let device = gpu.device_name();
    let measure = if gpu.is_software() { "host wall clock, each pass submitted alone" } else { "GPU timestamps" };
    println!("device: {device}; times by {measure}");
    let mut report = json!({
        "device": device, "time_measure": measure, "scene": scene.name, "triangles": scene.triangle_count(),
        "camera": { "position": camera.position.to_array(), "forward": camera.forward.to_array(), "fov_y_degrees": camera.fov_y.to_degrees(), "orthographic_half_height": camera.orthographic },
        "width": options.base.width, "height": options.base.height, "frames": options.frames,
        "light": light_description(scene, &options.base, options.reference_bounces),
    });
    if let (Value::Object(report), Value::Object(provenance)) = (&mut report, super::provenance::provenance()) {
        report.extend(provenance);
    }
    if options.passes {
        let default = Setting::default_frame();
        let render = default.render_settings(&options.base);
        let (table, _): (PassTable, _) =
            pass_table(gpu, scene, &default.voxels(&render), camera, &render, options.frames)?;
        table.print();
        write(&options.out_dir.join("passes.csv"), &table.csv())?;
        report["passes"] = table.json();
    }
    if !options.sweep.is_empty() {
        let (ao, ao_info) = reference(scene, camera, options, ReferenceOutput::Ao);
        let (indirect, indirect_info) = reference(scene, camera, options, ReferenceOutput::Indirect);
        let glossy = scene.min_roughness() < SPECULAR_ROUGHNESS_CUTOFF;
        let (specular, specular_info) = if glossy {
            let (image, info) = reference(scene, camera, options, ReferenceOutput::Specular);
            (Some(image), info)
        } else {
            (None, Value::Null)
        };
        // Soft shadows change the direct light alone, and only that of lights with a size.
        let sized = options.base.lights.lights_on(scene).iter().any(|light| light.size > 0.0);
        let (direct, direct_info) = if sized {
            let (image, info) = reference(scene, camera, options, ReferenceOutput::Direct);
            (Some(image), info)
        } else {
            (None, Value::Null)
        };
        let (ao_falloff, ao_falloff_info) = if options.sweep.iter().any(|s| s.ao_falloff) {
            let (image, info) = reference(scene, camera, options, ReferenceOutput::AoFalloff);
            (Some(image), info)
        } else {
            (None, Value::Null)
        };
        report["reference"] = json!({
            "ao": ao_info, "ao_falloff": ao_falloff_info, "indirect": indirect_info, "specular": specular_info,
            "direct": direct_info,
        });
        let exposure = if auto_exposure {
            let pixels = indirect.values.chunks_exact(indirect.channels).map(|p| [p[0], p[1], p[2]]);
            measure_exposure(pixels, options.base.exposure).ev
        } else {
            options.base.exposure
        };
        report["exposure_ev"] = json!(exposure);
        let references = References { ao, ao_falloff, indirect, specular, direct, exposure };
        let progress = bar(options.sweep.len() as u64, "sweep");
        let mut rows = Vec::new();
        let mut failures = Vec::new();
        for setting in &options.sweep {
            if setting.soft_shadows && !sized {
                let why = "no light has a size (--sun-angle, --light-radius): the frame is the default's";
                failures.push(json!({ "setting": setting.label, "error": why }));
                progress.inc(1);
                continue;
            }
            progress.set_message(setting.label.clone());
            match measure_setting(gpu, scene, camera, &options.base, setting, &references, options.frames) {
                Ok(row) => rows.push(row),
                Err(e) => failures.push(json!({ "setting": setting.label, "error": e.to_string() })),
            }
            progress.inc(1);
        }
        progress.finish_and_clear();
        let fronts = [
            // AO with distance falloff is another quantity: it is not on the AO front.
            pareto_front(
                &rows
                    .iter()
                    .map(|r| (r.steady_ms, if r.setting.ao_falloff { f64::INFINITY } else { r.ao.flip }))
                    .collect::<Vec<_>>(),
            ),
            pareto_front(&rows.iter().map(|r| (r.steady_ms, r.indirect.flip)).collect::<Vec<_>>()),
        ];
        print_sweep(&rows, &fronts);
        for failure in &failures {
            println!("not measured: {} ({})", failure["setting"], failure["error"]);
        }
        write(&options.out_dir.join("sweep.csv"), &sweep_csv(&device, &rows, &fronts))?;
        let path_tracing = if options.path_tracing {
            path_tracing_fronts(scene, camera, options, &rows, exposure, glossy)
        } else {
            Vec::new()
        };
        let time_label = if gpu.is_software() { "host wall clock, software device" } else { "GPU timestamps" };
        let plot_file = options.out_dir.join("error_vs_time.png");
        plot::error_against_time(
            &plot_file,
            &format!(
                "{}, {}x{}: error against frame time on {device}",
                scene.name, options.base.width, options.base.height
            ),
            &rows,
            &path_tracing,
            time_label,
        )?;
        println!("wrote {}", plot_file.display());
        report["sweep"] = Value::Array(rows.iter().map(SweepRow::json).collect());
        if options.path_tracing {
            report["path_tracing"] = Value::Array(path_tracing.iter().map(PathTracingFront::json).collect());
        }
        report["sweep_failures"] = Value::Array(failures);
    }
    if let Some(max_resolution) = options.scaling_max_resolution {
        let progress = bar(0, "scaling");
        let (time, memory, stopped) =
            against_resolution(gpu, scene, max_resolution, options.frames, |m| progress.set_message(m.to_owned()))?;
        let triangles = against_triangles(gpu, 128, options.frames, |m| progress.set_message(m.to_owned()))?;
        progress.finish_and_clear();
        let series: Vec<ScalingSeries> = vec![time, memory, triangles];
        for s in &series {
            s.print();
        }
        if let Some(reason) = &stopped {
            println!("resolution scaling stopped at {reason}");
        }
        let plot_file = options.out_dir.join("scaling.png");
        plot::scaling(&plot_file, &format!("{}: build cost on {device}", scene.name), &series)?;
        println!("wrote {}", plot_file.display());
        report["scaling"] =
            json!({ "series": series.iter().map(ScalingSeries::json).collect::<Vec<_>>(), "stopped": stopped });
    }
    if let Some(resolution) = options.averaging_resolution {
        let comparison = super::compare_averaging(gpu, scene, resolution, options.frames)?;
        comparison.print();
        report["averaging"] = comparison.json();
    }
    if let Some(resolution) = options.peer_resolution {
        let comparison =
            super::compare_with_peers(gpu, scene, resolution, options.frames, &options.out_dir.join("peer"))?;
        comparison.print();
        report["peer"] = comparison.json();
    }
    if options.radiance_formats {
        let study = super::compare_radiance_formats(gpu, scene, camera, &options.base)?;
        study.print();
        report["radiance_formats"] = study.json();
    }
    if let Some(resolution) = options.dynamic_resolution {
        match super::compare_dynamic_grids(gpu, scene, camera, &options.base, resolution, options.frames)? {
            Some(study) => {
                study.print();
                report["dynamic"] = study.json();
            }
            None => println!("dynamic objects: skipped ('{}' has no animation to move them)", scene.name),
        }
    }
    if let Some((resolution, frames)) = options.flicker {
        let sizes = (resolution, frames, options.samples);
        let base = RenderSettings { temporal_blend: options.flicker_temporal_blend, ..options.base.clone() };
        match super::measure_flicker(gpu, scene, camera, &base, sizes)? {
            Some(study) => {
                study.print();
                report["flicker"] = study.json();
            }
            None => println!("flicker: skipped ('{}' has no animation to move its objects)", scene.name),
        }
    }
    let text = serde_json::to_string_pretty(&report).map_err(|e| Error::InvalidArgument(e.to_string()))?;
    write(&options.out_dir.join("bench.json"), &text)?;
    Ok(report)
}
