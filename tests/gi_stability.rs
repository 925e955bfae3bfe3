//! Frames that stay still when nothing moves: a frame recorded again with the same camera,
//! lights, sky and bounces is the same to the bit (the steady frame runs the per-pixel passes
//! alone, none of which sums with atomics), on both structures; the negative control is the same
//! frame with the camera moved by a hundredth of a voxel, which changes it.
//! - Frames that change no more than the scene does (`voxgi::bench::measure_flicker`): over the
//!   Cornell box with its glowing ball, the camera, the lamp and the ball creeping a quarter voxel
//!   a frame (32³, 48 × 36, 5 frames), voxgi's AO changes from frame to frame at most
//!   `MAX_CHANGE_RATIO` times as much as the ray-traced reference's over the sequence and at
//!   most `MAX_FRAME_CHANGE_RATIO` times at its worst frame (the targets); every moving
//!   frame changes, and the last one drawn again with nothing moved changes not at all, AO and
//!   indirect light. Through the temporal filter (blend `TEMPORAL_BLEND`) the AO changes less
//!   than unfiltered, its error against the reference at most `MAX_TEMPORAL_ERROR_RATIO` times
//!   the unfiltered frames' (its lag), and the redrawn still frame changes less than any moving
//!   one (the history converging). The indirect light's own ratio needs a reference of thousands of directions
//!   per pixel to rise above its noise, which `voxgi bench --what flicker` renders.
//!
//! - The same frame rendered by two processes is the same to the bit: `voxgi render` twice, on
//!   `LP_NUM_THREADS` = 8 so that lavapipe runs the workgroups in another order each time, AO,
//!   indirect light and the final image of the Cornell box at 64³ (the octree numbers its nodes
//!   in Morton order, whatever order its allocating workgroups run in: `tests/octree.rs`). The
//!   control: two different frames written the same way differ. Before the nodes were ordered,
//!   every run of these frames differed from the one before. The dense grid's indirect light
//!   likewise (its injection sums are fixed point, as the octree's).

mod common;

use common::*;
use glam::Vec3;
use voxgi::bench::measure_flicker;
use voxgi::gi::{
    FrameTargets, GiRenderer, Output, RenderSettings, SceneLighting, SkySource, StructureKind, VoxelBuilders,
    VoxelScene, VoxelSettings,
};
use voxgi::scene::{Camera, Sky, cornell};
use voxgi::vk::Context;

/// Records and runs one frame; the names of its recorded passes and its linear output's bits.
fn frame(
    ctx: &Context,
    renderer: &GiRenderer,
    state: (&VoxelScene, &mut SceneLighting, &mut FrameTargets),
    camera: &Camera,
    settings: &RenderSettings,
) -> (Vec<String>, Vec<u32>) {
    let (passes, linear) = common::gi::record_frame(ctx, renderer, state, camera, settings);
    let recorded = common::gi::recorded(&passes).into_iter().map(String::from).collect();
    (recorded, linear.iter().flat_map(|p| p.map(f32::to_bits)).collect())
}

#[test]
fn a_still_frame_repeated_is_the_same_to_the_bit() {
    let ctx = context();
    let gpu = ctx.gpu();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let sky = Sky::uniform(Vec3::new(0.2, 0.3, 0.5)).expect("sky");
    let builders = VoxelBuilders::new(gpu).expect("builders");
    let renderer = GiRenderer::new(gpu).expect("renderer");
    for (structure, bounces) in [(StructureKind::Octree, 2), (StructureKind::Dense, 1)] {
        let voxels = VoxelSettings { resolution: 32, structure, leaf_surfaces: true, ..Default::default() };
        let voxel_scene = VoxelScene::build(gpu, &builders, &scene, &voxels).expect("voxel scene");
        let (mut lighting, mut targets) = (SceneLighting::default(), FrameTargets::new(gpu).expect("targets"));
        let settings = RenderSettings {
            width: 48,
            height: 48,
            output: Output::Final,
            shadow_map_size: 128,
            sky: SkySource::Custom(sky.clone()),
            bounces,
            ..Default::default()
        };
        let mut run =
            |camera: &Camera| frame(&ctx, &renderer, (&voxel_scene, &mut lighting, &mut targets), camera, &settings);
        let (_, first) = run(&camera);
        let (passes, again) = run(&camera);
        assert!(!passes.iter().any(|p| p.starts_with("inject") || p.starts_with("bounces")), "{passes:?}");
        let differing = first.iter().zip(&again).filter(|(a, b)| a != b).count();
        assert_eq!(differing, 0, "{structure:?}: {differing} values of the repeated frame differ");
        // The control: a hundredth of a voxel to the side changes the frame.
        let nudge = Vec3::new(voxel_scene.grid.voxel_size as f32 * 0.01, 0.0, 0.0);
        let (_, nudged) = run(&Camera { position: camera.position + nudge, ..camera.clone() });
        let changed = first.iter().zip(&nudged).filter(|(a, b)| a != b).count();
        assert!(changed * 10 > first.len(), "{structure:?}: the nudged camera changed only {changed} values");
    }
    assert_no_validation_errors(&ctx);
}

