//! The temporal filter (`RenderSettings::temporal_blend`, `passes::temporal`) against its
//! closed form, on the Cornell box at 32³:
//! - A still camera: the first frame (no history) and its repeats equal the unfiltered frame
//!   to the bit; after the lamp moves, each pixel is its own history, clamped into the range of
//!   the new frame's values over its 3×3 neighbours that see a surface, + blend · (new −
//!   clamped history), computed here from the frames' AO and indirect images; the clamp takes
//!   most of the change at once (the ghost left is far below the unclamped blend's); a frame of
//!   another output than the history's equals its unfiltered frame.
//! - A camera moved sideways by `SHIFT_PIXELS` pixels of the back wall, against a CPU model of
//!   the filter on the box's walls: each wall pixel's point projected into the history's image,
//!   the four history pixels around it weighted bilinearly where a CPU ray cast finds them on
//!   the same wall within the plane tolerance; a pixel with history is that history, clamped as
//!   above, blended with the new value, one without (entering the view, uncovered beside the tall block) is the
//!   unfiltered frame to the bit; `FrameTargets::reset_history` makes the next frame stand
//!   alone.
//! - Leave-out and refusals: no pass and no history memory without a blend; a pass noted as
//!   skipped, with its reason, where the output has no AO or indirect light; blends outside
//!   (0, 1] refused by name.

mod common;

use common::gi::{nearest_hit, pixel_ray};
use common::*;
use glam::Vec3;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene,
    VoxelSettings,
};
use voxgi::gpu_constants::{TEMPORAL_MIN_WEIGHT, TEMPORAL_PLANE_TOLERANCE};
use voxgi::scene::{Camera, Scene, cornell};
use voxgi::vk::{Context, PassRecord};

const SIZE: u32 = 48;
const BLEND: f32 = 0.25;
/// The moved camera's offset, in pixels at the back wall's depth.
const SHIFT_PIXELS: f32 = 6.5;

struct Rig {
    renderer: GiRenderer,
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
}

impl Rig {
    fn new(ctx: &Context, scene: &Scene) -> Self {
        let gpu = ctx.gpu();
        let builders = VoxelBuilders::new(gpu).expect("builders");
        let voxels = VoxelSettings { resolution: 32, ..Default::default() };
        let voxel_scene = VoxelScene::build(gpu, &builders, scene, &voxels).expect("voxel scene");
        Self { renderer: GiRenderer::new(gpu).expect("renderer"), voxel_scene, lighting: SceneLighting::default() }
    }

    /// One frame into `targets`: its passes and its linear output.
    fn frame(
        &mut self,
        ctx: &Context,
        targets: &mut FrameTargets,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> (Vec<PassRecord>, Vec<[f32; 4]>) {
        let state = (&self.voxel_scene, &mut self.lighting, targets);
        common::gi::record_frame(ctx, &self.renderer, state, camera, settings)
    }
}

fn settings(output: Output, temporal_blend: Option<f32>) -> RenderSettings {
    RenderSettings { width: SIZE, height: SIZE, output, shadow_map_size: 256, temporal_blend, ..Default::default() }
}

fn camera(scene: &Scene) -> Camera {
    Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0)
}

/// The frame's AO and indirect image (what the filter reads and writes), read back.
fn diffuse_of(targets: &FrameTargets) -> Vec<[f32; 4]> {
    targets.diffuse.as_ref().expect("a diffuse image").download().expect("read back")
}

/// `history` clamped, channel by channel, into the range of `new` over pixel `i`'s 3×3
/// neighbours that see a surface (`seen`), as the filter clamps it.
fn clamped(history: [f32; 4], new: &[[f32; 4]], seen: &dyn Fn(usize) -> bool, i: usize) -> [f32; 4] {
    let size = SIZE as usize;
    let (x, y) = ((i % size) as i64, (i / size) as i64);
    let (mut low, mut high) = (new[i], new[i]);
    for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
        let (qx, qy) = (x + dx, y + dy);
        if qx < 0 || qy < 0 || qx >= size as i64 || qy >= size as i64 || !seen(qy as usize * size + qx as usize) {
            continue;
        }
        let value = new[qy as usize * size + qx as usize];
        for c in 0..4 {
            low[c] = low[c].min(value[c]);
            high[c] = high[c].max(value[c]);
        }
    }
    [0, 1, 2, 3].map(|c| history[c].clamp(low[c], high[c]))
}

