//! Golden tests: the cone tracer's AO and indirect diffuse on the built-in Cornell box (with its
//! lamp) at the default settings, against the CPU ray-traced reference rendered here with the
//! same camera and conventions.
//!
//! The thresholds sit between the error measured at the default settings and the error of the
//! same frame with a deliberately broken cone tracer (each glsl change tried): mip level one too
//! coarse (m = log2 d) fails AO (MAE 0.079, FLIP 0.18) and indirect (MAE 0.067, mean −30 %); one
//! too fine (m = log2 d − 2) fails indirect (MAE 0.066, correlation 0.75); AO = 1 everywhere and
//! AO × 6/5, no indirect light and half of it fail as computed here.

mod common;

use common::gi::render;
use common::*;
use voxgi::gi::{LightSource, Output, RenderSettings, VoxelSettings};
use voxgi::reference::{Display, ImageError, RayScene, ReferenceOutput, ReferenceSettings, compare, render_with_noise};
use voxgi::scene::{Camera, Light, Scene, cornell};

const WIDTH: u32 = 128;
const HEIGHT: u32 = 96;

/// Hemisphere directions per pixel for each of the reference's two seeds: enough that its
/// estimated noise stays a small fraction of every threshold (asserted below).
const AO_SAMPLES: u32 = 256;
const INDIRECT_SAMPLES: u32 = 1024;

/// Measured at 128³ with 6 cones (lavapipe): MAE 0.024, FLIP 0.061, mean −1.9 %, correlation
/// 0.91. AO = 1 everywhere scores MAE 0.062 and FLIP 0.14.
const AO_MAX_MAE: f64 = 0.045;
const AO_MAX_FLIP: f64 = 0.1;
const AO_MIN_CORRELATION: f64 = 0.88;
/// Measured: MAE 0.043, FLIP 0.34, mean −8.6 %, correlation 0.85.
const INDIRECT_MAX_MAE: f64 = 0.06;
const INDIRECT_MAX_FLIP: f64 = 0.4;
const INDIRECT_MAX_MEAN_ERROR: f64 = 0.15;
const INDIRECT_MIN_CORRELATION: f64 = 0.8;

fn camera(scene: &Scene) -> Camera {
    Camera::framing(&scene.bounds(), 45f32.to_radians(), WIDTH as f32 / HEIGHT as f32)
}

fn lights(scene: &Scene) -> Vec<Light> {
    LightSource::Scene.lights_on(scene)
}

/// The GPU frame of `output` at the default settings, as `channels` values per pixel.
fn gpu_frame(scene: &Scene, output: Output) -> Vec<f32> {
    gpu_frame_with(scene, RenderSettings { output, ..Default::default() })
}

/// Like [`gpu_frame`], of `settings` (at the tests' image size).
fn gpu_frame_with(scene: &Scene, settings: RenderSettings) -> Vec<f32> {
    let ctx = context();
    let settings = RenderSettings { width: WIDTH, height: HEIGHT, ..settings };
    let frame = render(&ctx, scene, &VoxelSettings::default(), &camera(scene), &settings);
    frame.report.linear.iter().flat_map(|p| p[..settings.output.channels()].to_vec()).collect()
}

fn reference(scene: &Scene, output: ReferenceOutput, samples: u32) -> (Vec<f32>, f64) {
    let ao_radius = RenderSettings::default().ao_radius_within(&scene.bounds()) as f32;
    let settings = ReferenceSettings { width: WIDTH, height: HEIGHT, output, samples, seed: 11, ao_radius };
    let rays = RayScene::new(scene);
    let (image, noise) = render_with_noise(&rays, &camera(scene), &lights(scene), &settings, &|_| {});
    (image.values, noise.mae)
}

fn error(test: &[f32], reference: &[f32], channels: usize, display: Display) -> ImageError {
    compare(test, reference, channels, (WIDTH, HEIGHT), display)
}

fn describe(what: &str, e: &ImageError) {
    println!(
        "{what}: MAE {:.4}, RMSE {:.4}, mean {:+.1} %, correlation {:.3}, FLIP {:.4} over {} pixels ({} seen by one only)",
        e.mae,
        e.rmse,
        100.0 * e.relative_mean_error.unwrap_or(f64::NAN),
        e.correlation.unwrap_or(0.0),
        e.flip,
        e.pixels,
        e.coverage_mismatch
    );
}

