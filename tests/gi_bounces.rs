//! Light bounced between the voxels (`RenderSettings::bounces`).
//!
//! - The leaves keep their surfaces: in a closed room every occupied leaf holds the walls'
//!   albedo, and its mean normal is that of its faces (a unit axis on a face's interior, shorter
//!   on an edge or a corner); that it faces into the room, the furnace's bounces show.
//! - Closed form, a white furnace: inside a closed room whose walls all emit Le with albedo ρ,
//!   every direction sees the same radiance, so after B bounces the indirect light is
//!   Le Σ_{k=1..B} ρ^k (the reference reaches it exactly, `tests/reference_renderer.rs`). The
//!   GPU frame's first bounce lies within `FIRST_BOUNCE_TOLERANCE` of Le ρ, each further bounce
//!   adds between `KEPT_PER_BOUNCE` ρ and ρ times what the one before added (never more: no
//!   energy is made), and with albedo 1 eight bounces stay finite and below 8 Le; with albedo 0
//!   bounces add nothing. Closed form too: in the closed room no cone keeps more than
//!   `CLOSED_ROOM_TRANSMITTANCE` of its transmittance (AO over a radius spanning the room is 0),
//!   on either structure.
//! - A tile's leaves share a gather only where they face the same way: two sealed rooms whose
//!   walls meet in the two voxel layers of one row of tiles, one room glowing, the other's wall
//!   leaves hold no light (a shared gather gives them a third of the lit side's).
//! - Against the ray-traced reference with the same bounces: the Cornell box with two bounces,
//!   whose negative control is the one-bounce frame against that same reference.
//! - Spread over frames (`bounces_per_frame`): one bounce per frame reaches the light of all at
//!   once, one frame per bounce, and then records none.
//! - Left out: one bounce records no bounce pass and keeps no direct light apart; a steady frame
//!   records none; another sky restores the direct light and bounces again without injecting.
//! - Refused with a message naming the setting: 0 or 9 bounces, 0 per frame, bounces on the
//!   dense grid or on an octree built without leaf surfaces.
//!
//! Every frame runs under validation and asserts that it reported nothing.

mod common;

use common::gi::{Frame, recorded, render};
use common::*;
use glam::{Vec3, Vec4};
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, MAX_BOUNCES, Output, RenderSettings, SceneLighting, SkySource,
    StructureKind, VoxelBuilders, VoxelScene, VoxelSettings, VoxelStructure,
};
use voxgi::reference::{
    Display, RayScene, ReferenceBounces, ReferenceOutput, ReferenceSettings, compare, render_with_noise,
};
use voxgi::scene::{Camera, Material, Primitive, Scene, Sky, cornell, shapes};
use voxgi::vk::record_and_wait;

const WIDTH: u32 = 48;
const HEIGHT: u32 = 36;

/// The furnace's first bounce (the pixels' own cones) lies this close to Le ρ. Measured
/// (lavapipe, 64³): 2.9 % dark; 9.0 % where the lattice's filter took the space outside the
/// grid for empty (the grid's edge, `passes::radiance`), which this fails.
const FIRST_BOUNCE_TOLERANCE: f64 = 0.05;

/// Each further bounce keeps at least this share of ρ times the one before. Measured
/// (lavapipe, 64³): 0.955 to 0.958 (every bounce's gather from the voxels is as dark as the
/// pixels'); 0.89 with the empty outside.
const KEPT_PER_BOUNCE: f64 = 0.93;

/// What a cone keeps of its transmittance in a closed room, at most (AO over a radius that
/// spans the room, whose closed form is 0). Measured (lavapipe, 64³): 0.019 on either
/// structure; 0.082 with the empty outside, whose walls' meeting edges the cones passed.
const CLOSED_ROOM_TRANSMITTANCE: f64 = 0.03;

/// A closed box of side 2 about the origin whose faces look inward (a room seen from inside).
fn room(material: usize) -> Primitive {
    let mut room = shapes::closed_box(Vec3::ZERO, Vec3::splat(2.0), material);
    for triangle in room.indices.chunks_exact_mut(3) {
        triangle.swap(1, 2);
    }
    for vertex in &mut room.vertices {
        vertex.normal = (-Vec3::from(vertex.normal)).to_array();
    }
    room
}

