//! `voxgi render`: one frame of voxel cone-traced GI to a PNG or EXR, with the device, the
//! settings and a per-pass GPU timing table (skipped passes shown with the reason).

use std::path::PathBuf;

use anyhow::Context as _;
use voxgi::gi::{RenderSettings, VoxelSettings};
use voxgi::runner::{RenderReport, run_render};
use voxgi::vk::{Context, ContextOptions, PassRecord, PassTiming};

use crate::load_scene;
use crate::view::{GiArgs, PoseArgs, ViewArgs};

#[derive(clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    view: ViewArgs,
    #[command(flatten)]
    pose: PoseArgs,
    #[command(flatten)]
    gi: GiArgs,
    /// .png (8-bit sRGB) or .exr (linear float32).
    #[arg(long, default_value = "render.png")]
    out: PathBuf,
    /// Pick the cone and voxel settings from a `voxgi bench` JSON (--bench): the least error
    /// whose frame (lights changed) fits this many milliseconds. Overrides --res, --structure,
    /// --cones, --step, --cone-offset, --isotropic, --no-lit-side-lobes, --unclipped-kernels,
    /// --fixed-cones and --ao-falloff (settings with AO falloff are not chosen: they measure
    /// another AO).
    #[arg(long, requires = "bench")]
    budget_ms: Option<f64>,
    /// The bench.json of this scene and view that --budget-ms picks from.
    #[arg(long, requires = "budget_ms")]
    bench: Option<PathBuf>,
    /// Timed frames after the warm-up (each refreshes the lights, so every pass is timed).
    #[arg(long, default_value_t = 3)]
    runs: u32,
    /// Enable the Khronos validation layer and fail on any error it reports.
    #[arg(long)]
    validate: bool,
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    voxgi::output::FrameFormat::of(&args.out)?;
    // Checked before the frame is rendered, not when it is written.
    if let Some(folder) = args.out.parent().filter(|folder| !folder.as_os_str().is_empty() && !folder.is_dir()) {
        anyhow::bail!("--out {}: the folder {} does not exist", args.out.display(), folder.display());
    }
    let (scene, load_seconds) = load_scene(args.view.scene.as_deref(), args.view.strict)?;
    let scene = args.pose.posed(scene)?;
    let camera = args.view.camera(&scene)?;
    let mut settings = RenderSettings {
        lights: args.view.lights(&scene)?,
        sky: args.view.sky(&scene)?,
        ..args.gi.settings(&args.view)?
    };
    let mut voxel_settings = args.gi.voxel_settings(&args.view);
    if let (Some(budget), Some(file)) = (args.budget_ms, &args.bench) {
        let text = std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
        let sweep: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("{}: not JSON", file.display()))?;
        let choice = voxgi::bench::choose(&sweep, &file.display().to_string(), budget)?;
        println!(
            "budget      {budget} ms: '{}' (frame {:.1} ms, mean FLIP of AO and indirect {:.4}): the least error of the {} of {} settings in {} that fit, measured on {} ({})",
            choice.setting.label,
            choice.frame_ms,
            choice.score,
            choice.fitting,
            choice.candidates,
            file.display(),
            choice.device,
            choice.scene
        );
        if choice.scene != scene.name {
            eprintln!("warning: {} was measured on scene '{}', not '{}'", file.display(), choice.scene, scene.name);
        }
        settings = choice.setting.render_settings(&settings);
        voxel_settings = VoxelSettings { mode: voxel_settings.mode, ..choice.setting.voxels(&settings) };
    }
    let (settings, warnings) = settings.clamped();
    for warning in warnings {
        eprintln!("warning: {warning}");
    }
    let context = Context::new(&ContextOptions { validation: args.validate, ..Default::default() })
        .context("setting up Vulkan")?;
    let gpu = context.gpu();
    println!("device      {}", gpu.device_name());
    println!(
        "scene       {} — {} triangles, {} materials, {} lights, {} cameras (loaded in {load_seconds:.2} s)",
        scene.name,
        scene.triangle_count(),
        scene.materials.len(),
        scene.lights.len(),
        scene.cameras.len(),
    );
    let lens = match camera.orthographic {
        Some(half_height) => format!("orthographic, half height {half_height}"),
        None => format!("fov-y {:.1}°", camera.fov_y.to_degrees()),
    };
    println!(
        "camera      {} at ({:.3}, {:.3}, {:.3}) looking ({:.3}, {:.3}, {:.3}), {lens}",
        camera.name,
        camera.position.x,
        camera.position.y,
        camera.position.z,
        camera.forward.x,
        camera.forward.y,
        camera.forward.z,
    );
    println!(
        "settings    {}x{} {:?}, {}^3 {:?}, {} cones, offset {} voxels, step {}, {}, exposure {}{:+} EV, shadow maps {}^2",
        settings.width,
        settings.height,
        settings.output,
        voxel_settings.resolution,
        voxel_settings.structure,
        settings.cones,
        settings.cone_offset,
        settings.step,
        voxgi::bench::bounces_label(settings.bounces),
        if settings.auto_exposure { "auto " } else { "" },
        settings.exposure,
        settings.shadow_map_size
    );
    let report = run_render(gpu, &scene, &voxel_settings, &camera, &settings, args.runs)?;
    print_report(&report);
    if let Some(reading) = report.exposure {
        println!(
            "exposure    auto: {:+.2} EV (the weighed pixels' mean log2 luminance {:.2}, over {} pixels that see geometry)",
            reading.ev, reading.mean_log2_luminance, reading.pixels
        );
    }
    voxgi::output::write_frame(
        &args.out,
        (report.width, report.height),
        settings.output.channels(),
        &report.linear,
        &report.display,
    )?;
    println!("wrote       {}", args.out.display());
    if args.validate {
        anyhow::ensure!(context.validation().errors() == 0, "the validation layer reported errors");
    }
    Ok(())
}