#[test]
fn cone_traced_ao_matches_the_ray_traced_reference() {
    let scene = cornell::cornell_box();
    let (truth, noise) = reference(&scene, ReferenceOutput::Ao, AO_SAMPLES);
    println!("reference AO noise: MAE {noise:.5}");
    assert!(noise < AO_MAX_MAE / 10.0, "the reference is too noisy to judge: {noise}");
    let gpu = gpu_frame(&scene, Output::Ao);
    let measured = error(&gpu, &truth, 1, Display::Unit);
    describe("cone-traced AO", &measured);
    // The same camera and conventions: the two agree on which pixels see the box (silhouette
    // pixels whose centre grazes an edge may differ).
    assert!(measured.coverage_mismatch <= measured.pixels / 500, "{} pixels disagree", measured.coverage_mismatch);
    assert!(measured.mae <= AO_MAX_MAE, "MAE {}", measured.mae);
    assert!(measured.flip <= AO_MAX_FLIP, "FLIP {}", measured.flip);
    assert!(measured.correlation.unwrap_or(0.0) >= AO_MIN_CORRELATION, "correlation {:?}", measured.correlation);

    // AO that ignored every occluder (1 everywhere), or all weights × 6/5, fails them.
    let open: Vec<f32> = gpu.iter().map(|v| if v.is_finite() { 1.0 } else { *v }).collect();
    let overweighted: Vec<f32> = gpu.iter().map(|v| v * 1.2).collect();
    for (what, wrong) in [("AO = 1", open), ("AO × 6/5", overweighted)] {
        let e = error(&wrong, &truth, 1, Display::Unit);
        describe(what, &e);
        let correlation = e.correlation.unwrap_or(0.0);
        assert!(
            e.mae > AO_MAX_MAE || e.flip > AO_MAX_FLIP || correlation < AO_MIN_CORRELATION,
            "{what} passes the thresholds"
        );
    }
}

#[test]
fn cone_traced_indirect_light_matches_the_ray_traced_reference() {
    let scene = cornell::cornell_box();
    let (truth, noise) = reference(&scene, ReferenceOutput::Indirect, INDIRECT_SAMPLES);
    println!("reference indirect noise: MAE {noise:.5}");
    assert!(noise < INDIRECT_MAX_MAE / 5.0, "the reference is too noisy to judge: {noise}");
    let gpu = gpu_frame(&scene, Output::Indirect);
    let display = Display::Tonemapped { exposure: 0.0 };
    let within_thresholds = |what: &str, frame: &[f32]| {
        let measured = error(frame, &truth, 3, display);
        describe(what, &measured);
        assert!(measured.coverage_mismatch <= measured.pixels / 500, "{} pixels disagree", measured.coverage_mismatch);
        let mean_error = measured.relative_mean_error.expect("the reference is lit").abs();
        assert!(measured.mae <= INDIRECT_MAX_MAE, "{what}: MAE {}", measured.mae);
        assert!(measured.flip <= INDIRECT_MAX_FLIP, "{what}: FLIP {}", measured.flip);
        assert!(mean_error <= INDIRECT_MAX_MEAN_ERROR, "{what}: mean off by {mean_error}");
        let correlation = measured.correlation.unwrap_or(0.0);
        assert!(correlation >= INDIRECT_MIN_CORRELATION, "{what}: correlation {correlation}");
    };
    within_thresholds("cone-traced indirect", &gpu);
    // Light injected from maps a quarter of the shadow maps' side (a sixteenth of the texels)
    // keeps the frame as close to the reference.
    let indirect = RenderSettings { output: Output::Indirect, ..Default::default() };
    let strided = RenderSettings { injection_stride: 4, ..indirect.clone() };
    within_thresholds("indirect, injection stride 4", &gpu_frame_with(&scene, strided));
    // So do packed radiance bricks: colour in 32 bits, the opacity from the 8-bit opacity bricks.
    let packed = RenderSettings { packed_radiance: true, ..indirect };
    within_thresholds("indirect, packed radiance", &gpu_frame_with(&scene, packed));

    // No bounce at all, or half the gathered light, fails them.
    let dark: Vec<f32> = gpu.iter().map(|v| if v.is_finite() { 0.0 } else { *v }).collect();
    let halved: Vec<f32> = gpu.iter().map(|v| v * 0.5).collect();
    for (what, wrong) in [("no indirect light", dark), ("indirect × 1/2", halved)] {
        let e = error(&wrong, &truth, 3, display);
        describe(what, &e);
        let mean = e.relative_mean_error.unwrap_or(f64::INFINITY).abs();
        assert!(
            e.mae > INDIRECT_MAX_MAE
                || e.flip > INDIRECT_MAX_FLIP
                || mean > INDIRECT_MAX_MEAN_ERROR
                || e.correlation.unwrap_or(0.0) < INDIRECT_MIN_CORRELATION,
            "{what} passes the thresholds"
        );
    }
}
