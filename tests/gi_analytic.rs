//! Closed-form checks of the GI frame: direct light on an open plane equals C·I·cos/d²·ρ/π
//! (point, spot and directional lights, with the pixel-centre rays of the camera convention
//! computed here), AO of an open plane is 1 (and, the negative control, not with kernels as wide
//! as the cone), AO of a plane under a ceiling just beyond the AO radius is 1 (not with unclipped
//! kernels either), AO under a ceiling at half the radius (binary and with distance falloff),
//! AO inside a closed box much smaller than the AO radius is about 0, and AO of a wall standing on
//! a floor follows the closed form of the floor's share of its hemisphere, band by band of
//! height down to the crease. Both voxel structures.

mod common;

use std::f32::consts::PI;

use common::gi::{Frame, render};
use common::*;
use glam::{Vec3, Vec4};
use voxgi::gi::{LightSource, Output, RenderSettings, StructureKind, VoxelSettings};
use voxgi::scene::{Camera, Light, LightKind, Material, Primitive, Scene, Vertex};

const ALBEDO: f32 = 0.6;
/// Direct light must match the closed form this closely where the plane is unshadowed.
const DIRECT_TOLERANCE: f32 = 0.01;

/// A square of side 2 in the plane y = 0, facing up, of albedo ALBEDO.
fn plane() -> Scene {
    Scene::from_primitives("plane", vec![plane_primitive()], vec![plane_material()])
}

fn plane_primitive() -> Primitive {
    let corners =
        [Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, -1.0)];
    let vertices =
        corners.iter().map(|p| Vertex { position: p.to_array(), normal: [0.0, 1.0, 0.0], uv: [0.0; 2] }).collect();
    Primitive { vertices, indices: vec![0, 1, 2, 0, 2, 3], material: 0 }
}

fn plane_material() -> Material {
    Material { base_color: Vec4::new(ALBEDO, ALBEDO, ALBEDO, 1.0), ..Default::default() }
}

fn settings(output: Output, lights: Vec<Light>) -> RenderSettings {
    RenderSettings {
        width: 64,
        height: 48,
        output,
        shadow_map_size: 512,
        ao_radius: Some(0.3),
        lights: LightSource::Custom(lights),
        ..Default::default()
    }
}

fn voxels(structure: StructureKind) -> VoxelSettings {
    VoxelSettings { resolution: 64, structure, ..Default::default() }
}

fn camera() -> Camera {
    Camera::look_at(Vec3::new(0.0, 1.6, 1.9), Vec3::new(0.0, 0.0, -0.1), Vec3::Y, 50f32.to_radians())
}

/// Where pixel (x, y)'s centre ray meets the plane y = 0, if it does inside `margin` of the
/// plane's edges.
fn plane_point(frame: &Frame, x: usize, y: usize, margin: f32) -> Option<Vec3> {
    let direction = frame.ray(x, y);
    let t = -frame.camera.position.y / direction.y;
    let p = frame.camera.position + direction * t;
    (t > 0.0 && p.x.abs() < 1.0 - margin && p.z.abs() < 1.0 - margin).then_some(p)
}

/// Compares every plane pixel's direct light with `expected(p)`, returning how many it checked.
fn check_direct(frame: &Frame, expected: impl Fn(Vec3) -> Vec3) -> usize {
    let mut checked = 0;
    for y in 0..frame.height() {
        for x in 0..frame.width() {
            let Some(p) = plane_point(frame, x, y, 0.05) else { continue };
            let want = expected(p);
            let got = Vec4::from(frame.at(x, y)).truncate();
            if want.max_element() < 1e-3 {
                assert!(got.max_element() < 2e-3, "pixel ({x}, {y}) at {p}: {got} where the light does not reach");
                continue;
            }
            let error = ((got - want).abs() / want.max(Vec3::splat(1e-6))).max_element();
            assert!(
                error <= DIRECT_TOLERANCE,
                "pixel ({x}, {y}) at {p}: {got}, expected {want} ({:.2} %)",
                100.0 * error
            );
            checked += 1;
        }
    }
    checked
}