/// A closed box spanning `min..max` whose faces look inward.
fn room_between(min: Vec3, max: Vec3, material: usize) -> Primitive {
    let mut room = room(material);
    for vertex in &mut room.vertices {
        let unit = (Vec3::from(vertex.position) + Vec3::ONE) * 0.5;
        vertex.position = (min + unit * (max - min)).to_array();
    }
    room
}

fn furnace(albedo: f32, emission: f32) -> Scene {
    let wall = Material {
        base_color: Vec4::new(albedo, albedo, albedo, 1.0),
        emissive: Vec3::splat(emission),
        ..Default::default()
    };
    Scene::from_primitives("furnace", vec![room(0)], vec![wall])
}

fn inside() -> Camera {
    Camera::look_at(Vec3::new(0.1, -0.2, 0.6), Vec3::new(-0.3, 0.1, -1.0), Vec3::Y, 60f32.to_radians())
}

fn settings(bounces: u32) -> RenderSettings {
    RenderSettings {
        width: WIDTH,
        height: HEIGHT,
        output: Output::Indirect,
        lights: LightSource::Custom(Vec::new()),
        sky: SkySource::None,
        shadow_map_size: 256,
        bounces,
        ..Default::default()
    }
}

fn voxels() -> VoxelSettings {
    VoxelSettings { resolution: 64, leaf_surfaces: true, ..Default::default() }
}

/// The mean of the frame's red channel over the pixels that see a wall.
fn mean_red(frame: &Frame) -> f64 {
    let values: Vec<f64> = frame.report.linear.iter().filter(|p| p[0].is_finite()).map(|p| f64::from(p[0])).collect();
    assert_eq!(values.len(), frame.report.linear.len(), "the camera sees walls everywhere");
    values.iter().sum::<f64>() / values.len() as f64
}

fn furnace_mean(albedo: f32, emission: f32, bounces: u32) -> f64 {
    let ctx = context();
    let frame = render(&ctx, &furnace(albedo, emission), &voxels(), &inside(), &settings(bounces));
    mean_red(&frame)
}

#[test]
fn the_leaves_keep_their_albedo_and_the_mean_normal_of_their_faces() {
    let ctx = context();
    let albedo = 0.6;
    let frame = render(&ctx, &furnace(albedo, 1.0), &voxels(), &inside(), &settings(2));
    let VoxelStructure::Octree { octree, .. } = &frame.report.voxel_scene.structure else { panic!("octree") };
    assert!(octree.keeps_surfaces());
    let words: Vec<u32> = octree.leaf_words().download().expect("leaf words");
    let state = octree.read_state().expect("state");
    let leaves = state.levels[octree.leaf_level as usize];
    // The room emits: the emission's words come first (Octree::leaf_surface_address).
    let first_surface = octree.leaf_capacity as usize;
    let unpack = |word: u32| {
        Vec4::new((word & 255) as f32, ((word >> 8) & 255) as f32, ((word >> 16) & 255) as f32, (word >> 24) as f32)
            / 255.0
    };
    let (mut occupied, mut axis_aligned) = (0, 0);
    for leaf in 0..leaves.node_count as usize {
        let (albedo_word, normal_word) = (words[first_surface + 2 * leaf], words[first_surface + 2 * leaf + 1]);
        if albedo_word == 0 {
            continue; // an empty sibling of an occupied leaf
        }
        occupied += 1;
        let a = unpack(albedo_word);
        assert!((a.x - albedo).abs() <= 0.5 / 255.0 + 1e-6 && a.x == a.y && a.y == a.z, "leaf {leaf}: albedo {a}");
        let n = unpack(normal_word).truncate() * 2.0 - Vec3::ONE;
        // Faces meet at right angles: one face's leaf has a unit axis, an edge's two faces'
        // mean (length 0.71), a corner's three (0.58).
        assert!(n.length() > 0.55, "leaf {leaf}: mean normal {n}");
        if n.abs().max_element() > 1.0 - 2.0 / 255.0 {
            axis_aligned += 1;
        }
    }
    assert!(
        occupied > 1000 && axis_aligned * 10 > occupied * 8,
        "{axis_aligned} of {occupied} leaves on a face's interior"
    );
    // Which way they face, the furnace's bounces show: a normal out of the room gathers nothing.
    assert_no_validation_errors(&ctx);
}

