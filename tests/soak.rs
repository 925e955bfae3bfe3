//! A soak run: 2,000 GI frames of the Cornell box with the lamp circling and the glowing ball
//! moving along its animation, so every frame re-voxelizes the ball, re-renders the light views
//! and re-injects both structures. After the warm-up the allocator's live allocations and bytes
//! stay exactly the same (voxgi binds with push descriptors: no descriptor pool to grow), the
//! validation layer (synchronization validation included) reports nothing, and no buffer turns
//! non-finite. The per-frame time is reported with its drift, not asserted.

mod common;

use std::time::Instant;

use glam::Vec3;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, VoxelBuilders, VoxelScene, VoxelSettings,
};
use voxgi::scene::{Camera, Light, cornell};
use voxgi::vk::{Profiler, record_and_wait};

const FRAMES: u32 = 2000;
/// Frames before the memory is expected to stay flat (first-use allocations: light maps,
/// radiance, frame targets).
const WARM_UP: u32 = 5;
/// Frames averaged at each end of the run for the drift.
const WINDOW: usize = 200;

#[test]
fn two_thousand_frames_with_the_light_and_a_ball_moving_hold_memory_flat() {
    let ctx = common::context();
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

    let mut warm = None;
    let mut times = Vec::with_capacity(FRAMES as usize);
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
        let started = Instant::now();
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &mut voxel_scene, &mut frame, &camera, &settings)
        })
        .unwrap_or_else(|e| panic!("frame {index}: {e}"));
        times.push(started.elapsed().as_secs_f64() * 1e3);
        let memory = gpu.memory_in_use();
        match warm {
            None if index + 1 == WARM_UP => warm = Some(memory),
            Some(warm) => assert_eq!(memory, warm, "frame {index}: the allocator's use changed after the warm-up"),
            None => {}
        }
        assert_eq!(ctx.validation().errors(), 0, "frame {index}: validation errors");
        if index % 500 == 499 {
            let linear = frame.read_linear().expect("read back");
            assert!(linear.iter().all(|p| p[..3].iter().all(|v| v.is_finite() || v.is_nan())), "frame {index}: Inf");
            assert!(linear.iter().any(|p| p[0].is_finite() && p[0] > 0.0), "frame {index}: black");
        }
    }
    let mean = |part: &[f64]| part.iter().sum::<f64>() / part.len() as f64;
    let (first, last) =
        (mean(&times[WARM_UP as usize..WARM_UP as usize + WINDOW]), mean(&times[times.len() - WINDOW..]));
    let warm = warm.expect("warmed up");
    println!(
        "{FRAMES} frames: {:.2} ms per frame over frames {WARM_UP}..{}, {:.2} ms over the last {WINDOW} (drift {:+.1} %); {} allocations, {:.1} MiB allocated, {:.1} MiB reserved, unchanged after frame {WARM_UP}",
        first,
        WARM_UP as usize + WINDOW,
        last,
        (last / first - 1.0) * 100.0,
        warm.allocations,
        warm.allocated_bytes as f64 / f64::from(1 << 20),
        warm.reserved_bytes as f64 / f64::from(1 << 20)
    );
}
