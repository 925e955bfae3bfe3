//! Soft shadows of lights with a size (`Light::size`, `RenderSettings::soft_shadows`).
//!
//! - The reference's area lights against quadrature: a slab over a floor, lit by a sun 20° wide
//!   and by a sphere, the floor's direct light across the penumbrae equals ρ/π · C·I · n·l times
//!   the visible fraction of the light's cone, integrated here on a fine grid of its solid angle
//!   with an exact ray–box test (nothing shared with the reference but the convention).
//! - The GPU's cone-traced shadows against that reference, each light on both structures: the
//!   relative MAE of the direct light stays within `SOFT_MAE`, and the negative control, the
//!   hard shadow maps against the same soft reference, errs at least `CONTROL_RATIO` times more.
//! - Left out: soft shadows with no light of a size record the shadow-mapped pass and note the
//!   cone-traced one skipped, and the other way round.
//! - Refused: a negative, non-finite or (for a sun) wider than 90° size, naming the light.
//! - A sun 40° wide 10° above the horizon: on the floor upwind of the slab both see the share of
//!   its disk above the horizon (0.80 by quadrature), not all of it.
//! - Extreme: a sun at the horizon, a receiver inside its sphere light, a size of 1e-6: finite,
//!   within [0, the unshadowed light].
//!
//! Every frame runs under validation and asserts that it reported nothing.

mod common;

use std::f32::consts::PI;

use common::gi::{nearest_hit, render};
use common::*;
use glam::{Vec3, Vec4};
use voxgi::gi::{LightSource, Output, RenderSettings, StructureKind, VoxelSettings};
use voxgi::reference::{RayScene, ReferenceOutput, ReferenceSettings, primary_ray, render_with_noise};
use voxgi::scene::{Camera, Light, LightKind, MAX_LIGHT_ANGULAR_DIAMETER, Material, Scene, shapes};

const ALBEDO: f32 = 0.6;
const WIDTH: u32 = 64;
const HEIGHT: u32 = 48;

/// The slab's box: 0.6 across x, 0.1 thick, 1.2 deep, its bottom 0.35 above the floor.
const SLAB_MIN: Vec3 = Vec3::new(-0.3, 0.35, -0.6);
const SLAB_MAX: Vec3 = Vec3::new(0.3, 0.45, 0.6);

/// A floor of side 2 at y = 0 under a slab whose shadow the lights throw beside it.
fn slab_over_floor() -> Scene {
    let v = Vec3::new;
    let floor = shapes::quad([v(-1., 0., 1.), v(1., 0., 1.), v(1., 0., -1.), v(-1., 0., -1.)], 0);
    let slab = shapes::closed_box((SLAB_MIN + SLAB_MAX) / 2.0, SLAB_MAX - SLAB_MIN, 0);
    let material = Material { base_color: Vec4::new(ALBEDO, ALBEDO, ALBEDO, 1.0), ..Default::default() };
    Scene::from_primitives("slab over floor", vec![floor, slab], vec![material])
}

/// A sun 20° wide from the −x side, 39° from the zenith: the slab's shadow falls on +x.
fn wide_sun() -> Light {
    Light { size: 20f32.to_radians(), ..Light::directional("sun", Vec3::new(0.8, -1.0, 0.0), Vec3::ONE, 3.0) }
}

/// A sphere of radius 0.25 up and to the +x side: the shadow falls on −x.
fn sphere_light() -> Light {
    Light { size: 0.25, ..Light::point("sphere", Vec3::new(0.5, 1.6, 0.0), Vec3::ONE, 3.0) }
}

fn camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 2.2, 0.9), Vec3::new(0.0, 0.0, 0.05), Vec3::Y, 60f32.to_radians())
}

fn settings(light: &Light, soft_shadows: bool) -> RenderSettings {
    RenderSettings {
        width: WIDTH,
        height: HEIGHT,
        output: Output::Direct,
        shadow_map_size: 512,
        lights: LightSource::Custom(vec![light.clone()]),
        soft_shadows,
        ..Default::default()
    }
}

/// The reference's direct light (rgb per pixel).
fn reference(light: &Light, scene: &Scene, samples: u32) -> Vec<f32> {
    let settings = ReferenceSettings {
        width: WIDTH,
        height: HEIGHT,
        output: ReferenceOutput::Direct,
        samples,
        seed: 3,
        ao_radius: 1.0,
        sky: None,
        bounces: Default::default(),
    };
    render_with_noise(&RayScene::new(scene), &camera(), std::slice::from_ref(light), &settings, &|_| {}).0.values
}

