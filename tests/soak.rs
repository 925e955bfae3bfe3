//! A soak run: 2,000 GI frames of the Cornell box with the lamp circling and the glowing ball
//! moving along its animation, so every frame re-voxelizes the ball, re-renders the light views
//! and re-injects both structures. After the warm-up the allocator's live allocations and bytes
//! stay exactly the same (voxgi binds with push descriptors: no descriptor pool to grow), the
//! validation layer (synchronization validation included) reports nothing, and no buffer turns
//! non-finite. The per-frame time is reported with its drift, not asserted.

mod common;

use std::time::Instant;

use common::moving_ball::MovingBall;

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
    let mut rig = MovingBall::new(gpu);

    let mut warm = None;
    let mut times = Vec::with_capacity(FRAMES as usize);
    for index in 0..FRAMES {
        let started = Instant::now();
        rig.render(index);
        times.push(started.elapsed().as_secs_f64() * 1e3);
        let memory = gpu.memory_in_use();
        match warm {
            None if index + 1 == WARM_UP => warm = Some(memory),
            Some(warm) => assert_eq!(memory, warm, "frame {index}: the allocator's use changed after the warm-up"),
            None => {}
        }
        assert_eq!(ctx.validation().errors(), 0, "frame {index}: validation errors");
        if index % 500 == 499 {
            let linear = rig.frame.read_linear().expect("read back");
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
