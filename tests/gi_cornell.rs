//! The built-in Cornell box through the whole GI frame, on both voxel structures: colour bleeding
//! from the red and green walls as strong as the CPU ray-traced reference's, AO in the corners and beside the blocks, no indirect light
//! without a light or emission, and a mirror floor reflecting the walls through the specular cone.

mod common;

use common::gi::{Frame, render};
use common::*;
use glam::Vec3;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, StructureKind, VoxelBuilders,
    VoxelScene, VoxelSettings,
};
use voxgi::reference::{RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, render_with_noise};
use voxgi::scene::{Camera, Light, Scene, cornell};
use voxgi::vk::record_and_wait;

const STRUCTURES: [StructureKind; 2] = [StructureKind::Octree, StructureKind::Dense];

fn voxels(structure: StructureKind) -> VoxelSettings {
    VoxelSettings { resolution: 64, structure, ..Default::default() }
}

fn settings(output: Output) -> RenderSettings {
    RenderSettings { width: 96, height: 96, output, shadow_map_size: 256, ..Default::default() }
}

fn camera(scene: &Scene) -> Camera {
    Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0)
}

/// How far the surface a test pixel sees may lie from the point meant (a pixel spans about
/// 0.03 units of the box here).
const SEEN_TOLERANCE: f32 = 0.06;

/// R / G of the linear output at the visible surface point `world`.
fn red_over_green(frame: &Frame, scene: &Scene, world: Vec3) -> f32 {
    let v = frame.seen_at(scene, world, SEEN_TOLERANCE);
    v[0] / v[1]
}

#[test]
fn the_red_and_green_walls_bleed_onto_the_floor_and_the_back_wall() {
    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = camera(&scene);
    let settings = settings(Output::Indirect);
    let reference = reference_indirect(&scene, &camera, &settings);
    for structure in STRUCTURES {
        let frame = render(&ctx, &scene, &voxels(structure), &camera, &settings);
        // Mirror pairs of white surfaces, one near each coloured wall: the direct light is
        // symmetric, so any difference in colour comes from the bounce.
        for (surface, red_side, green_side) in [
            ("floor", Vec3::new(-0.8, -1.0, 0.8), Vec3::new(0.8, -1.0, 0.8)),
            ("back wall", Vec3::new(-0.8, 0.5, -1.0), Vec3::new(0.8, 0.5, -1.0)),
        ] {
            let near_red = red_over_green(&frame, &scene, red_side);
            let near_green = red_over_green(&frame, &scene, green_side);
            let bleed = near_red / near_green;
            let truth = reference_red_over_green(&frame, &reference, red_side)
                / reference_red_over_green(&frame, &reference, green_side);
            println!(
                "{structure:?} {surface}: R/G {near_red:.3} near the red wall, {near_green:.3} near the green wall ({bleed:.2}x; reference {truth:.2}x)"
            );
            // A white surface lit by the warm lamp has R/G = 17/12 without bounce; the walls
            // push it apart as far as the ray-traced bounce does, give or take, and not past
            // the walls' own colours (R/G 9.7 and 0.31).
            let (least, most) = (1.0 + BLEED_SHARE.0 * (truth - 1.0), 1.0 + BLEED_SHARE.1 * (truth - 1.0));
            assert!(
                (least..=most).contains(&bleed),
                "{structure:?} {surface}: {bleed:.3} outside {least:.3}..{most:.3}"
            );
            assert!(
                near_red < 0.63 / 0.065 && near_green > 0.14 / 0.45,
                "{structure:?} {surface}: beyond the wall colours"
            );
        }
    }
}

/// The indirect R/G near the red wall over that near the green wall, less 1, must lie within
/// these fractions of the ray-traced reference's: measured (lavapipe, 64³) 1.0 of it on the back
/// wall (1.35x against 1.35x) and 1.9 on the floor near the open front (1.21x against 1.11x),
/// both structures.
const BLEED_SHARE: (f32, f32) = (0.5, 2.5);

/// Hemisphere directions per pixel for each of the reference's two seeds.
const REFERENCE_SAMPLES: u32 = 1024;

/// The CPU ray-traced indirect light of the frame `settings` describes (rgb per pixel).
fn reference_indirect(scene: &Scene, camera: &Camera, settings: &RenderSettings) -> Vec<f32> {
    let reference = ReferenceSettings {
        width: settings.width,
        height: settings.height,
        output: ReferenceOutput::Indirect,
        samples: REFERENCE_SAMPLES,
        seed: 3,
        ao_radius: 1.0,
        sky: None,
        bounces: ReferenceBounces::Count(1),
    };
    let lights = LightSource::Scene.lights_on(scene);
    render_with_noise(&RayScene::new(scene), camera, &lights, &reference, &|_| {}).0.values
}