/// Each pixel whose centre ray sees the floor (not the slab) away from its edges: its index and
/// the point it sees.
fn floor_pixels(scene: &Scene) -> Vec<(usize, Vec3)> {
    let camera = camera();
    let mut pixels = Vec::new();
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let (_, ray) = primary_ray(&camera, WIDTH, HEIGHT, x, y);
            if ray.y >= 0.0 {
                continue;
            }
            let t = -camera.position.y / ray.y;
            let point = camera.position + ray * t;
            let seen = nearest_hit(scene, camera.position, ray).is_some_and(|hit| (hit - t).abs() < 1e-4);
            if seen && point.x.abs() < 0.95 && point.z.abs() < 0.95 {
                pixels.push(((y * WIDTH + x) as usize, point));
            }
        }
    }
    pixels
}

/// The direct light `light` gives the floor (normal +y) at `point` where it sees all of it:
/// ρ/π · C·I · n·l (/ d² for a sphere).
fn unshadowed(light: &Light, point: Vec3) -> f32 {
    let intensity = light.color.x * light.intensity * ALBEDO / PI;
    match light.kind {
        LightKind::Directional => intensity * (-light.direction.y).max(0.0),
        _ => {
            let offset = light.position - point;
            intensity * (offset.normalize().y).max(0.0) / offset.length_squared()
        }
    }
}

/// The visible fraction of `light` at `point` on the floor: directions on a `GRID`² grid over
/// the solid angle of its cone (uniform in the cosine and the azimuth, midpoints), each tested
/// against the slab's box exactly.
fn quadrature_visibility(light: &Light, point: Vec3) -> f32 {
    const GRID: usize = 400;
    let (axis, distance) = match light.kind {
        LightKind::Directional => (-light.direction, f32::INFINITY),
        _ => ((light.position - point).normalize(), light.position.distance(point)),
    };
    let half_angle = light.subtended_half_angle(distance);
    let tangent = axis.cross(if axis.x.abs() < 0.9 { Vec3::X } else { Vec3::Z }).normalize();
    let bitangent = axis.cross(tangent);
    let mut seen = 0usize;
    for i in 0..GRID {
        let cosine = 1.0 - (i as f32 + 0.5) / GRID as f32 * (1.0 - half_angle.cos());
        let sine = (1.0 - cosine * cosine).max(0.0).sqrt();
        for j in 0..GRID {
            let phi = 2.0 * PI * (j as f32 + 0.5) / GRID as f32;
            let direction = tangent * (sine * phi.cos()) + bitangent * (sine * phi.sin()) + axis * cosine;
            if direction.y > 0.0 && !hits_slab(point, direction) {
                seen += 1;
            }
        }
    }
    seen as f32 / (GRID * GRID) as f32
}

/// Whether the ray from `origin` along `direction` meets the slab's box (slab test).
fn hits_slab(origin: Vec3, direction: Vec3) -> bool {
    let inverse = direction.recip();
    let (a, b) = ((SLAB_MIN - origin) * inverse, (SLAB_MAX - origin) * inverse);
    let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
    far >= near.max(0.0)
}

/// Visibility (the value over the unshadowed light) at each floor pixel.
fn visibilities(light: &Light, values: &[f32], pixels: &[(usize, Vec3)]) -> Vec<f32> {
    pixels.iter().map(|&(index, point)| values[3 * index] / unshadowed(light, point)).collect()
}

/// The mean |a − b| over the pixels where either is shadowed (below 0.98).
fn shadow_error(a: &[f32], b: &[f32]) -> (f64, usize) {
    let shadowed: Vec<f64> =
        a.iter().zip(b).filter(|(a, b)| a.min(**b) < 0.98).map(|(a, b)| f64::from((a - b).abs())).collect();
    (shadowed.iter().sum::<f64>() / shadowed.len().max(1) as f64, shadowed.len())
}

