//! Golden tests: the cone tracer's AO and indirect diffuse on the built-in Cornell box (with its
//! lamp), and its specular light on the box with a glossy metal floor, at the default settings,
//! against the CPU ray-traced reference rendered here with the same camera and conventions.
//!
//! The thresholds sit between the error measured at the default settings and the error of the
//! same frame with a deliberately broken cone tracer (each glsl change tried): mip level one too
//! coarse (m = log2 d) fails AO (MAE 0.079, FLIP 0.18) and indirect (MAE 0.067, mean −30 %); one
//! too fine (m = log2 d − 2) fails indirect (MAE 0.066, correlation 0.75); AO = 1 everywhere and
//! AO × 6/5, no indirect light and half of it fail as computed here.

mod common;

use common::gi::render;
use common::*;
use glam::Vec4;
use voxgi::gi::{LightSource, Output, RenderSettings, VoxelSettings};
use voxgi::reference::{
    Display, ImageError, RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, compare, render_with_noise,
};
use voxgi::scene::{Camera, Light, Material, Scene, cornell};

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
/// Measured: MAE 0.044, FLIP 0.34, mean −13.7 %, correlation 0.86. Lit-side lobes darken the
/// box (the bench's 160×120 sweep: −15 % with them, −9.5 % without): its cones no longer gather
/// the radiance of voxels they see from behind, among them the surface they start from, whose
/// opacity they still see.
const INDIRECT_MAX_MAE: f64 = 0.06;
const INDIRECT_MAX_FLIP: f64 = 0.4;
const INDIRECT_MAX_MEAN_ERROR: f64 = 0.17;
const INDIRECT_MIN_CORRELATION: f64 = 0.8;

/// Directions per pixel for each seed of the specular reference.
const SPECULAR_SAMPLES: u32 = 512;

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

/// The Cornell box with its floor a glossy white metal (roughness `roughness`).
fn glossy_floor_box(roughness: f32) -> Scene {
    let mut scene = cornell::cornell_box();
    let floor = scene.materials.len();
    scene.materials.push(Material {
        name: "glossy floor".into(),
        base_color: Vec4::new(0.9, 0.9, 0.9, 1.0),
        metallic: 1.0,
        roughness,
        ..Default::default()
    });
    scene.meshes[0].primitives[0].material = floor;
    scene
}

fn reference(scene: &Scene, output: ReferenceOutput, samples: u32) -> (Vec<f32>, f64) {
    let ao_radius = RenderSettings::default().ao_radius_within(&scene.bounds()) as f32;
    let settings = ReferenceSettings {
        width: WIDTH,
        height: HEIGHT,
        output,
        samples,
        seed: 11,
        ao_radius,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    };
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

#[test]
fn cone_traced_specular_light_on_a_glossy_floor_matches_the_ray_traced_reference() {
    for (roughness, max_relative_mae, max_mean_error) in SPECULAR_LIMITS {
        let scene = glossy_floor_box(roughness);
        // Two seeds, so that the reference's own noise over the floor is known.
        let [first, second] = [11, 12].map(|seed| specular_reference(&scene, seed));
        let mut truth: Vec<f32> = first.iter().zip(&second).map(|(a, b)| 0.5 * (a + b)).collect();
        let mut gpu = gpu_frame(&scene, Output::Specular);
        // Only the glossy floor: the rough walls' wide lobes are a different question.
        let floor = floor_pixels(&scene);
        let (mut noise, mut values) = (0.0f64, 0usize);
        for (i, on_floor) in floor.iter().enumerate() {
            if *on_floor {
                for c in 3 * i..3 * i + 3 {
                    noise += f64::from((first[c] - second[c]).abs() / 2.0);
                    values += 1;
                }
            } else {
                truth[3 * i..3 * i + 3].fill(f32::NAN);
                gpu[3 * i..3 * i + 3].fill(f32::NAN);
            }
        }
        let noise = noise / values.max(1) as f64;
        let display = Display::Tonemapped { exposure: 0.0 };
        let measured = error(&gpu, &truth, 3, display);
        describe(&format!("cone-traced specular on the floor, roughness {roughness}"), &measured);
        let relative_mae = measured.relative_mae.expect("the floor reflects the lit walls");
        let noise_share = noise / (measured.mae / relative_mae);
        println!("relative MAE {relative_mae:.3}; the reference's noise {noise_share:.4} of its mean");
        assert!(measured.pixels > 800, "{} floor pixels", measured.pixels);
        assert!(noise_share < max_relative_mae / 5.0, "the reference is too noisy to judge");
        let fails = |e: &ImageError| {
            e.relative_mae.unwrap_or(f64::INFINITY) > max_relative_mae
                || e.relative_mean_error.unwrap_or(f64::INFINITY).abs() > max_mean_error
        };
        assert!(!fails(&measured), "roughness {roughness}: relative MAE {relative_mae}");
        // Half the reflection, or none, fails them.
        for (what, factor) in [("specular × 1/2", 0.5), ("no specular", 0.0)] {
            let wrong: Vec<f32> = gpu.iter().map(|v| v * factor).collect();
            assert!(fails(&error(&wrong, &truth, 3, display)), "{what} passes at roughness {roughness}");
        }
    }
}

/// The floor's roughness in the specular golden test with the relative MAE and mean error its
/// reflection must stay within. Measured (lavapipe, 128³): roughness 0.1 (a near mirror)
/// relative MAE 0.18, mean −2.5 %; roughness 0.4 (a glossy blur) 0.41, mean −29 %: a relative
/// MAE of 0.25 holds for the first only.
const SPECULAR_LIMITS: [(f32, f64, f64); 2] = [(0.1, 0.25, 0.1), (0.4, 0.5, 0.35)];

/// The reference's specular image of `scene` from one seed.
fn specular_reference(scene: &Scene, seed: u64) -> Vec<f32> {
    let settings = ReferenceSettings {
        width: WIDTH,
        height: HEIGHT,
        output: ReferenceOutput::Specular,
        samples: SPECULAR_SAMPLES,
        seed,
        ao_radius: 1.0,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    };
    voxgi::reference::render(&RayScene::new(scene), &camera(scene), &lights(scene), &settings, &|_| {}).values
}

/// Which pixels of the test frame see the floor (y = −1), by a CPU ray cast.
fn floor_pixels(scene: &Scene) -> Vec<bool> {
    let camera = camera(scene);
    let rays = RayScene::new(scene);
    (0..HEIGHT)
        .flat_map(|y| (0..WIDTH).map(move |x| (x, y)))
        .map(|(x, y)| {
            let (origin, direction) = voxgi::reference::primary_ray(&camera, WIDTH, HEIGHT, x, y);
            rays.nearest(origin, direction, f32::INFINITY).is_some_and(|(_, surface)| surface.position.y < -1.0 + 1e-3)
        })
        .collect()
}