/// R / G of the reference's mean over the 3 × 3 pixels around the one that sees `world` in `frame`.
fn reference_red_over_green(frame: &Frame, reference: &[f32], world: Vec3) -> f32 {
    let (x, y) = frame.pixel_of(world);
    let (mut red, mut green) = (0.0, 0.0);
    for (dx, dy) in (-1..=1).flat_map(|dx| (-1..=1).map(move |dy| (dx, dy))) {
        let (px, py) = ((x as i64 + dx) as usize, (y as i64 + dy) as usize);
        let i = 3 * (py * frame.width() + px);
        red += reference[i];
        green += reference[i + 1];
    }
    red / green
}

#[test]
fn ao_is_lower_in_corners_and_beside_the_blocks_than_on_the_open_floor() {
    let ctx = context();
    let scene = cornell::cornell_box();
    // The tall block's front face (it stands at (-0.33, -0.4, -0.3), turned by 0.29 rad).
    let (s, c) = 0.29f32.sin_cos();
    let beside_block = Vec3::new(-0.33, -1.0, -0.3) + Vec3::new(s, 0.0, c) * 0.34;
    for structure in STRUCTURES {
        let frame = render(&ctx, &scene, &voxels(structure), &camera(&scene), &settings(Output::Ao));
        let ao = |world: Vec3| frame.seen_at(&scene, world, SEEN_TOLERANCE)[0];
        let open = ao(Vec3::new(-0.2, -1.0, 0.8));
        let corner = ao(Vec3::new(-0.96, -1.0, -0.96));
        let beside = ao(beside_block);
        let edge = ao(Vec3::new(-0.97, -1.0, 0.7));
        println!(
            "{structure:?}: AO open floor {open:.3}, corner {corner:.3}, beside the block {beside:.3}, floor-wall edge {edge:.3}"
        );
        assert!(open > 0.9, "{structure:?}: open floor AO {open}");
        for (place, ao) in [("corner", corner), ("beside the block", beside), ("edge", edge)] {
            assert!(ao < open - 0.1, "{structure:?}: AO {ao} {place} vs {open} on the open floor");
        }
        assert!(corner < edge, "{structure:?}: a corner is more closed than an edge");
    }
}

#[test]
fn without_light_or_emission_the_indirect_light_is_zero() {
    let ctx = context();
    let gpu = ctx.gpu();
    let mut scene = cornell::cornell_box();
    for material in &mut scene.materials {
        material.emissive = Vec3::ZERO;
    }
    let lamp = scene.lights[0].clone();
    for structure in STRUCTURES {
        let builders = VoxelBuilders::new(gpu).expect("builders");
        let voxel_scene = VoxelScene::build(gpu, &builders, &scene, &voxels(structure)).expect("voxel scene");
        let mut lighting = SceneLighting::default();
        let renderer = GiRenderer::new(gpu).expect("renderer");
        let mut frame = FrameTargets::new(gpu).expect("frame");
        let mut profiler = voxgi::vk::Profiler::new(gpu).expect("profiler");
        let camera = camera(&scene);
        let mut draw = |lights: Vec<Light>| {
            let settings = RenderSettings { lights: LightSource::Custom(lights), ..settings(Output::Indirect) };
            let ((), passes) = record_and_wait(gpu, &mut profiler, |list| {
                renderer.record_frame(list, &voxel_scene, &mut lighting, &mut frame, &camera, &settings)
            })
            .expect("frame");
            (frame.read_linear().expect("readback"), passes)
        };
        // Lit first, so that what the lamp injected is there to be cleared.
        let (lit, _) = draw(vec![lamp.clone()]);
        let brightest = lit.iter().filter(|v| v[0].is_finite()).map(|v| v[0]).fold(0.0f32, f32::max);
        assert!(brightest > 0.05, "{structure:?}: the lit box has indirect light ({brightest})");
        let off = Light { intensity: 0.0, ..lamp.clone() };
        let (dark, passes) = draw(vec![off]);
        let skipped = |name: &str| passes.iter().find(|p| p.name == name).and_then(|p| p.skipped.clone());
        assert!(skipped("light 'lamp'").is_some_and(|r| r.contains("off")), "{passes:?}");
        assert!(skipped("light injection").is_some_and(|r| r.contains("no lights")), "{passes:?}");
        assert!(passes.iter().any(|p| p.name == "radiance: leaves" && p.skipped.is_none()), "the radiance is redone");
        let geometry: Vec<&[f32; 4]> = dark.iter().filter(|v| v[0].is_finite()).collect();
        assert!(geometry.len() > 96 * 96 / 2);
        assert!(
            geometry.iter().all(|v| v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0),
            "{structure:?}: indirect light without a source"
        );
        assert_no_validation_errors(&ctx);
    }
}

