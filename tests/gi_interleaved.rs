//! Interleaved cones against the CPU ray-traced reference, on a scene where one layout for every
//! pixel fails: a floor under a small emissive square, lit by nothing else. With one layout the
//! square's light reaches the floor only where it falls inside a cone's kernel, so it shows as
//! six bright blobs with dark between, and the floor's own voxels in the outer cones' kernels
//! darken it (its indirect light about a quarter dark). With each pixel of a 4 × 4 tile tracing
//! its own copy of the layout, clipped kernels and the diffuse filter (the defaults), the
//! floor's indirect light must come within a relative MAE and a mean error of the reference that
//! the fixed layout, the negative control, exceeds.

mod common;

use common::gi::render;
use common::*;
use glam::{Vec3, Vec4};
use voxgi::gi::{LightSource, Output, RenderSettings, VoxelSettings};
use voxgi::reference::{
    Display, ImageError, RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, compare, render_with_noise,
};
use voxgi::scene::shapes::quad;
use voxgi::scene::{Camera, Material, Scene};

const WIDTH: u32 = 96;
const HEIGHT: u32 = 72;
/// Hemisphere directions per pixel for each of the reference's two seeds.
const SAMPLES: u32 = 2048;

/// Measured (lavapipe, 128³): interleaved relative MAE 0.25, mean −2.4 %; one fixed layout
/// 0.32, mean −24 %.
const MAX_RELATIVE_MAE: f64 = 0.3;
const MAX_MEAN_ERROR: f64 = 0.1;

/// A 4 × 4 floor of albedo 0.5 and, 1 above its centre, a 0.5 × 0.5 square of radiance 1.
fn lamp_over_floor() -> Scene {
    let v = Vec3::new;
    let floor = quad([v(-2.0, 0.0, 2.0), v(2.0, 0.0, 2.0), v(2.0, 0.0, -2.0), v(-2.0, 0.0, -2.0)], 0);
    let lamp = quad([v(-0.25, 1.0, -0.25), v(0.25, 1.0, -0.25), v(0.25, 1.0, 0.25), v(-0.25, 1.0, 0.25)], 1);
    let grey = Vec4::new(0.5, 0.5, 0.5, 1.0);
    let materials = vec![
        Material { base_color: grey, ..Default::default() },
        Material { base_color: grey, emissive: Vec3::ONE, ..Default::default() },
    ];
    Scene::from_primitives("lamp over a floor", vec![floor, lamp], materials)
}

fn camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 2.5, 3.0), Vec3::ZERO, Vec3::Y, 45f32.to_radians())
}

fn indirect(scene: &Scene, settings: RenderSettings) -> Vec<f32> {
    let ctx = context();
    let settings = RenderSettings {
        width: WIDTH,
        height: HEIGHT,
        output: Output::Indirect,
        lights: LightSource::Custom(Vec::new()),
        ..settings
    };
    let frame = render(&ctx, scene, &VoxelSettings::default(), &camera(), &settings);
    frame.report.linear.iter().flat_map(|p| p[..3].to_vec()).collect()
}

fn describe(what: &str, e: &ImageError) {
    println!(
        "{what}: relative MAE {:.3}, mean {:+.1} %, correlation {:.3}, FLIP {:.4} over {} pixels",
        e.relative_mae.unwrap_or(f64::NAN),
        100.0 * e.relative_mean_error.unwrap_or(f64::NAN),
        e.correlation.unwrap_or(0.0),
        e.flip,
        e.pixels
    );
}

#[test]
fn interleaved_cones_see_a_small_lamp_as_the_reference_does() {
    let scene = lamp_over_floor();
    let settings = ReferenceSettings {
        width: WIDTH,
        height: HEIGHT,
        output: ReferenceOutput::Indirect,
        samples: SAMPLES,
        seed: 5,
        ao_radius: 1.0,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    };
    let (truth, noise) = render_with_noise(&RayScene::new(&scene), &camera(), &[], &settings, &|_| {});
    let error =
        |frame: &[f32]| compare(frame, &truth.values, 3, (WIDTH, HEIGHT), Display::Tonemapped { exposure: 0.0 });
    let interleaved = error(&indirect(&scene, RenderSettings::default()));
    describe("interleaved cones", &interleaved);
    let fixed = error(&indirect(&scene, RenderSettings { interleaved_cones: false, ..Default::default() }));
    describe("one fixed layout", &fixed);
    let reference_mean = truth.values.iter().filter(|v| v.is_finite()).map(|&v| f64::from(v)).sum::<f64>()
        / truth.values.iter().filter(|v| v.is_finite()).count() as f64;
    println!("reference noise MAE {:.5} (relative {:.4})", noise.mae, noise.mae / reference_mean);
    assert!(noise.mae / reference_mean < MAX_RELATIVE_MAE / 5.0, "the reference is too noisy to judge");

    let fails = |e: &ImageError| {
        e.relative_mae.unwrap_or(f64::INFINITY) > MAX_RELATIVE_MAE
            || e.relative_mean_error.unwrap_or(f64::INFINITY).abs() > MAX_MEAN_ERROR
    };
    assert!(!fails(&interleaved), "interleaved cones miss the thresholds");
    assert!(fails(&fixed), "the negative control passes: the test cannot tell the layouts apart");
}