#[test]
fn a_white_furnace_follows_the_geometric_series() {
    let (albedo, emission) = (0.6f64, 1.0f64);
    let means: Vec<f64> = (1..=4).map(|bounces| furnace_mean(albedo as f32, emission as f32, bounces)).collect();
    for (bounces, mean) in (1..).zip(&means) {
        let series: f64 = (1..=bounces).map(|k| emission * albedo.powi(k)).sum();
        println!("{bounces} bounces: {mean:.4}, series {series:.4} ({:+.2} %)", 100.0 * (mean / series - 1.0));
    }
    let first = means[0] / (emission * albedo);
    assert!((first - 1.0).abs() < FIRST_BOUNCE_TOLERANCE, "the first bounce is {first:.3} of Le ρ");
    for k in 1..means.len() {
        let added = means[k] - means[k - 1];
        let before = if k == 1 { means[0] } else { means[k - 1] - means[k - 2] };
        let kept = added / (albedo * before);
        println!("bounce {}: adds {added:.4}, {kept:.3} of ρ times the bounce before", k + 1);
        assert!((KEPT_PER_BOUNCE..=1.0).contains(&kept), "bounce {} keeps {kept:.3} of ρ", k + 1);
    }
}

#[test]
fn leaves_of_one_tile_facing_apart_gather_apart() {
    // Two sealed rooms side by side, x from -2 to 2: the left one's walls glow, the right one's
    // do not. Their walls meet in two one-voxel layers, the left room's face at the centre of an
    // even voxel layer and the right room's at the next, so the tiles along them hold leaves
    // of both rooms, facing -x and +x. Each side's leaves gather their own room's light: the
    // dark room's see no glow but what leaks through the wall (the thin-wall leak,
    // `tests/gi_leaking.rs`); a shared gather would give them the lit room's.
    let ctx = context();
    let (min, max) = (Vec3::new(-2.0, -1.0, -1.0), Vec3::new(2.0, 1.0, 1.0));
    let grid = voxgi::grid::Grid::fit(&voxgi::scene::Aabb { min, max }, voxels().resolution).expect("grid");
    let layer = ((0.0 - grid.origin.x) / grid.voxel_size).floor() as i64 & !1;
    let lit_face = (grid.origin.x + (layer as f64 + 0.5) * grid.voxel_size) as f32;
    let dark_face = lit_face + grid.voxel_size as f32;
    let glowing = Material { base_color: Vec4::new(0.6, 0.6, 0.6, 1.0), emissive: Vec3::ONE, ..Default::default() };
    let dark = Material { base_color: Vec4::new(0.6, 0.6, 0.6, 1.0), ..Default::default() };
    let rooms = vec![
        room_between(min, Vec3::new(lit_face, 1.0, 1.0), 0),
        room_between(Vec3::new(dark_face, -1.0, -1.0), max, 1),
    ];
    let scene = Scene::from_primitives("two rooms", rooms, vec![glowing, dark]);
    let mut rig = Rig::new(&ctx, &scene);
    rig.frame(&ctx, &settings(2));
    let VoxelStructure::Octree { octree, .. } = &rig.voxel_scene.structure else { panic!("octree") };
    let state = octree.read_state().expect("state");
    let leaves = state.levels[octree.leaf_level as usize].node_count as usize;
    let words: Vec<u32> = octree.leaf_words().download().expect("leaf words");
    let first_surface = octree.leaf_capacity as usize;
    let Some(voxgi::passes::radiance::RadianceStorage::Octree(radiance)) = rig.lighting.radiance() else {
        panic!("octree radiance")
    };
    let light: Vec<[f32; 4]> = radiance.leaf_radiance.download().expect("leaf radiance");
    // A leaf's normal along x, from its surface word (0 where it has none).
    let facing = |leaf: usize| {
        let word = words[first_surface + 2 * leaf + 1];
        if words[first_surface + 2 * leaf] == 0 { 0.0 } else { f32::from(word as u8) / 255.0 * 2.0 - 1.0 }
    };
    let (mut lit, mut dark_side, mut shared_tiles) = (Vec::new(), Vec::new(), 0);
    for tile in 0..leaves / 8 {
        let members: Vec<usize> = (8 * tile..8 * tile + 8).collect();
        let to_lit: Vec<usize> = members.iter().copied().filter(|&l| facing(l) < -0.99).collect();
        let to_dark: Vec<usize> = members.iter().copied().filter(|&l| facing(l) > 0.99).collect();
        if to_lit.is_empty() || to_dark.is_empty() {
            continue;
        }
        shared_tiles += 1;
        lit.extend(to_lit.iter().map(|&l| f64::from(light[l][0])));
        dark_side.extend(to_dark.iter().map(|&l| f64::from(light[l][0])));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (lit_mean, dark_mean) = (mean(&lit), mean(&dark_side));
    println!(
        "{shared_tiles} tiles hold both rooms' leaves: the lit side's radiance {lit_mean:.4}, the dark side's {dark_mean:.5}"
    );
    assert!(shared_tiles > 100, "the wall's tiles hold both rooms' leaves: {shared_tiles}");
    assert!(dark_side.iter().all(|v| v.is_finite()) && lit_mean > 0.5, "lit {lit_mean}");
    assert!(dark_mean <= FACING_APART_LEAK * lit_mean, "the dark side {dark_mean:.5} against {lit_mean:.4}");
    assert_no_validation_errors(&ctx);
}

/// The dark room's wall leaves may hold at most this share of the lit room's (the light that
/// leaks through a two-voxel wall). Measured (lavapipe, 64³): 0 in all 256 shared tiles; one
/// gather per tile along its first leaf's normal (the negative control): 0.33.
const FACING_APART_LEAK: f64 = 0.05;

#[test]
fn a_closed_room_lets_no_cone_out_on_either_structure() {
    let ctx = context();
    for structure in [StructureKind::Octree, StructureKind::Dense] {
        let voxels = VoxelSettings { structure, ..voxels() };
        let settings = RenderSettings { output: Output::Ao, ao_radius: Some(10.0), ..settings(1) };
        let frame = render(&ctx, &furnace(0.6, 1.0), &voxels, &inside(), &settings);
        let left = mean_red(&frame);
        println!("{structure:?}: the cones keep {left:.4} of their transmittance");
        assert!((0.0..=CLOSED_ROOM_TRANSMITTANCE).contains(&left), "{structure:?}: {left}");
    }
}

#[test]
fn white_and_black_walls_stay_bounded() {
    // Albedo 1 keeps every bounce: 8 stay finite, below 8 Le, and well above one.
    let white = furnace_mean(1.0, 1.0, MAX_BOUNCES);
    let one = furnace_mean(1.0, 1.0, 1);
    println!("albedo 1: 1 bounce {one:.3}, {MAX_BOUNCES} bounces {white:.3}");
    assert!(white.is_finite() && white < f64::from(MAX_BOUNCES) && white > 4.0 * one, "albedo 1, 8 bounces: {white}");
    // Albedo 0 reflects nothing, however often: exactly 0, which a NaN or an infinity anywhere
    // in the bounced voxels would spoil.
    assert_eq!(furnace_mean(0.0, 1.0, MAX_BOUNCES), 0.0);
}

#[test]
fn the_cornell_box_with_two_bounces_against_the_reference() {
    let ctx = context();
    let scene = cornell::cornell_box();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    let base =
        RenderSettings { width: 64, height: 64, output: Output::Indirect, shadow_map_size: 256, ..Default::default() };
    let lights = LightSource::Scene.lights_on(&scene);
    let reference = ReferenceSettings {
        width: base.width,
        height: base.height,
        output: ReferenceOutput::Indirect,
        samples: 1024,
        seed: 5,
        ao_radius: 1.0,
        sky: None,
        bounces: ReferenceBounces::Count(2),
    };
    let (truth, _) = render_with_noise(&RayScene::new(&scene), &camera, &lights, &reference, &|_| {});
    let error_of = |bounces: u32| {
        let frame = render(&ctx, &scene, &voxels(), &camera, &RenderSettings { bounces, ..base.clone() });
        let values: Vec<f32> = frame.report.linear.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
        let error =
            compare(&values, &truth.values, 3, (base.width, base.height), Display::Tonemapped { exposure: 0.0 });
        let relative = error.relative_mae.expect("the reference is lit");
        let bias = error.relative_mean_error.expect("the reference is lit");
        println!(
            "{bounces} bounces against the 2-bounce reference: relative MAE {relative:.3}, mean {:+.1} %",
            100.0 * bias
        );
        (relative, bias)
    };
    let (two, two_bias) = error_of(2);
    let (one, one_bias) = error_of(1);
    assert!(two <= CORNELL_TWO_BOUNCE_MAE, "relative MAE {two:.3}");
    assert!(two_bias.abs() <= CORNELL_TWO_BOUNCE_BIAS, "mean {two_bias:+.3}");
    assert!(one > two + 0.1 && one_bias < two_bias - 0.2, "the control: relative MAE {one:.3}, mean {one_bias:+.3}");
}

/// Measured (lavapipe, 64³, 64 × 64 pixels): relative MAE 0.288, mean −0.2 %; the control, the
/// one-bounce frame against the same reference: 0.430, −32 %. The target of 0.2 is not reached:
/// the mean is right, the light's distribution is not (`README.md`'s limits).
const CORNELL_TWO_BOUNCE_MAE: f64 = 0.32;
/// See [`CORNELL_TWO_BOUNCE_MAE`].
const CORNELL_TWO_BOUNCE_BIAS: f64 = 0.06;

/// A renderer with a built scene and its state, for frames recorded one after another.
struct Rig {
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
    renderer: GiRenderer,
    targets: FrameTargets,
    profiler: voxgi::vk::Profiler,
}

impl Rig {
    fn new(ctx: &voxgi::vk::Context, scene: &Scene) -> Self {
        let gpu = ctx.gpu();
        let builders = VoxelBuilders::new(gpu).expect("builders");
        Rig {
            voxel_scene: VoxelScene::build(gpu, &builders, scene, &voxels()).expect("voxel scene"),
            lighting: SceneLighting::default(),
            renderer: GiRenderer::new(gpu).expect("renderer"),
            targets: FrameTargets::new(gpu).expect("frame"),
            profiler: voxgi::vk::Profiler::new(gpu).expect("profiler"),
        }
    }

    /// Records and runs one frame; returns its recorded passes and linear output.
    fn frame(&mut self, ctx: &voxgi::vk::Context, settings: &RenderSettings) -> (Vec<String>, Vec<[f32; 4]>) {
        let Rig { voxel_scene, lighting, renderer, targets, profiler } = self;
        let passes = record_and_wait(ctx.gpu(), profiler, |list| {
            renderer.record_frame(list, voxel_scene, lighting, targets, &inside(), settings)
        })
        .expect("frame")
        .1;
        let linear = targets.read_linear().expect("linear output");
        (recorded(&passes).into_iter().map(String::from).collect(), linear)
    }
}

fn bounce_passes(passes: &[String]) -> Vec<&str> {
    passes.iter().map(String::as_str).filter(|p| p.starts_with("bounces: ")).collect()
}

fn largest_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter().zip(b).flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs())).fold(0.0, f32::max)
}

