//! `voxgi bench`: per-pass timings, the error-against-time sweep with its Pareto front, and the
//! scaling curves for a scene and view, as tables, JSON, CSV and plots.

use std::path::PathBuf;

use anyhow::Context as _;
use voxgi::bench::{BenchOptions, DYNAMIC_STUDY_RESOLUTION, committed_runs, results_block, run_bench, standard_sweep};
use voxgi::gi::{RECOMMENDED_BOUNCES, RenderSettings};
use voxgi::reference::ReferenceBounces;
use voxgi::vk::{Context, ContextOptions};

use crate::load_scene;
use crate::view::{PoseArgs, ViewArgs};

#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(flatten)]
    view: ViewArgs,
    #[command(flatten)]
    pose: PoseArgs,
    /// What to run: any of passes, sweep, scaling, averaging (exact sums against the CAS running
    /// mean), peer (GPU, CPU reference and Open3D voxelizers side by side), radiance (the frame
    /// with its radiance rounded to RGBA8 or R11G11B10F against the stored RGBA16F; not in the
    /// default list), dynamic (the dynamic objects' grid over the whole volume against their own
    /// region, moved every frame: needs a scene with an animation, e.g. --ball; not in the
    /// default list), flicker (voxgi's frame-to-frame change against the reference's over a
    /// sequence that creeps a quarter voxel a frame: needs an animation; not in the default
    /// list), path-tracing (with the sweep: the reference's own error against its run time, 1 to
    /// 1,024 directions per pixel against a 4,096-direction render, on the sweep's plot, and the
    /// speed-up at the default's error).
    #[arg(long, value_delimiter = ',', default_value = "passes,sweep,path-tracing,scaling,averaging,peer")]
    what: Vec<String>,
    /// The built-in Cornell box with a glowing ball circling the floor (a dynamic object)
    /// instead of --scene.
    #[arg(long)]
    ball: bool,
    /// Frames of the flicker sequence.
    #[arg(long, default_value_t = 12)]
    flicker_frames: u32,
    /// The flicker sequence is also drawn through the temporal filter, each frame weighing
    /// BLEND (0 < BLEND <= 1) against the history.
    #[arg(long, value_name = "BLEND")]
    temporal: Option<f32>,
    /// Timed frames (and rebuilds) per setting after the warm-up.
    #[arg(long, default_value_t = 3)]
    frames: u32,
    /// Reference directions per pixel for each of its two seeds.
    #[arg(long, default_value_t = 512)]
    samples: u32,
    /// The largest voxel resolution the sweep and the scaling curves try.
    #[arg(long, default_value_t = 256)]
    max_res: u32,
    /// The resolution of the side-by-side voxelizations (averaging: at most 256).
    #[arg(long, default_value_t = 256)]
    peer_res: u32,
    /// Where the JSON, CSV and plots go (default: target/voxgi-bench/SCENE).
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Print the README's results block from the committed runs below this folder
    /// (`DEVICE/SCENE/bench.json`, e.g. benches/results) instead of measuring anything.
    #[arg(long, value_name = "RESULTS_DIR")]
    report: Option<PathBuf>,
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    if let Some(root) = &args.report {
        print!("{}", results_block(&committed_runs(root)?)?);
        return Ok(());
    }
    for what in &args.what {
        anyhow::ensure!(
            ["passes", "sweep", "path-tracing", "scaling", "averaging", "peer", "radiance", "dynamic", "flicker"]
                .contains(&what.as_str()),
            "--what {what}: expected passes, sweep, path-tracing, scaling, averaging, peer, radiance, dynamic or flicker"
        );
    }
    let wants = |what: &str| args.what.iter().any(|w| w == what);
    anyhow::ensure!(
        !wants("path-tracing") || wants("sweep"),
        "--what path-tracing is drawn on the sweep's plot: add sweep"
    );
    let scene = if args.ball {
        voxgi::scene::cornell::cornell_box_with_ball()
    } else {
        load_scene(args.view.scene.as_deref(), args.view.strict)?.0
    };
    let scene = args.pose.posed(scene)?;
    scene.validate()?;
    let camera = args.view.camera(&scene)?;
    let (width, height) = args.view.size;
    let base = RenderSettings {
        width,
        height,
        ao_radius: args.view.ao_radius,
        exposure: args.view.exposure.stops(),
        auto_exposure: args.view.exposure.is_auto(),
        lights: args.view.lights(&scene)?,
        sky: args.view.sky(&scene)?,
        bounces: match args.view.reference_bounces() {
            ReferenceBounces::Count(count) => count,
            ReferenceBounces::All => RECOMMENDED_BOUNCES,
        },
        ..Default::default()
    };
    let options = BenchOptions {
        out_dir: args.out_dir.clone().unwrap_or_else(|| PathBuf::from("target/voxgi-bench").join(&scene.name)),
        base,
        reference_bounces: args.view.reference_bounces(),
        frames: args.frames,
        samples: args.samples,
        passes: wants("passes"),
        sweep: if wants("sweep") { standard_sweep(args.max_res) } else { Vec::new() },
        path_tracing: wants("path-tracing"),
        scaling_max_resolution: wants("scaling").then_some(args.max_res),
        averaging_resolution: wants("averaging").then_some(args.peer_res.min(256)),
        peer_resolution: wants("peer").then_some(args.peer_res),
        radiance_formats: wants("radiance"),
        dynamic_resolution: wants("dynamic").then_some(args.max_res.min(DYNAMIC_STUDY_RESOLUTION)),
        flicker: wants("flicker").then_some((args.max_res.min(DYNAMIC_STUDY_RESOLUTION), args.flicker_frames)),
        flicker_temporal_blend: args.temporal,
    };
    let context =
        Context::new(&ContextOptions { validation: false, ..Default::default() }).context("setting up Vulkan")?;
    run_bench(context.gpu(), &scene, &camera, &options)?;
    Ok(())
}
