//! Host memory over many frames: 330 GI frames of the Cornell box with the lamp circling and
//! the glowing ball moving (every frame re-voxelizes the ball, re-renders the light views and
//! re-injects both structures) leave the process's resident memory where it was after the
//! first 30. Its own binary, so no other test's memory shares the process; the validation
//! layer is on without synchronization validation, whose records of each one-shot submission
//! (Vulkan-ValidationLayers 1.3.239) grow about 0.3 MB a frame on their own.

use glam::Vec3;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, VoxelBuilders, VoxelScene, VoxelSettings,
};
use voxgi::scene::{Camera, Light, cornell};
use voxgi::vk::{Context, ContextOptions, Profiler, record_and_wait};

const WARM_UP: u32 = 30;
const FRAMES: u32 = 330;
/// Resident growth allowed over the frames after the warm-up: the allocator's and driver's
/// caches settle within a few MiB, while a leak of 16 KB a frame would exceed it.
const GROWTH_LIMIT_BYTES: u64 = 4 << 20;

/// VmRSS of this process, in bytes.
fn resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|line| line.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

#[test]
fn frames_with_the_light_and_a_ball_moving_hold_host_memory_flat() {
    if resident_bytes().is_none() {
        println!("skipped: no /proc/self/status to read the resident memory from");
        return;
    }
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // SAFETY: set before any thread reads the environment through Vulkan.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
    let options = ContextOptions { synchronization_validation: false, ..Default::default() };
    let ctx = Context::new(&options).expect("Vulkan with the Khronos validation layer");
    let gpu = ctx.gpu();
    let scene = cornell::cornell_box_with_ball();
    let animation = scene.animations[0].clone();
    let (fixed, moving) = scene.split_dynamic(&[], Some(&animation)).expect("split");
    let mut bounds = fixed.bounds();
    bounds.include(&moving.swept_bounds(Some(&animation), 64));
    let width = moving.placed_width(Some(&animation), 64);
    let builders = VoxelBuilders::new(gpu).expect("builders");
    let voxels = VoxelSettings { resolution: 16, ..Default::default() };
    let mut voxel_scene =
        VoxelScene::build_with_dynamic(gpu, &builders, &fixed, &moving, &bounds, width, &voxels).expect("build");
    let renderer = GiRenderer::new(gpu).expect("renderer");
    let mut frame = FrameTargets::new(gpu).expect("targets");
    let mut profiler = Profiler::new(gpu).expect("profiler");
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let lamp = scene.lights[0].clone();
    let mut warm = 0;
    for index in 0..FRAMES {
        let t = index as f32 / 30.0;
        let lights =
            vec![Light { position: lamp.position + Vec3::new(0.4 * t.cos(), 0.0, 0.4 * t.sin()), ..lamp.clone() }];
        let settings = RenderSettings {
            width: 16,
            height: 16,
            output: Output::Final,
            shadow_map_size: 16,
            lights: LightSource::Custom(lights),
            ..Default::default()
        };
        voxel_scene.dynamic.as_mut().expect("the ball").place(&moving.pose(Some(&animation), t)).expect("place");
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &mut voxel_scene, &mut frame, &camera, &settings)
        })
        .unwrap_or_else(|e| panic!("frame {index}: {e}"));
        if index + 1 == WARM_UP {
            warm = resident_bytes().expect("resident memory");
        }
    }
    let end = resident_bytes().expect("resident memory");
    let growth = end.saturating_sub(warm);
    println!(
        "resident {:.1} MiB after {WARM_UP} frames, {:.1} MiB after {FRAMES} ({:.1} KiB a frame)",
        warm as f64 / f64::from(1 << 20),
        end as f64 / f64::from(1 << 20),
        growth as f64 / 1024.0 / f64::from(FRAMES - WARM_UP)
    );
    assert!(growth <= GROWTH_LIMIT_BYTES, "resident memory grew {growth} B over {} frames", FRAMES - WARM_UP);
    assert_eq!(ctx.validation().errors(), 0, "the validation layer reported errors");
}