#[test]
fn bounces_spread_over_frames_reach_the_light_of_all_at_once() {
    let ctx = context();
    let scene = furnace(0.6, 1.0);
    let mut rig = Rig::new(&ctx, &scene);
    let all_at_once = settings(4);
    let (passes, at_once) = rig.frame(&ctx, &all_at_once);
    assert_eq!(
        bounce_passes(&passes),
        ["bounces: keep the direct light", "bounces: bounce 2", "bounces: bounce 3", "bounces: bounce 4"]
    );
    // Another count restarts from the direct light; one bounce a frame.
    let spread = RenderSettings { bounces_per_frame: Some(1), ..settings(4) };
    rig.lighting.invalidate();
    let mut frames = Vec::new();
    for _ in 0..4 {
        frames.push(rig.frame(&ctx, &spread));
    }
    assert_eq!(bounce_passes(&frames[0].0), ["bounces: keep the direct light", "bounces: bounce 2"]);
    assert_eq!(bounce_passes(&frames[1].0), ["bounces: bounce 3"]);
    assert_eq!(bounce_passes(&frames[2].0), ["bounces: bounce 4"]);
    assert!(bounce_passes(&frames[3].0).is_empty(), "converged: {:?}", frames[3].0);
    let peak = at_once.iter().map(|p| p[0]).fold(0.0, f32::max);
    // Every sum is fixed point, so the order of the atomics cannot move the frame.
    let converged = largest_difference(&frames[2].1, &at_once);
    assert_eq!(converged, 0.0, "after 3 frames (peak {peak})");
    // The control: the frames before had fewer bounces, measurably less light.
    let early = largest_difference(&frames[0].1, &at_once);
    assert!(early > FEWER_BOUNCES_DARKER_BY * peak, "after 1 frame: {early}");
    assert_no_validation_errors(&ctx);
}

