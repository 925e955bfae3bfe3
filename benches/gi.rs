//! The GI benchmark, the same as `voxgi bench`: per-pass timings, the error-against-time sweep
//! with its Pareto front, and build-cost scaling, for the Cornell box and (when present) Crytek
//! Sponza from its first glTF camera. Writes target/voxgi-bench/SCENE/{bench.json, passes.csv,
//! sweep.csv, error_vs_time.png, scaling.png}.
//!
//!   cargo bench --bench gi [-- --scenes cornell,sponza,ball --size 160x120
//!                              --what passes,sweep,scaling,averaging,peer,radiance,dynamic
//!                              --frames 3 --samples 512 --max-res 256]
//!
//! `ball` is the Cornell box with its glowing ball, whose animation `dynamic` plays (the dynamic
//! objects' grid over the whole volume against their own region, at 128³ or --max-res).

mod common;

use common::{argument, load_scene, prepare_environment};
use std::path::PathBuf;
use voxgi::bench::{BenchOptions, DYNAMIC_STUDY_RESOLUTION, run_bench, standard_sweep};
use voxgi::gi::RenderSettings;
use voxgi::scene::Camera;
use voxgi::vk::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    prepare_environment();
    let size = argument("--size", "160x120");
    let (width, height) = size.split_once('x').ok_or_else(|| anyhow::anyhow!("--size {size}: not WxH"))?;
    let (width, height): (u32, u32) = (width.parse()?, height.parse()?);
    let what = argument("--what", "passes,sweep,path-tracing,scaling,averaging,peer");
    let wants = |w: &str| what.split(',').any(|x| x == w);
    let max_resolution: u32 = argument("--max-res", "256").parse()?;
    let context = Context::new(&ContextOptions { validation: false, ..Default::default() })?;
    for name in argument("--scenes", "cornell,sponza").split(',') {
        let Some(scene) = load_scene(name) else { continue };
        let aspect = width as f32 / height as f32;
        let camera = match scene.cameras.first() {
            Some(camera) => camera.clone(),
            None => Camera::framing(&scene.bounds(), 45f32.to_radians(), aspect),
        };
        // Sponza is lit by the default sun alone; +2 EV shows its bounce.
        let exposure = if scene.lights.is_empty() && scene.max_emission() == 0.0 { 2.0 } else { 0.0 };
        let options = BenchOptions {
            out_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/voxgi-bench").join(&scene.name),
            base: RenderSettings { width, height, exposure, ..Default::default() },
            reference_bounces: voxgi::reference::ReferenceBounces::default(),
            frames: argument("--frames", "3").parse()?,
            samples: argument("--samples", "512").parse()?,
            passes: wants("passes"),
            sweep: if wants("sweep") { standard_sweep(max_resolution) } else { Vec::new() },
            path_tracing: wants("path-tracing") && wants("sweep"),
            scaling_max_resolution: wants("scaling").then_some(max_resolution),
            averaging_resolution: wants("averaging").then_some(128),
            peer_resolution: wants("peer").then_some(256),
            radiance_formats: wants("radiance"),
            dynamic_resolution: wants("dynamic").then_some(max_resolution.min(DYNAMIC_STUDY_RESOLUTION)),
            flicker: None,
            flicker_temporal_blend: None,
        };
        run_bench(context.gpu(), &scene, &camera, &options)?;
    }
    Ok(())
}