fn bits(frame: &[[f32; 4]]) -> Vec<u32> {
    frame.iter().flat_map(|p| p.map(f32::to_bits)).collect()
}

/// The filter's closed form: history + blend · (new − history), per channel.
fn blended(history: [f32; 4], new: [f32; 4]) -> [f32; 4] {
    [0, 1, 2, 3].map(|c| history[c] + BLEND * (new[c] - history[c]))
}

fn close(a: [f32; 4], b: [f32; 4]) -> bool {
    (0..4).all(|c| (a[c] - b[c]).abs() <= 1e-5 * (1.0 + b[c].abs()))
}

#[test]
fn a_still_camera_blends_each_pixel_with_its_own_history() {
    let ctx = context();
    let scene = cornell::cornell_box();
    let mut rig = Rig::new(&ctx, &scene);
    let camera = camera(&scene);
    let (mut filtered, mut unfiltered) =
        (FrameTargets::new(ctx.gpu()).expect("targets"), FrameTargets::new(ctx.gpu()).expect("targets"));
    let lamp = scene.lights.clone();
    let mut moved = lamp.clone();
    moved[0].position += Vec3::new(0.4, 0.0, 0.3);
    let with = |lights: &[voxgi::scene::Light], blend| RenderSettings {
        lights: LightSource::Custom(lights.to_vec()),
        ..settings(Output::Indirect, blend)
    };
    let (passes, first) = rig.frame(&ctx, &mut filtered, &camera, &with(&lamp, Some(BLEND)));
    assert!(common::gi::recorded(&passes).contains(&"temporal filter"), "{passes:?}");
    let (_, plain) = rig.frame(&ctx, &mut unfiltered, &camera, &with(&lamp, None));
    assert_eq!(bits(&first), bits(&plain), "the first frame has no history: it is the unfiltered frame");
    let (_, again) = rig.frame(&ctx, &mut filtered, &camera, &with(&lamp, Some(BLEND)));
    assert_eq!(bits(&again), bits(&plain), "a still frame repeated through the filter");
    let history = diffuse_of(&filtered);

    rig.frame(&ctx, &mut filtered, &camera, &with(&moved, Some(BLEND)));
    let got = diffuse_of(&filtered);
    let (_, plain_after) = rig.frame(&ctx, &mut unfiltered, &camera, &with(&moved, None));
    let new = diffuse_of(&unfiltered);
    let seen = |i: usize| plain_after[i][0].is_finite();
    let (mut checked, mut changed, mut held_in) = (0, 0, 0);
    // The change the filter leaves for later frames, with the clamp and as the blend alone
    // would leave it (the ghost of the old light).
    let (mut ghost, mut unclamped_ghost, mut total) = (0.0f64, 0.0f64, 0.0f64);
    for i in (0..new.len()).filter(|&i| seen(i)) {
        checked += 1;
        changed += usize::from(!close(history[i], new[i]));
        let kept = clamped(history[i], &new, &seen, i);
        held_in += usize::from(kept != history[i]);
        assert!(close(got[i], blended(kept, new[i])), "{:?}: history {:?}, new {:?}", got[i], history[i], new[i]);
        for c in 0..3 {
            ghost += f64::from((got[i][c] - new[i][c]).abs());
            unclamped_ghost += f64::from((blended(history[i], new[i])[c] - new[i][c]).abs());
            total += f64::from(new[i][c].abs());
        }
    }
    println!(
        "after the lamp moved: {changed} of {checked} pixels changed, {held_in} histories clamped; change left {:.4} of the frame's light ({:.4} by the blend alone)",
        ghost / total,
        unclamped_ghost / total
    );
    assert!(checked > 1000 && changed * 2 > checked, "{changed} of {checked} pixels changed with the lamp");
    assert!(held_in * 2 > changed, "the clamp took {held_in} of the {changed} changed pixels");
    assert!(ghost < 0.5 * unclamped_ghost, "the clamp leaves {ghost} of the blend's {unclamped_ghost}");

    // Another output holds other values in the same images: its first frame stands alone.
    let ao = RenderSettings { output: Output::Ao, ..with(&moved, Some(BLEND)) };
    let (_, first_ao) = rig.frame(&ctx, &mut filtered, &camera, &ao);
    let (_, plain_ao) =
        rig.frame(&ctx, &mut unfiltered, &camera, &RenderSettings { temporal_blend: None, ..ao.clone() });
    assert_eq!(bits(&first_ao), bits(&plain_ao), "the first AO frame after indirect ones");
    assert_no_validation_errors(&ctx);
}