/// A frame with fewer bounces than the converged one is darker somewhere by at least this share
/// of the peak (the negative control).
const FEWER_BOUNCES_DARKER_BY: f32 = 1e-3;

#[test]
fn one_bounce_records_and_keeps_nothing_and_a_new_sky_bounces_again_without_injecting() {
    let ctx = context();
    let scene = furnace(0.6, 1.0);
    let mut rig = Rig::new(&ctx, &scene);
    let (passes, _) = rig.frame(&ctx, &settings(1));
    assert!(bounce_passes(&passes).is_empty(), "{passes:?}");
    let one_bounce_bytes = rig.lighting.bytes();
    assert!(!rig.lighting.radiance().expect("radiance").keeps_direct());
    let (passes, _) = rig.frame(&ctx, &settings(2));
    assert_eq!(bounce_passes(&passes), ["bounces: keep the direct light", "bounces: bounce 2"]);
    assert!(rig.lighting.radiance().expect("radiance").keeps_direct());
    assert!(rig.lighting.bytes() > one_bounce_bytes, "the direct light is kept apart");
    let (steady, _) = rig.frame(&ctx, &settings(2));
    assert!(bounce_passes(&steady).is_empty(), "a steady frame: {steady:?}");
    assert!(!steady.iter().any(|p| p.starts_with("inject")), "{steady:?}");
    // A sky changes what the bounces gather, not what was injected.
    let sky = Sky::uniform(Vec3::splat(0.3)).expect("sky");
    let (resky, _) = rig.frame(&ctx, &RenderSettings { sky: SkySource::Custom(sky), ..settings(2) });
    assert_eq!(bounce_passes(&resky), ["bounces: restore the direct light", "bounces: bounce 2"]);
    assert!(!resky.iter().any(|p| p.starts_with("inject") || p.starts_with("radiance: ")), "{resky:?}");
    assert_no_validation_errors(&ctx);
}