#[test]
fn two_processes_render_the_same_frame_to_the_bit() {
    let dir = std::env::temp_dir().join(format!("voxgi-two-processes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let render_on = |structure: &str, output: &str, run: usize, resolution: &str| {
        let file = dir.join(format!("{structure}-{output}-{resolution}-{run}.exr"));
        let result = std::process::Command::new(env!("CARGO_BIN_EXE_voxgi"))
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .env("LP_NUM_THREADS", "8")
            .args(["render", "--validate", "--size", "160x120", "--structure", structure, "--res", resolution])
            .args(["--output", output, "--out"])
            .arg(&file)
            .output()
            .expect("voxgi runs");
        assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));
        std::fs::read(&file).expect("frame written")
    };
    let render = |output: &str, run: usize, resolution: &str| render_on("octree", output, run, resolution);
    for output in ["ao", "indirect", "final"] {
        let first = render(output, 1, "64");
        assert!(render(output, 2, "64") == first, "{output}: the second process's frame differs from the first's");
        assert!(render(output, 1, "32") != first, "{output}: the control, another grid, wrote the same file");
    }
    // The dense grid's injection sums are fixed point too.
    let first = render_on("dense", "indirect", 1, "64");
    assert!(render_on("dense", "indirect", 2, "64") == first, "dense: the second process's frame differs");
    assert!(render_on("dense", "indirect", 1, "32") != first, "dense: the control wrote the same file");
    std::fs::remove_dir_all(&dir).ok();
}

/// voxgi's change over a creeping sequence is at most this many times the reference's (the
/// issue's target). Measured (lavapipe, 32³): AO 1.48.
const MAX_CHANGE_RATIO: f64 = 1.5;
/// ... and at the worst frame at most this many times. Measured: AO 1.56.
const MAX_FRAME_CHANGE_RATIO: f64 = 3.0;
/// The temporal filter's blend in the creeping sequence.
const TEMPORAL_BLEND: f32 = 0.25;
/// The filtered AO's mean error against the reference over the sequence is at most this many
/// times the unfiltered frames' (the price of its lag). Measured (lavapipe, 32³): 1.09.
const MAX_TEMPORAL_ERROR_RATIO: f64 = 1.2;

#[test]
fn a_creeping_sequence_changes_no_more_than_the_reference_does() {
    let ctx = context();
    let scene = cornell::cornell_box_with_ball();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 48.0 / 36.0);
    let temporal_blend = Some(TEMPORAL_BLEND);
    let base = RenderSettings { width: 48, height: 36, shadow_map_size: 256, temporal_blend, ..Default::default() };
    let study = measure_flicker(ctx.gpu(), &scene, &camera, &base, (32, 5, 512)).expect("flicker").expect("animated");
    assert_no_validation_errors(&ctx);
    for output in &study.outputs {
        println!(
            "{} {}: change {:?}, reference's {:?}, ratio {:.3}, worst {:.3}, still {:e}, error {:.4}",
            output.variant,
            output.output,
            output.change,
            output.reference_change,
            output.ratio(),
            output.worst_ratio(),
            output.still_change,
            output.mean_error()
        );
        assert!(output.change.iter().all(|&c| c > 0.0), "{}: a moving frame did not change", output.output);
    }
    let find = |variant: &str, output: &str| {
        study.outputs.iter().find(|o| o.variant.starts_with(variant) && o.output == output).expect("measured")
    };
    for output in ["AO", "indirect"] {
        assert_eq!(find("unfiltered", output).still_change, 0.0, "{output}: the still frame changed");
    }
    let ao = find("unfiltered", "AO");
    assert!(ao.ratio() <= MAX_CHANGE_RATIO, "AO changes {:.3} times the reference's", ao.ratio());
    assert!(ao.worst_ratio() <= MAX_FRAME_CHANGE_RATIO, "AO's worst frame {:.3}", ao.worst_ratio());
    // The temporal filter: less change than the frames it filters, for little more error.
    let filtered = find("temporal", "AO");
    assert!(filtered.ratio() < ao.ratio(), "filtered AO changes {:.3} times the reference's", filtered.ratio());
    let lag = filtered.mean_error() / ao.mean_error();
    assert!(lag <= MAX_TEMPORAL_ERROR_RATIO, "the filter's lag: AO error {lag:.3} times the unfiltered frames'");
    // Once nothing moves the history converges: the redrawn frame changes less than a moving one.
    let moving_change = filtered.change.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(filtered.still_change < moving_change, "{} >= {moving_change}", filtered.still_change);
}