#[test]
fn direct_light_of_point_spot_and_directional_lights_matches_the_closed_form() {
    let ctx = context();
    let scene = plane();
    let colour = Vec3::new(1.0, 0.8, 0.6);
    let position = Vec3::new(0.2, 0.9, -0.1);
    let diffuse = ALBEDO / PI;

    let point = Light::point("point", position, colour, 2.0);
    let frame = render(&ctx, &scene, &voxels(StructureKind::Octree), &camera(), &settings(Output::Direct, vec![point]));
    let checked = check_direct(&frame, |p| {
        let to_light = position - p;
        colour * 2.0 * (to_light.normalize().y / to_light.length_squared()) * diffuse
    });
    println!("point light: {checked} pixels within {} %", DIRECT_TOLERANCE * 100.0);
    assert!(checked > 1000);

    let (inner, outer) = (20f32.to_radians(), 40f32.to_radians());
    let spot = Light {
        kind: LightKind::Spot { inner_cone_angle: inner, outer_cone_angle: outer },
        direction: Vec3::new(0.1, -1.0, 0.05).normalize(),
        ..Light::point("spot", position, colour, 3.0)
    };
    let frame =
        render(&ctx, &scene, &voxels(StructureKind::Dense), &camera(), &settings(Output::Direct, vec![spot.clone()]));
    let checked = check_direct(&frame, |p| {
        let to_light = position - p;
        let l = to_light.normalize();
        // KHR_lights_punctual's recommended smooth falloff between the cone angles.
        let cd = spot.direction.dot(-l);
        let t = ((cd - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
        colour * 3.0 * t * t * (l.y / to_light.length_squared()) * diffuse
    });
    println!("spot light: {checked} pixels within {} %", DIRECT_TOLERANCE * 100.0);
    assert!(checked > 300);

    let towards = Vec3::new(-0.3, 1.0, 0.4).normalize();
    let sun = Light::directional("sun", -towards, colour, 1.5);
    let frame = render(&ctx, &scene, &voxels(StructureKind::Octree), &camera(), &settings(Output::Direct, vec![sun]));
    let checked = check_direct(&frame, |_| colour * 1.5 * towards.y * diffuse);
    assert!(checked > 1000);
}

/// An open plane's AO is 1: with clipped kernels no cone sample's filter reaches below the plane
/// the cones start from, so what is left is rounding.
const OPEN_PLANE_MIN_AO: f32 = 0.995;

/// The lowest AO of the pixels that see the plane y = 0 farther than `margin` from its edges.
fn lowest_plane_ao(frame: &Frame, margin: f32) -> (f32, usize) {
    let mut lowest = 1.0f32;
    let mut checked = 0;
    for y in 0..frame.height() {
        for x in 0..frame.width() {
            if plane_point(frame, x, y, margin).is_some() {
                lowest = lowest.min(frame.at(x, y)[0]);
                checked += 1;
            }
        }
    }
    (lowest, checked)
}

#[test]
fn ao_of_an_open_plane_is_one() {
    let ctx = context();
    for structure in [StructureKind::Octree, StructureKind::Dense] {
        for resolution in [64, 128] {
            let voxels = VoxelSettings { resolution, ..voxels(structure) };
            let frame = render(&ctx, &plane(), &voxels, &camera(), &settings(Output::Ao, Vec::new()));
            // Farther than the AO radius from the plane's edges: nothing else is near.
            let (lowest, checked) = lowest_plane_ao(&frame, 0.35);
            println!("{structure:?} {resolution}^3: open-plane AO >= {lowest} over {checked} pixels");
            assert!(
                checked > 500 && (OPEN_PLANE_MIN_AO..=1.0 + 1e-6).contains(&lowest),
                "{structure:?} {resolution}^3: lowest AO {lowest}"
            );
        }
    }
    // The negative control: kernels as wide as the cone reach the plane and darken it, the more
    // the more voxels the AO radius spans.
    let voxels = VoxelSettings { resolution: 128, ..voxels(StructureKind::Octree) };
    let unclipped = RenderSettings { clip_kernels: false, ..settings(Output::Ao, Vec::new()) };
    let (lowest, _) = lowest_plane_ao(&render(&ctx, &plane(), &voxels, &camera(), &unclipped), 0.35);
    println!("unclipped kernels, 128^3: open-plane AO >= {lowest}");
    assert!(lowest < OPEN_PLANE_MIN_AO, "unclipped kernels should occlude the plane they start from: {lowest}");
}

/// AO of the plane under a parallel ceiling just beyond the AO radius (every ray leaves the
/// radius before it meets the ceiling, so the closed form is 1), at least this.
const CEILING_BEYOND_RADIUS_MIN_AO: f32 = 0.98;

#[test]
fn ao_under_a_ceiling_beyond_the_radius_is_one() {
    let ctx = context();
    let radius = 0.3;
    let ceiling_height = radius + 0.15;
    let ceiling = [(-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (1.0, 1.0)].map(|(x, z)| Vec3::new(x, ceiling_height, z));
    let scene = Scene::from_primitives(
        "plane under a ceiling",
        vec![plane_primitive(), voxgi::scene::shapes::quad(ceiling, 0)],
        vec![plane_material()],
    );
    // Seen from below the ceiling, looking down at the floor.
    let camera = Camera::look_at(Vec3::new(0.0, 0.4, 0.6), Vec3::new(0.0, 0.0, -0.2), Vec3::Y, 60f32.to_radians());
    let mut results = Vec::new();
    for clip_kernels in [true, false] {
        let settings = RenderSettings { clip_kernels, ao_radius: Some(radius), ..settings(Output::Ao, Vec::new()) };
        let voxels = VoxelSettings { resolution: 64, ..voxels(StructureKind::Octree) };
        let (lowest, checked) = lowest_plane_ao(&render(&ctx, &scene, &voxels, &camera, &settings), 0.35);
        println!("clipped kernels {clip_kernels}: AO under the ceiling >= {lowest} over {checked} pixels");
        assert!(checked > 300, "{checked} floor pixels");
        results.push(lowest);
    }
    assert!(results[0] >= CEILING_BEYOND_RADIUS_MIN_AO, "clipped kernels: lowest AO {}", results[0]);
    // The negative control: a cone's kernel near the end of the radius reaches the ceiling.
    assert!(results[1] < CEILING_BEYOND_RADIUS_MIN_AO, "unclipped kernels: lowest AO {}", results[1]);
}

/// AO of a plane under a parallel ceiling at half the AO radius must come within these of the
/// closed forms, binary k² = 0.25 and with distance falloff 1 − (1 − k)² = 0.75 (k = 1/2).
/// Measured (lavapipe, 128³): 0.295 binary — cones see partly through the one-voxel ceiling
/// near the end of the radius, where binary AO counts it whole — and 0.777 with falloff, which
/// weights those occluders little.
const CEILING_WITHIN_RADIUS_TOLERANCE: [f32; 2] = [0.07, 0.04];

#[test]
fn ao_under_a_ceiling_at_half_the_radius_follows_both_closed_forms() {
    let ctx = context();
    let radius = 0.3;
    let k = 0.5f32;
    let ceiling = [(-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (1.0, 1.0)].map(|(x, z)| Vec3::new(x, k * radius, z));
    let scene = Scene::from_primitives(
        "plane under a low ceiling",
        vec![plane_primitive(), voxgi::scene::shapes::quad(ceiling, 0)],
        vec![plane_material()],
    );
    let camera = Camera::look_at(Vec3::new(0.0, 0.12, 0.3), Vec3::new(0.0, 0.0, -0.3), Vec3::Y, 60f32.to_radians());
    let cases = [(false, k * k), (true, 1.0 - (1.0 - k) * (1.0 - k))];
    for ((ao_falloff, expected), tolerance) in cases.into_iter().zip(CEILING_WITHIN_RADIUS_TOLERANCE) {
        let settings = RenderSettings { ao_falloff, ao_radius: Some(radius), ..settings(Output::Ao, Vec::new()) };
        let voxels = VoxelSettings { resolution: 128, ..voxels(StructureKind::Octree) };
        let frame = render(&ctx, &scene, &voxels, &camera, &settings);
        let mut values = Vec::new();
        for y in 0..frame.height() {
            for x in 0..frame.width() {
                if plane_point(&frame, x, y, 0.35).is_some() {
                    values.push(frame.at(x, y)[0]);
                }
            }
        }
        let mean = values.iter().sum::<f32>() / values.len().max(1) as f32;
        println!("falloff {ao_falloff}: AO {mean:.3} over {} pixels, closed form {expected:.3}", values.len());
        assert!(values.len() > 300, "{} floor pixels", values.len());
        assert!((mean - expected).abs() <= tolerance, "falloff {ao_falloff}: AO {mean}");
    }
}

/// AO inside the closed box stays below these: cones leak through thin walls in voxel cone
/// tracing (each filtered level spreads a wall's opacity over its cells), and more cones leak
/// less. Without directional opacity the same box measured 0.92 with 6 cones; without the leaf
/// probe over a cone's skipped first steps (see `RenderSettings::cone_offset`), 0.23 with 16,
/// the cones near each crease passing the other wall. Measured: 0.153 and 0.074.
const CLOSED_BOX_MAX_AO: [(u32, f32); 2] = [(6, 0.3), (16, 0.15)];
const CLOSED_BOX_MEAN_AO: f32 = 0.2;

#[test]
fn ao_inside_a_closed_box_much_smaller_than_the_radius_is_zero() {
    let ctx = context();
    let size = 0.2;
    let mut scene = Scene::from_primitives(
        "closed box",
        vec![voxgi::scene::shapes::closed_box(Vec3::ZERO, Vec3::splat(size), 0)],
        vec![Material::default()],
    );
    scene.name = "closed box".into();
    let camera = Camera::look_at(Vec3::ZERO, Vec3::new(0.3, -0.2, -1.0), Vec3::Y, 80f32.to_radians());
    for structure in [StructureKind::Octree, StructureKind::Dense] {
        for (cones, limit) in CLOSED_BOX_MAX_AO {
            let settings = RenderSettings { ao_radius: Some(10.0 * size), cones, ..settings(Output::Ao, Vec::new()) };
            let voxels = VoxelSettings { resolution: 32, ..voxels(structure) };
            let frame = render(&ctx, &scene, &voxels, &camera, &settings);
            let ao: Vec<f32> = frame.report.linear.iter().map(|v| v[0]).collect();
            assert!(ao.iter().all(|a| a.is_finite()), "every pixel sees a wall");
            let highest = ao.iter().copied().fold(0.0f32, f32::max);
            let mean = ao.iter().sum::<f32>() / ao.len() as f32;
            println!("{structure:?}, {cones} cones: AO inside the box <= {highest}, mean {mean}");
            assert!(
                highest <= limit && mean <= CLOSED_BOX_MEAN_AO,
                "{structure:?}, {cones} cones: AO {highest} / {mean}"
            );
        }
    }
}

/// AO of a wall standing on a floor, at height h above it, where the floor is the only
/// occluder: the cosine-weighted share of the wall's hemisphere that meets the floor within the
/// radius r is, on the unit disk of projected solid angle, the segment below the chord at
/// c = h / r, so AO = 1 − (acos c − c √(1 − c²)) / π (0.5 at the crease, 1 from h = r).
fn wall_on_floor_ao(height: f32, radius: f32) -> f32 {
    let c = (height / radius).clamp(0.0, 1.0);
    1.0 - (c.acos() - c * (1.0 - c * c).sqrt()) / PI
}

/// The wall's mean AO in each band of height must come within this of the closed form, the
/// band within a voxel of the floor included. Measured (lavapipe, 128³, radius 0.3, voxels
/// 1/64, both structures): worst 0.066, a voxel above the floor (0.47 against 0.54), 0.052
/// within a voxel of it. The negative control: with every cone whose origin lies inside the
/// floor's voxels stopping on them (the leaf probe without the exemption of the leaf a cone
/// starts in), 0.158 within a voxel of the floor (0.35).
const WALL_ON_FLOOR_TOLERANCE: f32 = 0.1;
/// Height bands, leaf voxels.
const WALL_ON_FLOOR_BAND_VOXELS: f32 = 1.0;

#[test]
fn ao_of_a_wall_on_a_floor_follows_the_closed_form_down_to_the_crease() {
    let ctx = context();
    let radius = 0.3;
    let wall = [(-1.0, 0.0), (1.0, 0.0), (1.0, 2.0), (-1.0, 2.0)].map(|(x, y)| Vec3::new(x, y, -1.0));
    let scene = Scene::from_primitives(
        "wall on a floor",
        vec![plane_primitive(), voxgi::scene::shapes::quad(wall, 0)],
        vec![plane_material()],
    );
    let camera = Camera::look_at(Vec3::new(0.0, 0.25, -0.4), Vec3::new(0.0, 0.12, -1.0), Vec3::Y, 60f32.to_radians());
    for structure in [StructureKind::Octree, StructureKind::Dense] {
        let voxels = VoxelSettings { resolution: 128, ..voxels(structure) };
        let voxel = 2.0 / voxels.resolution as f32;
        let settings = RenderSettings { ao_radius: Some(radius), ..settings(Output::Ao, Vec::new()) };
        let frame = render(&ctx, &scene, &voxels, &camera, &settings);
        // Per band of height: the sums of AO and of the closed form over the wall's pixels.
        let bands = (radius / (voxel * WALL_ON_FLOOR_BAND_VOXELS)).ceil() as usize + 1;
        let mut sums = vec![(0.0f32, 0.0f32, 0usize); bands];
        for y in 0..frame.height() {
            for x in 0..frame.width() {
                let direction = frame.ray(x, y);
                let t = (-1.0 - frame.camera.position.z) / direction.z;
                let p = frame.camera.position + direction * t;
                if !(t > 0.0 && p.x.abs() < 0.5 && p.y > 0.0) {
                    continue;
                }
                let band = (p.y / (voxel * WALL_ON_FLOOR_BAND_VOXELS)) as usize;
                if band < bands {
                    sums[band].0 += frame.at(x, y)[0];
                    sums[band].1 += wall_on_floor_ao(p.y, radius);
                    sums[band].2 += 1;
                }
            }
        }
        let mut worst = (0.0f32, 0usize);
        for (band, &(ao, expected, count)) in sums.iter().enumerate() {
            assert!(count > 0, "{structure:?}: no wall pixel in band {band}");
            let error = (ao - expected).abs() / count as f32;
            println!(
                "{structure:?}: band {band}: AO {:.3}, closed form {:.3}",
                ao / count as f32,
                expected / count as f32
            );
            if error > worst.0 {
                worst = (error, band);
            }
        }
        println!("{structure:?}: worst band {} off by {:.3}", worst.1, worst.0);
        assert!(worst.0 <= WALL_ON_FLOOR_TOLERANCE, "{structure:?}: band {} off by {}", worst.1, worst.0);
    }
}