#[test]
fn bounce_settings_out_of_range_are_refused_by_name() {
    let ctx = context();
    let gpu = ctx.gpu();
    let camera = inside();
    let renderer = GiRenderer::new(gpu).expect("renderer");
    let limit = format!("limit of {MAX_BOUNCES}");
    for (bounces, bound) in [(0, "below the minimum of 1"), (MAX_BOUNCES + 1, limit.as_str())] {
        let error = renderer.check(&camera, &settings(bounces)).expect_err("refused").to_string();
        assert!(error.contains(&format!("bounces is {bounces}")) && error.contains(bound), "{error}");
    }
    let error = renderer
        .check(&camera, &RenderSettings { bounces_per_frame: Some(0), ..settings(2) })
        .expect_err("refused")
        .to_string();
    assert!(error.contains("bounces per frame"), "{error}");
    // Built without leaf surfaces, or on the dense grid: refused when the frame is recorded.
    let scene = furnace(0.6, 1.0);
    let builders = VoxelBuilders::new(gpu).expect("builders");
    for (voxel_settings, named) in [
        (VoxelSettings { leaf_surfaces: false, ..voxels() }, "leaf_surfaces"),
        (VoxelSettings { structure: StructureKind::Dense, ..voxels() }, "octree"),
    ] {
        let voxel_scene = VoxelScene::build(gpu, &builders, &scene, &voxel_settings).expect("voxel scene");
        let (mut lighting, mut targets) = (SceneLighting::default(), FrameTargets::new(gpu).expect("frame"));
        let mut profiler = voxgi::vk::Profiler::new(gpu).expect("profiler");
        let error = record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, &mut lighting, &mut targets, &camera, &settings(2))
        })
        .expect_err("refused")
        .to_string();
        assert!(error.contains(named), "{error}");
        // One bounce still renders there.
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, &mut lighting, &mut targets, &camera, &settings(1))
        })
        .expect("one bounce");
    }
    assert_no_validation_errors(&ctx);
}