fn print_report(report: &RenderReport) {
    let mib = |bytes: u64| bytes as f64 / (1 << 20) as f64;
    let build_ms: f64 = report.build_timings.iter().map(|t| t.milliseconds).sum();
    println!(
        "build       {:.2} s host wall clock, {build_ms:.1} ms GPU ({} passes: voxelization and structure, once per scene)",
        report.build_seconds,
        report.build_timings.len()
    );
    println!(
        "memory      structure {:.1} MiB, light maps + radiance {:.1} MiB, frame {:.1} MiB",
        mib(report.structure_bytes),
        mib(report.lighting_bytes),
        mib(report.frame_bytes)
    );
    if let Some(stats) = report.inject {
        println!(
            "injection   {} texels saw a surface; {} outside the voxel volume and {} without a voxel were skipped",
            stats.texels, stats.outside_volume, stats.missed_voxel
        );
    }
    println!(
        "time per frame, ms (median of {} frames with the lights refreshed; GPU by timestamps, host by submitting each pass alone):",
        report.runs
    );
    print_passes(&report.passes, &report.timings, &report.host_timings);
    let steady: Vec<&str> =
        report.steady_passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.as_str()).collect();
    println!("with the camera and lights unchanged a frame runs: {}", steady.join(", "));
}

/// One row per pass in order; passes repeated per level or per light view are summed into one
/// row, skipped passes are shown with their reason.
fn print_passes(passes: &[PassRecord], timings: &[PassTiming], host: &[PassTiming]) {
    struct Row {
        name: String,
        gpu: f64,
        host: f64,
        count: u32,
        skipped: Option<String>,
    }
    let mut rows: Vec<Row> = Vec::new();
    let (mut timed, mut host_timed) = (timings.iter(), host.iter());
    for pass in passes {
        let name = group_name(&pass.name);
        let (gpu, host) = if pass.skipped.is_none() {
            (timed.next().map_or(0.0, |t| t.milliseconds), host_timed.next().map_or(0.0, |t| t.milliseconds))
        } else {
            (0.0, 0.0)
        };
        match rows.iter_mut().find(|row| row.name == name && row.skipped.is_none() && pass.skipped.is_none()) {
            Some(row) => {
                row.gpu += gpu;
                row.host += host;
                row.count += 1;
            }
            None => rows.push(Row { name, gpu, host, count: 1, skipped: pass.skipped.clone() }),
        }
    }
    println!("  {:<40} {:>10} {:>10}", "pass", "GPU", "host");
    for row in &rows {
        match &row.skipped {
            Some(reason) => println!("  {:<40} {:>21}  ({reason})", row.name, "skipped"),
            None => {
                let times = if row.count > 1 { format!("  ({} passes)", row.count) } else { String::new() };
                println!("  {:<40} {:>10.3} {:>10.3}{times}", row.name, row.gpu, row.host);
            }
        }
    }
    let total = |f: fn(&Row) -> f64| rows.iter().filter(|r| r.skipped.is_none()).map(f).sum::<f64>();
    println!("  {:<40} {:>10.3} {:>10.3}", "total", total(|r| r.gpu), total(|r| r.host));
}

/// "radiance L3: mip" → "radiance: mip"; "inject light 0 view 4" → "inject light 0".
pub fn group_name(name: &str) -> String {
    let words: Vec<&str> = name.split(' ').collect();
    let mut kept = Vec::new();
    let mut skip_next = false;
    for (i, word) in words.iter().enumerate() {
        if skip_next {
            skip_next = false;
            continue;
        }
        if *word == "view" && i + 1 < words.len() {
            skip_next = true;
            continue;
        }
        let level = word.strip_prefix('L').and_then(|rest| rest.strip_suffix(':'));
        if level.is_some_and(|l| !l.is_empty() && l.bytes().all(|b| b.is_ascii_digit())) {
            if let Some(last) = kept.last_mut() {
                *last = format!("{last}:");
            }
            continue;
        }
        kept.push(word.to_string());
    }
    kept.join(" ")
}