/// Where `world` lies in `camera`'s `size`-square image, in pixels from the first pixel's
/// centre (column, row).
fn image_position(camera: &Camera, world: Vec3) -> (f32, f32) {
    let right = camera.forward.cross(camera.up).normalize();
    let d = world - camera.position;
    let depth = d.dot(camera.forward);
    let tan = (0.5 * camera.fov_y).tan();
    let u = d.dot(right) / (depth * tan);
    let v = d.dot(camera.up) / (depth * tan);
    ((u + 1.0) * 0.5 * SIZE as f32 - 0.5, (1.0 - v) * 0.5 * SIZE as f32 - 0.5)
}

/// The box's wall a point lies on, as (axis, coordinate): the Cornell box spans [-1, 1]³.
fn wall_of(point: Vec3) -> Option<(usize, f32)> {
    (0..3)
        .flat_map(|axis| [-1.0f32, 1.0].map(|side| (axis, side)))
        .find(|&(axis, side)| (point[axis] - side).abs() < 1e-4)
}

#[test]
fn a_moved_camera_takes_the_history_where_it_saw_the_same_surface() {
    let ctx = context();
    let scene = cornell::cornell_box();
    let mut rig = Rig::new(&ctx, &scene);
    let before = camera(&scene);
    let depth = before.position.z + 1.0;
    let pixel = 2.0 * depth * (0.5 * before.fov_y).tan() / SIZE as f32;
    let right = before.forward.cross(before.up).normalize();
    let after = Camera { position: before.position + right * SHIFT_PIXELS * pixel, ..before.clone() };
    // Fixed cones: each surface point's AO is the same whichever pixel sees it.
    let ao = RenderSettings { interleaved_cones: false, ..settings(Output::Ao, Some(BLEND)) };
    let unfiltered_ao = RenderSettings { temporal_blend: None, ..ao.clone() };
    let (mut filtered, mut unfiltered) =
        (FrameTargets::new(ctx.gpu()).expect("targets"), FrameTargets::new(ctx.gpu()).expect("targets"));
    rig.frame(&ctx, &mut filtered, &before, &ao);
    let old = diffuse_of(&filtered);
    rig.frame(&ctx, &mut filtered, &after, &ao);
    let got = diffuse_of(&filtered);
    let (_, new_ao) = rig.frame(&ctx, &mut unfiltered, &after, &unfiltered_ao);
    let new = diffuse_of(&unfiltered);
    let seen_now = |i: usize| new_ao[i][0].is_finite();

    // The filter's model: a pixel on one of the box's walls projects into the history's image,
    // and each of the four history pixels around counts with its bilinear weight where the
    // point it saw lies within the plane tolerance of that wall.
    let size = SIZE as usize;
    let tolerance = TEMPORAL_PLANE_TOLERANCE * rig.voxel_scene.grid.voxel_size as f32;
    let seen = |camera: &Camera, x: usize, y: usize| {
        let direction = pixel_ray(camera, (size, size), (x, y));
        nearest_hit(&scene, camera.position, direction).map(|t| camera.position + direction * t)
    };
    let (mut taken, mut rejected) = (0, 0);
    for y in 0..size {
        for x in 0..size {
            let Some(point) = seen(&after, x, y) else { continue };
            let Some((axis, side)) = wall_of(point) else { continue };
            let (column, row) = image_position(&before, point);
            let (first_x, first_y) = (column.floor(), row.floor());
            let (fx, fy) = (column - first_x, row - first_y);
            let (mut history, mut weight) = ([0.0f32; 4], 0.0f32);
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let (qx, qy) = (first_x as i64 + dx, first_y as i64 + dy);
                let bilinear = (if dx == 1 { fx } else { 1.0 - fx }) * (if dy == 1 { fy } else { 1.0 - fy });
                if bilinear <= 0.0 || qx < 0 || qy < 0 || qx >= size as i64 || qy >= size as i64 {
                    continue;
                }
                let (qx, qy) = (qx as usize, qy as usize);
                if seen(&before, qx, qy).is_some_and(|q| (q[axis] - side).abs() <= tolerance) {
                    let value = old[qy * size + qx];
                    for c in 0..4 {
                        history[c] += bilinear * value[c];
                    }
                    weight += bilinear;
                }
            }
            let (i, now) = (y * size + x, new[y * size + x]);
            if weight >= TEMPORAL_MIN_WEIGHT + 0.05 {
                let expected = blended(clamped(history.map(|h| h / weight), &new, &seen_now, i), now);
                let near = (0..4).all(|c| (got[i][c] - expected[c]).abs() <= 2e-3);
                assert!(near, "({x}, {y}): {:?}, expected {expected:?} (history weight {weight})", got[i]);
                taken += 1;
            } else if weight <= TEMPORAL_MIN_WEIGHT - 0.05 {
                assert_eq!(got[i].map(f32::to_bits), now.map(f32::to_bits), "({x}, {y}): no history (weight {weight})");
                rejected += 1;
            }
        }
    }
    println!("wall pixels: {taken} took their history, {rejected} found none (off screen or hidden before)");
    assert!(taken > 500 && rejected > 10, "{taken}, {rejected}");

    // A reset history: the next frame stands alone.
    filtered.reset_history();
    let (_, reset) = rig.frame(&ctx, &mut filtered, &before, &ao);
    let (_, plain) = rig.frame(&ctx, &mut unfiltered, &before, &unfiltered_ao);
    assert_eq!(bits(&reset), bits(&plain), "after reset_history");
    assert_no_validation_errors(&ctx);
}

