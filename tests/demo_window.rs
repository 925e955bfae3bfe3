//! `voxgi view` in a real window under Xvfb: the presented image equals `voxgi render` of the
//! same camera and bounces (two: the demo, one bounce a frame, does the second with the injection,
//! so its frames are all the same and its temporal filter and exposure adaptation have nothing
//! to converge), resizing while frames are in flight survives, so do minimise/restore cycles under
//! a window manager (openbox, where installed), and the per-pass table shows that
//! a moving camera re-runs only the per-pixel passes while a moving light re-injects too; all with
//! the validation layer on and quiet. Skipped, with the reason, where `xvfb-run` is missing
//! (`.ci/run` installs it).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;

/// `xvfb-run -a` picks a free display, racily when several start at once: one window at a time.
static ONE_DISPLAY: Mutex<()> = Mutex::new(());

const SIZE: (u32, u32) = (96, 72);

fn has_xvfb() -> bool {
    let found = Command::new("sh").args(["-c", "command -v xvfb-run"]).output().is_ok_and(|o| o.status.success());
    if !found {
        eprintln!("skipped: xvfb-run is not installed (apt-get install xvfb xauth)");
    }
    found
}

fn voxgi(args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_voxgi"));
    command.args(args).env("XDG_RUNTIME_DIR", std::env::temp_dir());
    command
}

fn in_window(args: &[&str]) -> Output {
    in_display(&[], args)
}

/// Xvfb has no window manager to minimise a window; openbox, started first in the same display,
/// is one.
fn has_openbox() -> bool {
    let found = Command::new("sh").args(["-c", "command -v openbox"]).output().is_ok_and(|o| o.status.success());
    if !found {
        eprintln!("skipped: openbox is not installed (apt-get install openbox), so nothing would minimise");
    }
    found
}

/// `voxgi view` in a fresh Xvfb display, started through `launcher` (words before the binary).
fn in_display(launcher: &[&str], args: &[&str]) -> Output {
    let _display = ONE_DISPLAY.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let mut command = Command::new("xvfb-run");
    command
        .args(["-a", "-s", "-screen 0 640x480x24"])
        .args(launcher)
        .args([env!("CARGO_BIN_EXE_voxgi"), "view", "--validate"])
        .args(["--size", &format!("{}x{}", SIZE.0, SIZE.1), "--res", "64", "--shadow-size", "256"])
        .args(args)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir());
    let output = command.output().expect("xvfb-run runs");
    assert!(
        output.status.success(),
        "voxgi view {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("validation error"), "{stderr}");
    output
}

/// A file of this test process in the temp directory; tests remove theirs once they pass.
fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("voxgi-window-{}-{name}", std::process::id()))
}

fn rgb(path: &Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

#[test]
fn the_window_presents_what_render_writes() {
    if !has_xvfb() {
        return;
    }
    for (output, extra) in [("final", vec![]), ("voxels", vec!["--voxel-level", "4"])] {
        let (shot, rendered) = (temp(&format!("{output}-window.png")), temp(&format!("{output}-render.png")));
        let mut args =
            vec!["--frames", "3", "--bounces", "2", "--output", output, "--screenshot", shot.to_str().expect("path")];
        args.extend(&extra);
        in_window(&args);
        let size = format!("{}x{}", SIZE.0, SIZE.1);
        let mut render =
            voxgi(&["render", "--validate", "--runs", "0", "--size", &size, "--res", "64", "--bounces", "2"]);
        render.args(["--shadow-size", "256", "--output", output]).args(&extra).arg("--out").arg(&rendered);
        let result = render.output().expect("voxgi render runs");
        assert!(result.status.success(), "{}", String::from_utf8_lossy(&result.stderr));

        let (window, offline) = (rgb(&shot), rgb(&rendered));
        assert_eq!(window.dimensions(), SIZE, "the screenshot has the window's size");
        assert_eq!(window.dimensions(), offline.dimensions());
        let values: Vec<f64> = window.as_raw().iter().map(|&v| f64::from(v)).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let spread = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / values.len() as f64).sqrt();
        assert!(mean > 10.0 && spread > 10.0, "{output}: the window is blank (mean {mean:.1}, spread {spread:.1})");
        let differences: Vec<u8> = window.as_raw().iter().zip(offline.as_raw()).map(|(a, b)| a.abs_diff(*b)).collect();
        let off_by_more = differences.iter().filter(|&&d| d > 2).count();
        println!("{output}: mean {mean:.1}, {off_by_more} of {} values differ by more than 2", differences.len());
        assert!(off_by_more * 1000 <= differences.len(), "{output}: {off_by_more} values differ from voxgi render");
        let _ = (std::fs::remove_file(&shot), std::fs::remove_file(&rendered));
    }
}