#[test]
fn the_references_area_lights_match_quadrature() {
    let scene = slab_over_floor();
    let pixels = floor_pixels(&scene);
    for light in [wide_sun(), sphere_light()] {
        let truth = visibilities(&light, &reference(&light, &scene, 256), &pixels);
        let exact: Vec<f32> = pixels.iter().map(|&(_, point)| quadrature_visibility(&light, point)).collect();
        let penumbra = exact.iter().filter(|v| (0.05..0.95).contains(*v)).count();
        let (error, shadowed) = shadow_error(&truth, &exact);
        let worst = truth.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f32::max);
        println!(
            "{}: {shadowed} shadowed pixels, {penumbra} in the penumbra, mean error {error:.4}, worst {worst:.4}",
            light.name
        );
        assert!(penumbra >= 40, "{}: the penumbra covers {penumbra} pixels", light.name);
        assert!(error <= 0.01 && worst <= 0.05, "{}: mean {error:.4}, worst {worst:.4}", light.name);
    }
}

#[test]
fn cone_traced_soft_shadows_follow_the_reference() {
    let ctx = context();
    let scene = slab_over_floor();
    let pixels = floor_pixels(&scene);
    for light in [wide_sun(), sphere_light()] {
        let truth = visibilities(&light, &reference(&light, &scene, 256), &pixels);
        for structure in [StructureKind::Octree, StructureKind::Dense] {
            let voxels = VoxelSettings { resolution: 64, structure, ..Default::default() };
            let error_of = |soft: bool| {
                let frame = render(&ctx, &scene, &voxels, &camera(), &settings(&light, soft));
                let values: Vec<f32> = frame.report.linear.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
                let seen = visibilities(&light, &values, &pixels);
                let (error, shadowed) = shadow_error(&seen, &truth);
                let mean = seen.iter().zip(&truth).map(|(a, b)| f64::from(a - b)).sum::<f64>() / pixels.len() as f64;
                println!(
                    "{} {structure:?} {}: visibility error {error:.4} over {shadowed} pixels, mean {mean:+.4}",
                    light.name,
                    if soft { "cones" } else { "shadow maps" },
                );
                error
            };
            let (soft, hard) = (error_of(true), error_of(false));
            assert!(soft <= SOFT_ERROR, "{} {structure:?}: visibility error {soft:.4}", light.name);
            assert!(
                hard >= CONTROL_RATIO * soft,
                "{} {structure:?}: the control {hard:.4} against {soft:.4}",
                light.name
            );
        }
    }
}

/// The cones' mean visibility error over the shadowed floor. Measured (lavapipe, 64³, 64 × 48):
/// 0.069 (octree) and 0.066 (dense) under the sun, 0.054 and 0.054 under the sphere; what is left
/// is mostly the conservative voxels' margin, a voxel (0.03) more slab on every side.
const SOFT_ERROR: f64 = 0.09;
/// The shadow maps' error over the same pixels is at least this many times the cones'.
/// Measured: 0.153 under the sun, 0.149 under the sphere (2.2 to 2.8 times).
const CONTROL_RATIO: f64 = 1.8;

#[test]
fn a_half_set_sun_is_seen_only_above_the_horizon() {
    let ctx = context();
    let scene = slab_over_floor();
    let elevation = 10f32.to_radians();
    let to_sun = Vec3::new(-elevation.cos(), elevation.sin(), 0.0);
    let sun = Light { size: 40f32.to_radians(), ..Light::directional("low sun", -to_sun, Vec3::ONE, 3.0) };
    // Upwind of the slab (on its −x side, the sun's) nothing but the floor hides the sun.
    let pixels: Vec<(usize, Vec3)> = floor_pixels(&scene).into_iter().filter(|(_, p)| p.x < -0.4).collect();
    let exact: Vec<f32> = pixels.iter().map(|&(_, point)| quadrature_visibility(&sun, point)).collect();
    let share = exact.iter().sum::<f32>() / exact.len() as f32;
    assert!((0.75..0.85).contains(&share), "the control: the disk's share above the horizon is {share}");
    let truth = visibilities(&sun, &reference(&sun, &scene, 256), &pixels);
    let voxels = VoxelSettings { resolution: 64, ..Default::default() };
    let frame = render(&ctx, &scene, &voxels, &camera(), &settings(&sun, true));
    let values: Vec<f32> = frame.report.linear.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let seen = visibilities(&sun, &values, &pixels);
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    println!("share {share:.4}: reference {:.4}, cones {:.4} over {} pixels", mean(&truth), mean(&seen), pixels.len());
    assert!((mean(&truth) - share).abs() < 0.01, "reference {:.4} against {share:.4}", mean(&truth));
    assert!((mean(&seen) - share).abs() < HORIZON_TOLERANCE, "cones {:.4} against {share:.4}", mean(&seen));
}

