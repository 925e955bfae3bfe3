//! Every glTF in the shared `gltf-samples` folder (real files voxgi was not written against;
//! skipped, saying so, where the folder is absent) either renders a picture that shows the model
//! or is refused in one line naming the file. A picture shows the model where it covers at least
//! `MIN_COVERAGE` of the pixels at 64³ and 160×120 with the defaults a user gets (the scene's
//! first camera or the overview, the scene's lights or the default sun and sky, auto exposure),
//! and its lit pixels' mean display value lies in `DISPLAY_RANGE`. The table is printed.

mod common;

use std::path::{Path, PathBuf};

use common::gi::render;
use voxgi::gi::{RenderSettings, VoxelSettings};
use voxgi::scene::load_gltf;

/// The model covers at least this fraction of the image.
const MIN_COVERAGE: f64 = 0.05;
/// The mean display value (0 to 1, over the channels) of the pixels that see a lit model: not
/// black, not burnt out.
const DISPLAY_RANGE: std::ops::RangeInclusive<f64> = 0.15..=0.85;
const SIZE: (u32, u32) = (160, 120);

fn gltf_files(dir: &Path, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            gltf_files(&path, found);
        } else if path.extension().is_some_and(|e| e == "gltf" || e == "glb") {
            found.push(path);
        }
    }
}

#[test]
fn every_sample_renders_a_readable_picture_or_is_refused_in_one_line() {
    let Some(dir) = common::shared_assets("gltf-samples") else { return };
    let mut files = Vec::new();
    gltf_files(&dir, &mut files);
    files.sort();
    assert!(!files.is_empty(), "{} holds no glTF files", dir.display());
    let ctx = common::context();
    let mut failures = Vec::new();
    println!("{:<58} {:>8} {:>8} {:>8}  result", "file", "covered", "display", "EV");
    for file in &files {
        let name = file.strip_prefix(&dir).unwrap_or(file).display().to_string();
        let scene = match load_gltf(file) {
            Ok(scene) => scene,
            Err(error) => {
                let message = error.to_string();
                println!("{name:<58} {:>26}  refused: {message}", "");
                let file_name = file.file_name().and_then(|n| n.to_str()).unwrap_or_default();
                if message.contains('\n') || !message.contains(file_name) {
                    failures.push(format!("{name}: the refusal is not one line naming the file: {message}"));
                }
                continue;
            }
        };
        let camera = scene.default_camera(SIZE.0 as f32 / SIZE.1 as f32, None);
        let settings = RenderSettings { width: SIZE.0, height: SIZE.1, auto_exposure: true, ..Default::default() };
        let voxels = VoxelSettings { resolution: 64, ..Default::default() };
        let frame = render(&ctx, &scene, &voxels, &camera, &settings);
        let pixels = frame.report.linear.len() as f64;
        let seen: Vec<usize> =
            (0..frame.report.linear.len()).filter(|&i| !frame.report.linear[i][0].is_nan()).collect();
        let lit: Vec<usize> =
            seen.iter().copied().filter(|&i| frame.report.linear[i][..3].iter().any(|&v| v > 0.0)).collect();
        let coverage = seen.len() as f64 / pixels;
        let display =
            lit.iter().map(|&i| frame.report.display[i][..3].iter().map(|&v| f64::from(v)).sum::<f64>()).sum::<f64>()
                / (lit.len().max(1) * 3 * 255) as f64;
        let ev = frame.report.exposure.map_or(f32::NAN, |reading| reading.ev);
        let readable = coverage >= MIN_COVERAGE && DISPLAY_RANGE.contains(&display);
        println!(
            "{name:<58} {:>7.1}% {display:>8.3} {ev:>+8.2}  {}",
            100.0 * coverage,
            if readable { "shown" } else { "NOT READABLE" }
        );
        if !readable {
            failures.push(format!(
                "{name}: covers {:.1} % of the image, lit pixels' mean display {display:.3}",
                100.0 * coverage
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