#[test]
fn no_blend_no_pass_and_blends_outside_the_unit_interval_are_refused() {
    let ctx = context();
    let scene = cornell::cornell_box();
    let mut rig = Rig::new(&ctx, &scene);
    let camera = camera(&scene);
    let mut targets = FrameTargets::new(ctx.gpu()).expect("targets");
    let (passes, _) = rig.frame(&ctx, &mut targets, &camera, &settings(Output::Ao, None));
    assert!(!passes.iter().any(|p| p.name == "temporal filter"), "{passes:?}");
    let without = targets.bytes();
    rig.frame(&ctx, &mut targets, &camera, &settings(Output::Ao, Some(BLEND)));
    let history = 2 * 2 * u64::from(SIZE * SIZE) * 16;
    assert_eq!(targets.bytes(), without + history, "two sets of RGBA32F history and surfaces");
    let (passes, _) = rig.frame(&ctx, &mut targets, &camera, &settings(Output::Direct, Some(BLEND)));
    let skipped = passes.iter().find(|p| p.name == "temporal filter").and_then(|p| p.skipped.clone());
    assert!(skipped.is_some_and(|why| why.contains("neither AO nor indirect")), "{passes:?}");
    assert!(targets.bytes() < without, "the direct output keeps no history");
    for blend in [0.0, -0.5, 1.5, f32::NAN, f32::INFINITY] {
        let error = rig.renderer.check(&camera, &settings(Output::Ao, Some(blend))).expect_err("refused");
        assert!(error.to_string().contains("temporal blend"), "{blend}: {error}");
    }
    assert_no_validation_errors(&ctx);
}
