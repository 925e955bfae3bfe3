//! `voxgi reference`: the CPU ray-traced reference of an AO, direct, indirect or specular frame, for the
//! same scene, camera and conventions as `voxgi render`; with `--compare`, the error of a GPU
//! frame against it and error maps.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, ensure};
use voxgi::bench::reference_with_progress;
use voxgi::gi::RenderSettings;
use voxgi::output::{FrameFormat, read_linear_exr, write_frame};
use voxgi::passes::exposure::measure_exposure;
use voxgi::reference::{ImageError, ReferenceOutput, ReferenceSettings, compare, magma_picture};

use crate::load_scene;
use crate::view::{Exposure, PoseArgs, ViewArgs};

#[derive(clap::Args)]
pub struct ReferenceArgs {
    #[command(flatten)]
    view: ViewArgs,
    #[command(flatten)]
    pose: PoseArgs,
    #[arg(long, value_enum, default_value_t = ReferenceOutput::Ao)]
    output: ReferenceOutput,
    /// Directions per pixel for each of the two seeds (AO, indirect and specular).
    #[arg(long, default_value_t = 256)]
    samples: u32,
    /// The first of the two seeds whose images are averaged (their difference is the noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// .exr (linear float32, NaN where no geometry) or .png (tone-mapped like `render`).
    #[arg(long, default_value = "reference.exr")]
    out: PathBuf,
    /// A `voxgi render --output SAME --out FILE.exr` frame of the same view: print its error
    /// against the reference and write OUT_flip.png and OUT_error.png beside --out.
    #[arg(long)]
    compare: Option<PathBuf>,
}

pub fn run(args: ReferenceArgs) -> anyhow::Result<()> {
    let format = FrameFormat::of(&args.out)?;
    ensure!(args.samples > 0, "--samples must be at least 1");
    let (scene, _) = load_scene(args.view.scene.as_deref(), args.view.strict)?;
    let scene = args.pose.posed(scene)?;
    scene.validate()?;
    let camera = args.view.camera(&scene)?;
    let (width, height) = args.view.size;
    ensure!(width > 0 && height > 0, "--size {width}x{height} has no pixels");
    let output = args.output;
    let ao_radius =
        RenderSettings { ao_radius: args.view.ao_radius, ..Default::default() }.ao_radius_within(&scene.bounds());
    let lights = args.view.lights(&scene)?;
    let settings = ReferenceSettings {
        width,
        height,
        output,
        samples: args.samples,
        seed: args.seed,
        ao_radius: ao_radius as f32,
        sky: args.view.sky(&scene)?.sky(&lights, &scene.lights),
        bounces: args.view.reference_bounces(),
    };
    println!("device      CPU reference renderer, {} threads", rayon::current_num_threads());
    println!("scene       {} — {} triangles", scene.name, scene.triangle_count());
    let (image, noise, seconds) = reference_with_progress(&scene, &camera, &lights, &settings);
    println!("reference   {output:?} {width}x{height}, 2 × {} directions per pixel, {seconds:.2} s", args.samples);
    println!("noise       RMSE {:.5}, MAE {:.5} (from the two seeds' difference)", noise.rmse, noise.mae);
    let exposure = match args.view.exposure {
        Exposure::Auto(compensation) if output.is_light() => {
            let pixels = image.values.chunks_exact(image.channels).map(|p| [p[0], p[1], p[2]]);
            let reading = measure_exposure(pixels, compensation);
            println!("exposure    auto: {:+.2} EV", reading.ev);
            reading.ev
        }
        exposure => exposure.stops(),
    };
    let display = output.display(exposure);
    let linear: Vec<[f32; 4]> = image
        .values
        .chunks_exact(image.channels)
        .map(|p| if image.channels == 1 { [p[0], p[0], p[0], 1.0] } else { [p[0], p[1], p[2], 1.0] })
        .collect();
    let display_pixels: Vec<[u8; 4]> = linear
        .iter()
        .map(|p| if p[0].is_finite() { [0, 1, 2].map(|c| display.encode(p[c])).map(Some) } else { [None; 3] })
        .map(|[r, g, b]| [r.unwrap_or(0), g.unwrap_or(0), b.unwrap_or(0), 255])
        .collect();
    write_frame(&args.out, (width, height), image.channels, &linear, &display_pixels)?;
    println!("wrote       {} ({format:?})", args.out.display());
    if let Some(gpu_file) = &args.compare {
        let gpu = read_linear_exr(gpu_file).with_context(|| format!("reading {}", gpu_file.display()))?;
        ensure!(
            (gpu.width, gpu.height, gpu.channels) == (width, height, image.channels),
            "{}: {}x{} with {} channels, the reference is {width}x{height} with {}",
            gpu_file.display(),
            gpu.width,
            gpu.height,
            gpu.channels,
            image.channels
        );
        let error = compare(&gpu.values, &image.values, image.channels, (width, height), display);
        print_error(&error);
        write_error_maps(&args.out, (width, height), &error)?;
    }
    Ok(())
}

fn print_error(error: &ImageError) {
    let relative = error.relative_mean_error.map_or("n/a".into(), |r| format!("{:+.2} %", 100.0 * r));
    let correlation = error.correlation.map_or("n/a".into(), |c| format!("{c:.3}"));
    let relative_mae = error.relative_mae.map_or("n/a".into(), |r| format!("{r:.3}"));
    println!(
        "error       MAE {:.5} (relative {relative_mae}), RMSE {:.5}, mean {relative}, correlation {correlation}, FLIP {:.4} over {} pixels ({} seen by only one)",
        error.mae, error.rmse, error.flip, error.pixels, error.coverage_mismatch
    );
}

/// OUT_flip.png (FLIP, 0 to 1) and OUT_error.png (absolute error, 0 to its 99th percentile).
fn write_error_maps(out: &Path, (width, height): (u32, u32), error: &ImageError) -> anyhow::Result<()> {
    let mut sorted: Vec<f32> = error.error_map.iter().copied().filter(|&e| e > 0.0).collect();
    sorted.sort_by(f32::total_cmp);
    let scale = sorted.get(sorted.len() * 99 / 100).copied().unwrap_or(1.0);
    for (suffix, map, scale) in [("flip", &error.flip_map, 1.0), ("error", &error.error_map, scale)] {
        let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("reference");
        let path = out.with_file_name(format!("{stem}_{suffix}.png"));
        let picture = image::RgbImage::from_raw(width, height, magma_picture(map, scale)).context("error map size")?;
        picture.save(&path).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote       {} (0 to {scale:.4})", path.display());
    }
    Ok(())
}