/// The cones' mean visibility of the half-set sun lies this close to its share above the
/// horizon. Measured (lavapipe, 64³): 0.797 against a share of 0.802 (the reference 0.802;
/// without the share the cones saw 0.994 of the sun).
const HORIZON_TOLERANCE: f32 = 0.05;

#[test]
fn soft_shadows_are_recorded_only_for_lights_with_a_size() {
    let ctx = context();
    let scene = slab_over_floor();
    let voxels = VoxelSettings { resolution: 32, ..Default::default() };
    let soft = "direct light: cone-traced soft shadows";
    let point = Light { size: 0.0, ..sphere_light() };
    let frame = render(&ctx, &scene, &voxels, &camera(), &settings(&point, true));
    assert!(frame.recorded().contains(&"direct light") && !frame.recorded().contains(&soft), "{:?}", frame.recorded());
    let why = frame.skip_reason(soft).expect("noted as skipped");
    assert!(why.contains("no light has a size"), "{why}");
    let off = render(&ctx, &scene, &voxels, &camera(), &settings(&sphere_light(), false));
    assert!(!off.recorded().contains(&soft) && off.skip_reason(soft).is_none(), "{:?}", off.recorded());
    let on = render(&ctx, &scene, &voxels, &camera(), &settings(&sphere_light(), true));
    assert!(on.recorded().contains(&soft) && !on.recorded().contains(&"direct light"), "{:?}", on.recorded());
    assert_eq!(on.report.frame.bytes(), off.report.frame.bytes(), "the cones allocate nothing");
}

#[test]
fn sizes_that_cannot_be_lit_are_refused_by_name() {
    let refused = |light: Light, expected: &str| {
        let message = light.validate().expect_err("refused");
        assert!(message.contains(expected), "{}: {message}", light.name);
        let mut scene = slab_over_floor();
        scene.lights = vec![light];
        let error = scene.validate().expect_err("the scene is refused").to_string();
        assert!(error.contains(&scene.lights[0].name), "{error}");
    };
    refused(Light { size: -0.1, ..sphere_light() }, "negative size");
    refused(Light { size: f32::NAN, ..sphere_light() }, "non-finite");
    refused(Light { size: f32::INFINITY, ..wide_sun() }, "non-finite");
    refused(Light { size: 91f32.to_radians(), ..wide_sun() }, "MAX_LIGHT_ANGULAR_DIAMETER");
    assert!(Light { size: MAX_LIGHT_ANGULAR_DIAMETER, ..wide_sun() }.validate().is_ok());
    // A sphere's radius has no bound: a receiver inside it sees all of it.
    assert!(Light { size: 1e6, ..sphere_light() }.validate().is_ok());
}

#[test]
fn extreme_sizes_stay_finite_and_bounded() {
    let ctx = context();
    let scene = slab_over_floor();
    let pixels = floor_pixels(&scene);
    let voxels = VoxelSettings { resolution: 32, ..Default::default() };
    let cases = [
        (
            "a sun 90° wide at the horizon",
            Light { size: MAX_LIGHT_ANGULAR_DIAMETER, direction: Vec3::new(1.0, -1e-3, 0.0).normalize(), ..wide_sun() },
        ),
        ("a receiver inside its sphere", Light { size: 5.0, ..sphere_light() }),
        ("a sphere of radius 1e-6", Light { size: 1e-6, ..sphere_light() }),
        ("a sun 1e-6 wide", Light { size: 1e-6, ..wide_sun() }),
    ];
    for (what, light) in cases {
        let frame = render(&ctx, &scene, &voxels, &camera(), &settings(&light, true));
        let values: Vec<f32> = frame.report.linear.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
        for (visibility, &(_, point)) in visibilities(&light, &values, &pixels).iter().zip(&pixels) {
            assert!(visibility.is_finite() || unshadowed(&light, point) == 0.0, "{what}: {visibility} at {point}");
            if visibility.is_finite() {
                assert!((0.0..=1.01).contains(visibility), "{what}: visibility {visibility} at {point}");
            }
        }
    }
    // Inside the sphere every floor point sees all of it.
    let inside = Light { size: 5.0, ..sphere_light() };
    let frame = render(&ctx, &scene, &voxels, &camera(), &settings(&inside, true));
    let values: Vec<f32> = frame.report.linear.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let darkest = visibilities(&inside, &values, &pixels).into_iter().fold(f32::INFINITY, f32::min);
    assert!(darkest > 0.97, "inside the sphere: visibility {darkest}");
}