#[test]
fn resizing_while_frames_are_in_flight_survives() {
    if !has_xvfb() {
        return;
    }
    let shot = temp("resized.png");
    // 100 frames asking for another size every 2: 50 resizes in a row with frames in flight.
    let output = in_window(&[
        "--frames",
        "100",
        "--cycle-sizes",
        "2",
        "--move-light",
        "--screenshot",
        shot.to_str().expect("path"),
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let created: u32 = stdout
        .lines()
        .find_map(|line| line.strip_prefix("swapchain   created ")?.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no swapchain count in:\n{stdout}"));
    assert!(created >= 25, "50 resizes were asked for, the swapchain was made {created} times:\n{stdout}");
    let sizes = [(3, 4), (5, 4), (1, 2), (1, 1)].map(|(n, d)| (SIZE.0 * n / d, SIZE.1 * n / d));
    let size = rgb(&shot).dimensions();
    assert!(sizes.contains(&size), "the last frame is {size:?}, not one of the window's sizes {sizes:?}");
    let _ = std::fs::remove_file(&shot);
}

#[test]
fn minimise_and_restore_fifty_times_under_a_window_manager_survives() {
    if !has_xvfb() || !has_openbox() {
        return;
    }
    // 200 frames, minimising every 4th and restoring 2 frames later: 50 cycles with frames in
    // flight, drawn on while minimised (X11 keeps the surface's size).
    let with_openbox = ["sh", "-c", "openbox & sleep 1; exec \"$0\" \"$@\""];
    let output = in_display(&with_openbox, &["--frames", "200", "--cycle-minimise", "2"]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    let (requests, minimised): (u64, u64) = stdout
        .lines()
        .find_map(|line| {
            let words: Vec<&str> = line.strip_prefix("minimised   ")?.split_whitespace().collect();
            Some((words.first()?.parse().ok()?, words.get(7)?.parse().ok()?))
        })
        .unwrap_or_else(|| panic!("no minimise count in:\n{stdout}"));
    assert_eq!(requests, 50, "{stdout}");
    // The window manager acted: frames were drawn while the window system said minimised.
    assert!(minimised >= 50, "the window was minimised during {minimised} frames only:\n{stdout}");
}

/// "X of Y" of the pass table's row `name`, from the last table printed.
fn ran(stdout: &str, name: &str) -> (u32, u32) {
    let row = stdout
        .lines()
        .rev()
        .find(|line| line.trim_start().starts_with(name))
        .unwrap_or_else(|| panic!("no row '{name}' in:\n{stdout}"));
    let words: Vec<&str> = row.split_whitespace().collect();
    words
        .windows(3)
        .find_map(|w| match w {
            [x, "of", y] => Some((x.parse().ok()?, y.parse().ok()?)),
            _ => None,
        })
        .unwrap_or_else(|| panic!("row '{row}' has no 'X of Y'"))
}

#[test]
fn a_moving_camera_reruns_the_per_pixel_passes_and_a_moving_light_also_reinjects() {
    if !has_xvfb() {
        return;
    }
    let frames = 5;
    let camera = in_window(&["--frames", "5", "--move-camera", "--table-every", "1000"]);
    let camera = String::from_utf8_lossy(&camera.stdout);
    for pass in ["g-buffer", "direct light", "cones: AO + indirect diffuse", "diffuse filter", "composite"] {
        assert_eq!(ran(&camera, pass), (frames, frames), "{pass} with the camera moving:\n{camera}");
    }
    for pass in ["light views", "inject light 0", "radiance: mip"] {
        assert_eq!(ran(&camera, pass), (1, frames), "{pass} runs once while only the camera moves:\n{camera}");
    }
    let light = in_window(&["--frames", "5", "--move-light", "--table-every", "1000"]);
    let light = String::from_utf8_lossy(&light.stdout);
    for pass in ["light views", "inject light 0", "radiance: mip", "g-buffer", "composite"] {
        assert_eq!(ran(&light, pass), (frames, frames), "{pass} with the light moving:\n{light}");
    }
}

#[test]
fn an_animated_ball_is_revoxelized_every_frame_and_the_static_octree_never() {
    if !has_xvfb() {
        return;
    }
    let output = in_window(&["--ball", "--frames", "3", "--table-every", "1000"]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("dynamic     1 instances, animation 'orbit'"), "{stdout}");
    for pass in ["dynamic: voxelize: rasterize", "dynamic: inject light 0", "inject light 0", "light views"] {
        assert_eq!(ran(&stdout, pass), (3, 3), "{pass} with the ball moving:\n{stdout}");
    }
    let table = stdout.rsplit("ran in frames").next().unwrap_or("");
    assert!(!table.lines().any(|l| l.trim_start().starts_with("octree")), "the static octree was rebuilt:\n{stdout}");
}
