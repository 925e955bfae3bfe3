//! The command line end to end: the default scene's export equals the CPU reference, the
//! picture is written, and bad input fails with a message naming the problem.

use std::process::Command;

use glam::DVec3;
use voxgi::grid::Grid;
use voxgi::passes::voxelize::VoxelMode;

mod common;

fn voxgi() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_voxgi"));
    command.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    command
}

/// Reads a uint8 .npy independently of the writer: returns (shape, data).
fn read_npy(bytes: &[u8]) -> (Vec<usize>, &[u8]) {
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + header_len) % 64, 0, "header is padded to 64 bytes");
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).expect("ASCII header");
    assert!(header.contains("'descr': '|u1'") && header.contains("'fortran_order': False"), "{header}");
    let shape_text = header.split("'shape': (").nth(1).and_then(|s| s.split(')').next()).expect("shape");
    let shape =
        shape_text.split(',').filter(|s| !s.trim().is_empty()).map(|s| s.trim().parse().expect("dim")).collect();
    (shape, &bytes[10 + header_len..])
}

#[test]
fn default_scene_export_matches_the_reference() {
    let dir = std::env::temp_dir().join(format!("voxgi-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (npy, png) = (dir.join("grid.npy"), dir.join("grid.png"));
    let output = voxgi()
        .args(["voxelize", "--res", "32", "--validate", "--runs", "1", "--export"])
        .arg(&npy)
        .arg("--picture")
        .arg(&png)
        .output()
        .expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    assert!(stdout.contains("voxelize: rasterize") && stdout.contains(" ms"), "timing table: {stdout}");

    let bytes = std::fs::read(&npy).expect("npy written");
    let (shape, data) = read_npy(&bytes);
    assert_eq!(shape, vec![32, 32, 32]);
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(npy.with_extension("json")).expect("json")).expect("valid JSON");
    let origin =
        meta["origin"].as_array().expect("origin").iter().map(|v| v.as_f64().expect("number")).collect::<Vec<_>>();
    let grid = Grid::new(DVec3::new(origin[0], origin[1], origin[2]), meta["voxel_size"].as_f64().expect("size"), 32)
        .expect("grid");

    let scene = voxgi::scene::cornell::cornell_box();
    let triangles: Vec<[DVec3; 3]> = grid.grid_triangles(&scene);
    let reference = voxgi::reference::voxelize(&triangles, 32, VoxelMode::Conservative);
    let mut mismatches = 0;
    for x in 0..32u32 {
        for y in 0..32u32 {
            for z in 0..32u32 {
                let exported = data[((x * 32 + y) * 32 + z) as usize] == 1;
                if exported != reference.contains(x, y, z) {
                    let margin = voxgi::reference::voxel_margin(&triangles, [x, y, z], VoxelMode::Conservative);
                    mismatches += u32::from(margin.abs() > voxgi::reference::TIE_EPSILON);
                }
            }
        }
    }
    assert_eq!(mismatches, 0, "exported [x][y][z] grid differs from the reference");
    assert_eq!(meta["occupied"].as_u64(), Some(data.iter().map(|&b| u64::from(b)).sum()));
    let picture = image::open(&png).expect("picture is a PNG");
    assert!(picture.width() >= 3 * 256 && picture.height() >= 2 * 256);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_scene_file_is_a_clear_error() {
    let output = voxgi().args(["voxelize", "--scene", "/nonexistent/room.gltf"]).output().expect("voxgi runs");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("/nonexistent/room.gltf"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn resolution_beyond_the_device_is_a_clear_error() {
    let output = voxgi().args(["voxelize", "--res", "100000", "--runs", "1"]).output().expect("voxgi runs");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("grid resolution is 100000") && stderr.contains("limit"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn octree_structure_prints_levels_memory_and_a_picture() {
    let png = std::env::temp_dir().join(format!("voxgi-cli-octree-{}.png", std::process::id()));
    let output = voxgi()
        .args([
            "voxelize",
            "--structure",
            "octree",
            "--res",
            "32",
            "--level",
            "4",
            "--validate",
            "--runs",
            "1",
            "--picture",
        ])
        .arg(&png)
        .output()
        .expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    for needle in ["fragments", "octree level", "flag", "allocate", "mip", "dense grid", "(level 4)"] {
        assert!(stdout.contains(needle), "'{needle}' missing from:\n{stdout}");
    }
    assert!(image::open(&png).is_ok_and(|p| p.width() >= 3 * 256));
    let _ = std::fs::remove_file(&png);

    let output = voxgi().args(["voxelize", "--structure", "octree", "--res", "48"]).output().expect("voxgi runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success() && stderr.contains("power-of-two") && stderr.contains("48"), "{stderr}");
}

/// A small, quick `voxgi render` of the built-in Cornell box; `extra` may replace `--size`.
fn render_args(out: &std::path::Path, extra: &[&str]) -> Command {
    let mut command = voxgi();
    command.args(["render", "--validate", "--res", "32", "--shadow-size", "128", "--runs", "1"]);
    if !extra.contains(&"--size") {
        command.args(["--size", "64x48"]);
    }
    command.args(extra).arg("--out").arg(out);
    command
}

#[test]
fn render_writes_a_png_with_the_pass_table() {
    let png = std::env::temp_dir().join(format!("voxgi-cli-render-{}.png", std::process::id()));
    let output = render_args(&png, &[]).output().expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    let passes = ["g-buffer", "light views", "direct light", "inject light 0", "cones", "composite", "total", "host"];
    // The default exposure is measured from the frame, and printed.
    for needle in passes.into_iter().chain(["exposure: histogram", "display", "exposure    auto: "]) {
        assert!(stdout.contains(needle), "'{needle}' missing from:\n{stdout}");
    }
    let picture = image::open(&png).expect("a PNG").to_rgb8();
    assert_eq!(picture.dimensions(), (64, 48));
    // The default camera frames the box from z = 3.54 with a 45° field of view: the red wall
    // (x = -1, z in [-1, 1]) projects to columns 9..19 of 64 at mid-height, the green one
    // (x = +1) to 45..55.
    let mean = |x0: u32, x1: u32| {
        let mut sum = [0f64; 3];
        for y in 16..32 {
            for x in x0..x1 {
                let p = picture.get_pixel(x, y);
                (0..3).for_each(|c| sum[c] += f64::from(p[c]));
            }
        }
        sum
    };
    let (left, right) = (mean(11, 17), mean(47, 53));
    // The warm lamp (more red than green) and the tone curve narrow the green wall's lead.
    assert!(left[0] > 2.0 * left[1] && right[1] > 1.2 * right[0], "left {left:?} right {right:?}");
    assert!(left[0] > right[0] && right[1] > left[1], "left {left:?} right {right:?}");
    let _ = std::fs::remove_file(&png);
}

#[test]
fn render_ao_to_exr_is_one_linear_channel() {
    let exr_path = std::env::temp_dir().join(format!("voxgi-cli-ao-{}.exr", std::process::id()));
    let output = render_args(&exr_path, &["--output", "ao", "--cones", "8"]).output().expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&output.stderr));
    assert!(stdout.contains("skipped"), "AO skips the light passes with a reason:\n{stdout}");
    let image = exr::prelude::read_first_flat_layer_from_file(&exr_path).expect("an EXR");
    let layer = &image.layer_data;
    assert_eq!((layer.size.width(), layer.size.height()), (64, 48));
    assert_eq!(layer.channel_data.list.len(), 1, "AO is one channel");
    let values: Vec<f32> = layer.channel_data.list[0].sample_data.values_as_f32().collect();
    let seen: Vec<f32> = values.iter().copied().filter(|v| !v.is_nan()).collect();
    assert!(seen.len() > values.len() / 2, "most pixels see the box");
    assert!(seen.iter().all(|v| (0.0..=1.0).contains(v)), "AO lies in [0, 1]");
    assert!(seen.iter().any(|&v| v < 0.5) && seen.iter().any(|&v| v > 0.9), "corners dark, open walls bright");
    let _ = std::fs::remove_file(&exr_path);
}

#[test]
fn render_refuses_bad_input_before_building() {
    let refused = |extra: &[&str], out: &str, needles: &[&str]| {
        let output = render_args(std::path::Path::new(out), extra).output().expect("voxgi runs");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{extra:?} was accepted");
        assert!(!stderr.contains("panicked"), "{stderr}");
        for needle in needles {
            assert!(stderr.contains(needle), "'{needle}' missing from: {stderr}");
        }
        assert!(!String::from_utf8_lossy(&output.stdout).contains("build "), "{extra:?} built a scene first");
    };
    let dir = std::env::temp_dir();
    let png = dir.join("voxgi-cli-refused.png");
    let png = png.to_str().expect("UTF-8 temp dir");
    refused(&["--cones", "0"], png, &["diffuse cones is 0", "below the minimum of 1"]);
    refused(&["--fov-y", "180"], png, &["field of view 180°", "between 0° and 180°"]);
    refused(&["--temporal", "0"], png, &["temporal blend 0", "(0, 1]"]);
    refused(&[], "/no/such/folder/frame.png", &["/no/such/folder/frame.png", "/no/such/folder", "does not exist"]);
    refused(&["--cones", "65"], png, &["diffuse cones is 65", "limit of 64"]);
    refused(&["--exposure", "autumn"], png, &["'autumn'", "auto+EV"]);
    refused(&["--animation", "0", "--time", "1"], png, &["--animation 0", "cornell_box has 0 animations"]);
    refused(&["--animation", "0"], png, &["--time"]);
    refused(&["--exposure", "inf"], png, &["'inf'", "finite number of stops"]);
    refused(&["--camera", "3"], png, &["--camera 3", "cornell_box has one camera, --camera 0"]);
    refused(&["--size", "0x10"], png, &["0x10"]);
    refused(&["--size", "100000x10"], png, &["image side is 100000", "limit"]);
    refused(&["--camera-pos", "0,0,1", "--camera-target", "0,0,1"], png, &["camera"]);
    refused(&["--step", "NaN"], png, &["cone step NaN"]);
    refused(&[], dir.join("frame.tga").to_str().expect("UTF-8"), &["frame.tga", ".png or .exr"]);
    refused(&["--sky", "/no/such/sky.hdr"], png, &["--sky /no/such/sky.hdr", "sky.hdr"]);
    refused(&["--sky", "sky.png"], png, &["sky.png", ".hdr or .exr"]);
    refused(&["--sky", "1,1,1", "--sky-intensity", "-2"], png, &["--sky-intensity -2", "not negative"]);
    refused(&["--sun", "0,-1,0"], png, &["--sun", "cornell_box", "1 punctual lights"]);
    refused(&["--bounces", "0"], png, &["bounces", "'0'"]);
    refused(&["--bounces", "9"], png, &["bounces is 9", "limit of 8"]);
    refused(&["--bounces", "all"], png, &["--bounces all", "the reference's"]);
    refused(&["--soft-shadows"], png, &["--soft-shadows", "--sun-angle DEG or --light-radius M"]);
    refused(&["--sun-angle", "1"], png, &["--sun-angle", "none of the frame's 1 lights is a directional light"]);
    refused(&["--light-radius", "-1"], png, &["light 'lamp'", "negative size"]);
    assert!(!std::path::Path::new(png).exists(), "nothing written for refused input");
    // A texture that cannot be read: a warning naming it, and with --strict a refusal.
    let scene = dir.join(format!("voxgi-cli-missing-texture-{}.gltf", std::process::id()));
    let mut document = common::gltf_docs::triangle_gltf(&common::gltf_docs::TRIANGLE, &[0, 1, 2]);
    document["images"] = serde_json::json!([{"uri": "no-such-texture.png"}]);
    document["textures"] = serde_json::json!([{"source": 0}]);
    document["materials"] = serde_json::json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    document["meshes"][0]["primitives"][0]["material"] = serde_json::json!(0);
    std::fs::write(&scene, document.to_string()).expect("scene written");
    let voxelize = |strict: bool| {
        let mut command = voxgi();
        command.args(["voxelize", "--res", "8", "--runs", "1", "--scene"]).arg(&scene);
        if strict {
            command.arg("--strict");
        }
        command.output().expect("voxgi runs")
    };
    let lenient = voxelize(false);
    let stderr = String::from_utf8_lossy(&lenient.stderr);
    assert!(
        lenient.status.success() && stderr.contains("warning:") && stderr.contains("no-such-texture.png"),
        "{stderr}"
    );
    let strict = voxelize(true);
    let stderr = String::from_utf8_lossy(&strict.stderr);
    assert!(
        !strict.status.success() && stderr.contains("--strict") && stderr.contains("no-such-texture.png"),
        "{stderr}"
    );
    std::fs::remove_file(&scene).ok();
    let output = voxgi().args(["voxelize", "--res", "3"]).output().expect("voxgi runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success() && stderr.contains("grid resolution is 3, below the minimum of 4"), "{stderr}");
    // An error is one line, its cause not repeated.
    let output = render_args(std::path::Path::new(png), &["--scene", "/no/such/scene.gltf"]).output().expect("runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    let errors: Vec<&str> = stderr.lines().filter(|line| line.starts_with("error: ")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert_eq!(errors[0].matches("/no/such/scene.gltf").count(), 1, "{stderr}");
    assert!(!stderr.contains("Caused by"), "{stderr}");
}

#[test]
fn reference_compares_a_gpu_frame_and_writes_error_maps() {
    let dir = std::env::temp_dir().join(format!("voxgi-cli-reference-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (gpu, reference) = (dir.join("gpu_ao.exr"), dir.join("ref_ao.exr"));
    let rendered = voxgi()
        .args(["render", "--output", "ao", "--size", "48x36", "--res", "32", "--runs", "0", "--out"])
        .arg(&gpu)
        .output()
        .expect("voxgi runs");
    assert!(rendered.status.success(), "{}", String::from_utf8_lossy(&rendered.stderr));
    let compared = voxgi()
        .args(["reference", "--output", "ao", "--size", "48x36", "--samples", "64", "--out"])
        .arg(&reference)
        .arg("--compare")
        .arg(&gpu)
        .output()
        .expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&compared.stdout);
    assert!(compared.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&compared.stderr));
    assert!(stdout.contains("noise") && stdout.contains("MAE") && stdout.contains("FLIP"), "{stdout}");
    let written = voxgi::output::read_linear_exr(&reference).expect("reference EXR");
    assert_eq!((written.width, written.height, written.channels), (48, 36, 1));
    assert!(written.values.iter().filter(|v| v.is_finite()).all(|v| (0.0..=1.0).contains(v)));
    for map in ["ref_ao_flip.png", "ref_ao_error.png"] {
        assert!(dir.join(map).exists(), "{map} written");
    }
    // A frame of another size is refused with both sizes named, not a panic.
    let mismatched = voxgi()
        .args(["reference", "--output", "ao", "--size", "40x30", "--samples", "4", "--out"])
        .arg(dir.join("other.exr"))
        .arg("--compare")
        .arg(&gpu)
        .output()
        .expect("voxgi runs");
    let stderr = String::from_utf8_lossy(&mismatched.stderr);
    assert!(!mismatched.status.success() && stderr.contains("48x36") && stderr.contains("40x30"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_negative_cone_step_is_clamped_with_a_warning() {
    let out = std::env::temp_dir().join(format!("voxgi-cli-step-{}.exr", std::process::id()));
    let rendered = voxgi()
        .args(["render", "--output", "ao", "--size", "32x24", "--res", "16", "--runs", "0", "--step", "-1", "--out"])
        .arg(&out)
        .output()
        .expect("voxgi runs");
    let stderr = String::from_utf8_lossy(&rendered.stderr);
    assert!(rendered.status.success(), "{stderr}");
    assert!(stderr.contains("cone step -1 is negative: clamped to 0"), "{stderr}");
    let frame = voxgi::output::read_linear_exr(&out).expect("AO written");
    let seen: Vec<f32> = frame.values.iter().copied().filter(|v| !v.is_nan()).collect();
    assert!(!seen.is_empty() && seen.iter().all(|v| (0.0..=1.0).contains(v)), "AO in [0, 1]");
    let _ = std::fs::remove_file(&out);
}

#[test]
fn bench_passes_writes_a_table_with_the_device_and_refuses_unknown_parts() {
    let dir = std::env::temp_dir().join(format!("voxgi-cli-bench-{}", std::process::id()));
    let run = voxgi()
        .args(["bench", "--what", "passes", "--size", "24x18", "--frames", "1", "--out-dir"])
        .arg(&dir)
        .output()
        .expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    let csv = std::fs::read_to_string(dir.join("passes.csv")).expect("passes.csv");
    let device = stdout.lines().find_map(|l| l.strip_prefix("device: ")).expect("device line");
    let device = device.split(';').next().expect("device name");
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.iter().all(|r| r.starts_with(&format!("\"{device}\""))), "device in every row");
    for pass in
        ["build,\"voxelize: rasterize large\"", "build,\"octree L0: bricks\"", "frame,\"cones: AO + indirect diffuse\""]
    {
        assert!(csv.contains(pass), "{pass} in\n{csv}");
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("bench.json")).expect("bench.json")).expect("JSON");
    assert!(json["passes"]["frame_ms"].as_f64().is_some_and(|ms| ms.is_finite() && ms > 0.0));
    let refused = voxgi().args(["bench", "--what", "everything"]).output().expect("voxgi runs");
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && stderr.contains("--what everything"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_dynamic_times_the_balls_grids_and_static_sums_and_skips_a_scene_without_animation() {
    let dir = std::env::temp_dir().join(format!("voxgi-cli-bench-dynamic-{}", std::process::id()));
    let args = ["bench", "--what", "dynamic", "--size", "16x16", "--frames", "1", "--max-res", "16", "--out-dir"];
    let run = voxgi().args(args).arg(&dir).arg("--ball").output().expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&run.stderr));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("bench.json")).expect("bench.json")).expect("JSON");
    let rows = &json["dynamic"]["rows"];
    // The box spans 2 units in 16 - 3 voxels; the ball 0.24 units, 2 voxels rounded up, 2 free
    // each side and 1 for the centring: 7 → an 8³ region of the 16³ volume.
    assert_eq!((rows[0]["resolution"].as_u64(), rows[1]["resolution"].as_u64()), (Some(16), Some(8)), "{json}");
    let bytes = [0, 1].map(|row| rows[row]["bytes"].as_u64().expect("bytes"));
    assert!(4 * bytes[1] < bytes[0], "{bytes:?}");
    for row in 0..3 {
        assert!(rows[row]["frame"]["median_ms"].as_f64().is_some_and(|ms| ms.is_finite() && ms > 0.0), "{json}");
    }
    // The lamp, a point light, has six views: sums kept per view take six sets of one (both of
    // 64-bit fixed-point values), and a word per node (a leaf slot is one of eight nodes of a
    // tile, and the levels above add a seventh of that) to list the changed ones.
    let sums = [1, 2].map(|row| rows[row]["sum_bytes"].as_u64().expect("sum bytes"));
    assert!(sums[1] > 0 && sums[0] > 6 * sums[1] && sums[0] < 7 * sums[1], "{sums:?}");
    assert_eq!(rows[2]["resolution"], rows[1]["resolution"], "{json}");
    let plain = voxgi().args(args).arg(&dir).output().expect("voxgi runs");
    let stdout = String::from_utf8_lossy(&plain.stdout);
    assert!(plain.status.success() && stdout.contains("has no animation to move them"), "{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}
