//! Host memory over many frames: 730 GI frames of the Cornell box with the lamp circling and
//! the glowing ball moving (every frame re-voxelizes the ball, re-renders the light views and
//! re-injects both structures) leave the process's resident memory where it was after the
//! first 130. Its own binary, so no other test's memory shares the process. The validation
//! layer runs with synchronization validation, as in every test: it keeps records of every
//! command buffer it saw (Vulkan-ValidationLayers 1.3.239, 312 KiB a frame here when each
//! submission had a command buffer of its own), so this also checks that `Gpu::submit_and_wait`
//! reuses its command buffer.

mod common;

use common::moving_ball::MovingBall;
use voxgi::vk::{Context, ContextOptions};

/// Frames before the resident memory is read the first time: the driver's and the allocator's
/// caches grow by a few MiB over the first hundred or so (a 1,230-frame release run: 229.0 MiB
/// at frame 30, 229.6 at 330, 229.9 from 630 on).
const WARM_UP: u32 = 130;
const FRAMES: u32 = 730;
/// Resident growth allowed over the 600 frames after the warm-up: glibc's per-thread arenas
/// move by up to a few MiB between runs (0 to 2.2 MiB over 300 frames in four runs), while a
/// leak of 14 KB a frame would exceed it.
const GROWTH_LIMIT_BYTES: u64 = 8 << 20;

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
    let ctx = Context::new(&ContextOptions::default()).expect("Vulkan with the Khronos validation layer");
    let mut rig = MovingBall::new(ctx.gpu());
    let mut warm = 0;
    for index in 0..FRAMES {
        rig.render(index);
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