#[test]
fn a_mirror_floor_reflects_the_walls_through_the_specular_cone() {
    let ctx = context();
    let mut scene = cornell::cornell_box();
    // The floor gets a material of its own: a smooth white metal.
    let floor = scene.materials.len();
    scene.materials.push(voxgi::scene::Material {
        name: "mirror".into(),
        base_color: glam::Vec4::new(0.9, 0.9, 0.9, 1.0),
        metallic: 1.0,
        roughness: 0.0,
        ..Default::default()
    });
    scene.meshes[0].primitives[0].material = floor;
    let camera = Camera::look_at(Vec3::new(0.0, -0.3, 2.6), Vec3::new(0.0, -1.0, -0.2), Vec3::Y, 50f32.to_radians());
    for structure in STRUCTURES {
        let frame = render(&ctx, &scene, &voxels(structure), &camera, &settings(Output::Specular));
        let left = frame.seen_at(&scene, Vec3::new(-0.75, -1.0, 0.8), SEEN_TOLERANCE);
        let right = frame.seen_at(&scene, Vec3::new(0.75, -1.0, 0.8), SEEN_TOLERANCE);
        println!("{structure:?}: mirror floor reflects {left:?} on the left, {right:?} on the right");
        assert!(left[0] > 2.0 * left[1] && left[0] > 0.02, "{structure:?}: the red wall in the floor: {left:?}");
        assert!(right[1] > 1.5 * right[0] && right[1] > 0.02, "{structure:?}: the green wall in the floor: {right:?}");
    }
}

#[test]
fn a_full_light_table_of_sixteen_lamps_lights_the_box_as_one() {
    // MAX_LIGHTS point lights fill the light-view table (six views each, MAX_LIGHT_VIEWS in
    // all). Sixteen lamps of a sixteenth the intensity, where the one lamp is, cast the same
    // shadows, and direct and indirect light are linear in intensity: both frames must equal
    // the one lamp's to rounding, so every view of every entry was drawn and injected (one lamp
    // of the sixteen left out would take a sixteenth, 6 %, away).
    const LAMPS: usize = voxgi::gpu_constants::MAX_LIGHTS as usize;
    let ctx = context();
    let scene = cornell::cornell_box();
    let lamp = scene.lights[0].clone();
    assert!(matches!(lamp.kind, voxgi::scene::LightKind::Point), "the box's lamp takes six views");
    let shared = Light { intensity: lamp.intensity / LAMPS as f32, ..lamp.clone() };
    let camera = camera(&scene);
    // Relative to the brightest value: the direct light sums sixteen floats; the indirect light
    // also passes through the RGBA16F radiance bricks, where values a few float steps apart can
    // round one half-float step (2^-11 relative) apart.
    for (output, tolerance) in [(Output::Direct, 1e-5), (Output::Indirect, 2f32.powi(-10))] {
        let frame = |lights: Vec<Light>| {
            let settings =
                RenderSettings { lights: LightSource::Custom(lights), shadow_map_size: 64, ..settings(output) };
            render(&ctx, &scene, &voxels(StructureKind::Octree), &camera, &settings).report.linear
        };
        let one = frame(vec![lamp.clone()]);
        let sixteen = frame(vec![shared.clone(); LAMPS]);
        let brightest = one.iter().filter(|v| v[0].is_finite()).map(|v| v[0]).fold(0.0f32, f32::max);
        assert!(brightest > 0.01, "{output:?}: the lamp lights the box ({brightest})");
        let worst = one
            .iter()
            .zip(&sixteen)
            .filter(|(a, _)| a[0].is_finite())
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f32, f32::max);
        println!(
            "{output:?}: one lamp against sixteen sixteenths, largest difference {worst:e} (brightest {brightest})"
        );
        assert!(worst <= tolerance * brightest, "{output:?}: {worst} apart");
    }
    let seventeen = RenderSettings { lights: LightSource::Custom(vec![shared; LAMPS + 1]), ..settings(Output::Direct) };
    let refused = voxgi::runner::run_render(ctx.gpu(), &scene, &voxels(StructureKind::Octree), &camera, &seventeen, 0);
    let Err(voxgi::Error::Limit { what, limit, .. }) = refused else {
        panic!("{} lights: not refused with a limit", LAMPS + 1)
    };
    assert_eq!((what, limit), ("lights", LAMPS as u64));
    assert_no_validation_errors(&ctx);
}
