//! Frames that stay still when nothing moves: a frame recorded again with the same camera,
//! lights, sky and bounces is the same to the bit (the steady frame runs the per-pixel passes
//! alone, none of which sums with atomics), on both structures; the negative control is the same
//! frame with the camera moved by a hundredth of a voxel, which changes it.
//!
//! Two builds of one scene are not the same to the bit (the octree's nodes are numbered by
//! atomic allocation, and float injection sums follow the atomics' order): `tests/gi_dynamic.rs`
//! bounds that difference.

mod common;

use common::*;
use glam::Vec3;
use voxgi::gi::{
    FrameTargets, GiRenderer, Output, RenderSettings, SceneLighting, SkySource, StructureKind, VoxelBuilders,
    VoxelScene, VoxelSettings,
};
use voxgi::scene::{Camera, Sky, cornell};
use voxgi::vk::{Context, Profiler, record_and_wait};

/// Records and runs one frame; its recorded passes and linear output.
fn frame(
    ctx: &Context,
    renderer: &GiRenderer,
    (voxel_scene, lighting, targets): (&VoxelScene, &mut SceneLighting, &mut FrameTargets),
    camera: &Camera,
    settings: &RenderSettings,
) -> (Vec<String>, Vec<u32>) {
    let mut profiler = Profiler::new(ctx.gpu()).expect("profiler");
    let passes = record_and_wait(ctx.gpu(), &mut profiler, |list| {
        renderer.record_frame(list, voxel_scene, lighting, targets, camera, settings)
    })
    .expect("frame")
    .1;
    let recorded = common::gi::recorded(&passes).into_iter().map(String::from).collect();
    let bits = targets.read_linear().expect("linear output").iter().flat_map(|p| p.map(f32::to_bits)).collect();
    (recorded, bits)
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
