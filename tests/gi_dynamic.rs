//! Dynamic objects: a glowing green ball moving through the Cornell box is voxelized anew into its own
//! voxels after each move, without rebuilding the static octree, and the cones see it: its
//! colour bleeds onto the wall it is near and it occludes the floor beside it, at each of two
//! positions, and frame by frame as it moves; its AO is close to that of the same ball built
//! into the static structure.

mod common;

use common::*;
use glam::{Mat4, Quat, Vec3, Vec4};
use voxgi::gi::{
    FrameTargets, GiRenderer, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings,
    view_projection,
};
use voxgi::scene::{Aabb, Camera, Instance, Material, Scene, SceneNode, cornell, shapes};
use voxgi::vk::{PassRecord, Profiler, record_and_wait};

const RADIUS: f32 = 0.3;
const SIZE: u32 = 64;
/// Front left (clear of the tall block) and back right (clear of the short one).
const FRONT_LEFT: Vec3 = Vec3::new(-0.55, -0.65, 0.55);
const BACK_RIGHT: Vec3 = Vec3::new(0.55, -0.65, -0.5);
/// The ball glows green, so its colour on the walls stands out of the room's own bounce.
const BALL_GLOW: Vec3 = Vec3::new(0.1, 2.0, 0.1);
/// AO counts occluders this close (world units): the probes lie within it of the ball.
const AO_RADIUS: f32 = 0.6;
/// Two frames that should be the same are compared to the bit: every injection sum is fixed
/// point, so the order of the GPU's atomics cannot move them (with float sums in the ball's grid
/// one scene built twice measured up to 2e-6 apart with lavapipe on 8 threads). A move changes
/// the frame by at least this much (relative, summed over the pixels; measured 0.9-2.9 %), the
/// negative controls' bound: a light-view texel left stale or a sum left in would show.
const A_MOVE_CHANGES_AT_LEAST: f32 = 1e-3;

fn ball_at(centre: Vec3) -> Mat4 {
    Mat4::from_scale_rotation_translation(Vec3::splat(RADIUS), Quat::IDENTITY, centre)
}

/// The Cornell box with a blue ball under a node named "ball" at `centre`.
fn box_with_ball(centre: Vec3) -> Scene {
    let mut scene = cornell::cornell_box();
    scene.materials.push(Material {
        name: "glowing green".into(),
        base_color: Vec4::new(0.05, 0.95, 0.05, 1.0),
        emissive: BALL_GLOW,
        ..Default::default()
    });
    let material = scene.materials.len() - 1;
    scene.meshes.push(voxgi::scene::Mesh { name: "ball".into(), primitives: vec![shapes::icosphere(3, material)] });
    scene.nodes.push(SceneNode {
        name: "ball".into(),
        parent: None,
        translation: centre,
        rotation: Quat::IDENTITY,
        scale: Vec3::splat(RADIUS),
    });
    scene.instances.push(Instance { mesh: scene.meshes.len() - 1, transform: ball_at(centre), node: Some(0) });
    scene
}

/// How wide the ball's own grid is: the whole volume, or the ball's own width (a region that
/// follows it).
#[derive(Clone, Copy, Debug)]
enum Reach {
    Volume,
    Ball,
}

/// How the ball is made dynamic: its grid's resolution over the whole volume and its width.
struct Moving {
    coarse: Option<u32>,
    reach: Reach,
}

/// The bounds of the ball at `centre`.
fn ball_bounds(centre: Vec3) -> Aabb {
    Aabb { min: centre - RADIUS, max: centre + RADIUS }
}

struct Rig {
    renderer: GiRenderer,
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
    frame: FrameTargets,
    profiler: Profiler,
    camera: Camera,
    _builders: VoxelBuilders,
}

fn settings(output: Output) -> RenderSettings {
    RenderSettings {
        width: SIZE,
        height: SIZE,
        output,
        shadow_map_size: 256,
        ao_radius: Some(AO_RADIUS),
        ..Default::default()
    }
}

impl Rig {
    fn new(ctx: &voxgi::vk::Context, scene: &Scene, dynamic: bool) -> Self {
        Self::with_dynamic(ctx, scene, dynamic.then_some(Moving { coarse: None, reach: Reach::Volume }))
    }

    /// With `moving`, the ball is dynamic.
    fn with_dynamic(ctx: &voxgi::vk::Context, scene: &Scene, moving: Option<Moving>) -> Self {
        let gpu = ctx.gpu();
        let builders = VoxelBuilders::new(gpu).expect("builders");
        let coarse = moving.as_ref().and_then(|m| m.coarse);
        let voxels = VoxelSettings { resolution: 64, dynamic_resolution: coarse, ..Default::default() };
        let voxel_scene = if let Some(Moving { reach, .. }) = moving {
            let (fixed, ball) = scene.split_dynamic(&["ball".into()], None).expect("split");
            let width = match reach {
                Reach::Volume => scene.bounds().size().length(),
                Reach::Ball => ball.placed_width(None, 1),
            };
            VoxelScene::build_with_dynamic(gpu, &builders, &fixed, &ball, &scene.bounds(), width, &voxels)
                .expect("build")
        } else {
            VoxelScene::build(gpu, &builders, scene, &voxels).expect("build")
        };
        let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
        Rig {
            renderer: GiRenderer::new(gpu).expect("renderer"),
            voxel_scene,
            lighting: SceneLighting::default(),
            frame: FrameTargets::new(gpu).expect("targets"),
            profiler: Profiler::new(gpu).expect("profiler"),
            camera,
            _builders: builders,
        }
    }

    fn render(&mut self, ctx: &voxgi::vk::Context, output: Output) -> (Vec<[f32; 4]>, Vec<PassRecord>) {
        self.render_with(ctx, &settings(output))
    }

    fn render_with(&mut self, ctx: &voxgi::vk::Context, settings: &RenderSettings) -> (Vec<[f32; 4]>, Vec<PassRecord>) {
        let ((), passes) = record_and_wait(ctx.gpu(), &mut self.profiler, |list| {
            self.renderer.record_frame(
                list,
                &self.voxel_scene,
                &mut self.lighting,
                &mut self.frame,
                &self.camera,
                settings,
            )
        })
        .expect("frame");
        (self.frame.read_linear().expect("read back"), passes)
    }

    fn move_ball(&mut self, centre: Vec3) {
        self.voxel_scene.dynamic.as_mut().expect("dynamic objects").place(&[ball_at(centre)]).expect("place");
    }

    /// The value at the pixel that sees `world` (from the frame's own camera matrix).
    fn at(&self, image: &[[f32; 4]], world: Vec3) -> [f32; 4] {
        let clip = view_projection(&self.voxel_scene, &self.camera, SIZE, SIZE) * world.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        let x = ((ndc.x + 1.0) * 0.5 * SIZE as f32) as usize;
        let y = ((ndc.y + 1.0) * 0.5 * SIZE as f32) as usize;
        image[y.min(SIZE as usize - 1) * SIZE as usize + x.min(SIZE as usize - 1)]
    }
}

fn names(passes: &[PassRecord]) -> Vec<&str> {
    passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.as_str()).collect()
}

/// A white surface the camera sees next to the ball at `centre`: the floor in front of the
/// front-left position, the back wall above the back-right one.
fn probe_near(centre: Vec3) -> Vec3 {
    if centre == FRONT_LEFT { Vec3::new(-1.0, -0.45, 0.55) } else { Vec3::new(0.55, -0.2, -1.0) }
}

/// Green over red of a surface's indirect light.
fn green_share(value: [f32; 4]) -> f32 {
    value[1] / value[0].max(1e-9)
}

#[test]
fn a_moving_ball_occludes_the_floor_and_colours_the_wall_it_is_near() {
    moving_ball_at_dynamic_resolution(None);
}

#[test]
fn a_ball_in_a_grid_half_as_fine_still_occludes_and_colours() {
    moving_ball_at_dynamic_resolution(Some(32));
}

fn moving_ball_at_dynamic_resolution(coarse: Option<u32>) {
    let ctx = context();
    let scene = box_with_ball(FRONT_LEFT);
    let mut rig = Rig::with_dynamic(&ctx, &scene, Some(Moving { coarse, reach: Reach::Ball }));
    println!(
        "dynamic voxels {:.1} MiB",
        rig.voxel_scene.dynamic.as_ref().expect("ball").bytes() as f64 / f64::from(1 << 20)
    );
    let mut measured = Vec::new();
    for (step, centre) in [FRONT_LEFT, BACK_RIGHT].into_iter().enumerate() {
        if step > 0 {
            rig.move_ball(centre);
        }
        let (ao, passes) = rig.render(&ctx, Output::Ao);
        let recorded = names(&passes);
        assert!(recorded.contains(&"dynamic: voxelize: rasterize"), "{recorded:?}");
        assert!(
            !recorded.iter().any(|p| p.starts_with("octree") || p.starts_with("voxelize")),
            "static rebuilt: {recorded:?}"
        );
        let (indirect, _) = rig.render(&ctx, Output::Indirect);
        // Both probes in this frame: the one beside the ball and the one it left (or will go to).
        let probes = [probe_near(FRONT_LEFT), probe_near(BACK_RIGHT)];
        let ao_at = probes.map(|p| rig.at(&ao, p)[0]);
        let green_at = probes.map(|p| green_share(rig.at(&indirect, p)));
        println!("ball at {centre}: AO at the probes {ao_at:?}, green/red of their indirect light {green_at:?}");
        measured.push((ao_at, green_at));
    }
    // Frame by frame at each probe: the ball beside it occludes it and turns its light green.
    for probe in 0..2 {
        let (ao_with, ao_without) = (measured[probe].0[probe], measured[1 - probe].0[probe]);
        let (green_with, green_without) = (measured[probe].1[probe], measured[1 - probe].1[probe]);
        assert!(
            ao_with + 0.05 < ao_without,
            "probe {probe}: AO {ao_with} with the ball beside it, {ao_without} without"
        );
        assert!(
            green_with > 1.3 * green_without,
            "probe {probe}: green/red {green_with} with the ball, {green_without} without"
        );
    }

    // Not moved: its voxels are reused.
    let (_, passes) = rig.render(&ctx, Output::Ao);
    let reason = passes.iter().find(|p| p.name == "dynamic: voxelize").and_then(|p| p.skipped.clone());
    assert_eq!(reason.as_deref(), Some("the dynamic objects did not move"), "{passes:?}");
    assert_no_validation_errors(&ctx);
}

/// Mean absolute difference of `a` from `b` over their first `channels` channels, relative to
/// `b`'s mean (pixels that see the background, NaN, left out).
fn relative_difference(a: &[[f32; 4]], b: &[[f32; 4]], channels: usize) -> f32 {
    let pairs: Vec<([f32; 4], [f32; 4])> =
        a.iter().zip(b).filter(|(a, b)| a[0].is_finite() && b[0].is_finite()).map(|(a, b)| (*a, *b)).collect();
    assert!(pairs.len() > (SIZE * SIZE / 2) as usize);
    let error: f32 = pairs.iter().map(|(a, b)| (0..channels).map(|c| (a[c] - b[c]).abs()).sum::<f32>()).sum::<f32>();
    let level: f32 = pairs.iter().map(|(_, b)| (0..channels).map(|c| b[c].abs()).sum::<f32>()).sum::<f32>();
    error / level.max(1e-9)
}

#[test]
fn a_dynamic_ball_gives_about_the_frame_of_the_same_ball_built_in() {
    let ctx = context();
    let scene = box_with_ball(BACK_RIGHT);
    let mut built_in = Rig::new(&ctx, &scene, false);
    // Its grid over the whole volume, and over a region around it alone.
    let own = Moving { coarse: None, reach: Reach::Ball };
    let mut dynamic = [Rig::new(&ctx, &scene, true), Rig::with_dynamic(&ctx, &scene, Some(own))];
    for (output, bound) in [(Output::Ao, 0.02), (Output::Indirect, 0.08)] {
        let (b, _) = built_in.render(&ctx, output);
        for (rig, grid) in dynamic.iter_mut().zip(["the whole volume", "the ball's region"]) {
            let (a, _) = rig.render(&ctx, output);
            let relative = relative_difference(&a, &b, if output == Output::Ao { 1 } else { 3 });
            println!(
                "{output:?}, the ball dynamic over {grid} against built into the octree: mean error {:.1} % of the mean",
                relative * 100.0
            );
            assert!(relative < bound, "{output:?}, {grid}: {relative}");
        }
    }
    assert_no_validation_errors(&ctx);
}

#[test]
fn a_ball_gets_a_grid_of_its_own_width_that_follows_it() {
    let ctx = context();
    let scene = box_with_ball(FRONT_LEFT);
    let mut whole = Rig::new(&ctx, &scene, true);
    let mut own = Rig::with_dynamic(&ctx, &scene, Some(Moving { coarse: None, reach: Reach::Ball }));
    let [whole_voxels, own_voxels] = [&whole, &own].map(|rig| rig.voxel_scene.dynamic.as_ref().expect("ball"));
    // The box spans 2 units in 64 - 3 voxels (Grid::fit's padding); the ball 0.6 units, 19 voxels
    // rounded up, 2 free each side and 1 for the centring: 24 → a 32^3 region, an eighth of the
    // volume.
    assert_eq!(whole_voxels.voxels.grid.resolution, 64);
    assert_eq!(own_voxels.voxels.grid.resolution, 32);
    let (whole_bytes, own_bytes) = (whole_voxels.bytes(), own_voxels.bytes());
    println!("dynamic voxels over the whole volume {whole_bytes} B, over the ball's own region {own_bytes} B");
    assert!(8 * own_bytes <= whole_bytes + whole_bytes / 8, "{own_bytes} B against {whole_bytes} B");

    let mut origins = Vec::new();
    for centre in [FRONT_LEFT, BACK_RIGHT] {
        whole.move_ball(centre);
        own.move_ball(centre);
        let grid = own.voxel_scene.dynamic.as_ref().expect("ball").voxels.grid;
        let far = grid.origin + glam::DVec3::splat(grid.voxel_size * f64::from(grid.resolution));
        let ball = ball_bounds(centre);
        assert!(grid.origin.cmple(ball.min.as_dvec3()).all() && far.cmpge(ball.max.as_dvec3()).all(), "{grid:?}");
        origins.push(grid.origin);
        let (a, _) = own.render(&ctx, Output::Ao);
        let (b, _) = whole.render(&ctx, Output::Ao);
        let relative = relative_difference(&a, &b, 1);
        println!(
            "AO with the ball at {centre}: its own region against the whole volume's grid {:.4} %",
            relative * 100.0
        );
        assert!(relative < 0.01, "{centre}: {relative}");
    }
    assert_ne!(origins[0], origins[1], "the region did not follow the ball");
    // Wider than the grid was built for: refused, naming the limit.
    let inflated = Mat4::from_scale_rotation_translation(Vec3::splat(3.0 * RADIUS), Quat::IDENTITY, FRONT_LEFT);
    let refused = own.voxel_scene.dynamic.as_mut().expect("ball").place(&[inflated]);
    let message = refused.expect_err("placed wider than its grid").to_string();
    assert!(message.contains("do not fit the 32^3 region"), "{message}");
    // A width too small for the ball where it rests is refused at the build.
    let (fixed, ball) = scene.split_dynamic(&["ball".into()], None).expect("split");
    let builders = VoxelBuilders::new(ctx.gpu()).expect("builders");
    let settings = VoxelSettings { resolution: 64, ..Default::default() };
    let built = VoxelScene::build_with_dynamic(ctx.gpu(), &builders, &fixed, &ball, &scene.bounds(), 0.0, &settings);
    let message = built.err().expect("built narrower than the ball").to_string();
    assert!(message.contains("do not fit"), "{message}");
    assert_no_validation_errors(&ctx);
}

#[test]
fn a_ball_in_its_own_region_is_lit_as_in_the_whole_volume() {
    let ctx = context();
    // Not glowing: all the ball's radiance is the lamp's light injected into its voxels, from
    // the light-view texels its region projects to (the views that cannot see it are skipped).
    let mut scene = box_with_ball(FRONT_LEFT);
    scene.materials.last_mut().expect("the ball's material").emissive = Vec3::ZERO;
    let mut whole = Rig::new(&ctx, &scene, true);
    let mut own = Rig::with_dynamic(&ctx, &scene, Some(Moving { coarse: None, reach: Reach::Ball }));
    let (a, passes) = own.render(&ctx, Output::Voxels);
    let (b, _) = whole.render(&ctx, Output::Voxels);
    let skipped = passes
        .iter()
        .filter(|p| {
            p.name.starts_with("dynamic: inject") && p.skipped.as_deref() == Some("the grid lies outside the view")
        })
        .count();
    assert!(skipped > 0, "{:?}", names(&passes));
    // The same texels add the same radiance to the same voxels (the region is on the volume's
    // voxel lattice); the sums' fixed-point units follow each grid's extent, so they round
    // differently (measured 4e-10).
    let relative = relative_difference(&a, &b, 3);
    println!("the voxels seen, the ball in its own region against the whole volume: {:.2e}", relative);
    assert!(relative < 1e-6, "{relative}");
    assert_no_validation_errors(&ctx);
}

/// A ball a third the size of the others, at `centre`.
fn small_ball_at(centre: Vec3) -> Mat4 {
    Mat4::from_scale_rotation_translation(Vec3::splat(RADIUS / 3.0), Quat::IDENTITY, centre)
}

/// The box with a ball a third of the usual size at `centre`.
fn small_ball_scene(centre: Vec3) -> Scene {
    let mut scene = box_with_ball(centre);
    scene.nodes[0].scale = Vec3::splat(RADIUS / 3.0);
    scene.instances.last_mut().expect("the ball").transform = small_ball_at(centre);
    scene
}

/// The passes named `prefix` … that ran, and those skipped for `reason`.
fn count_passes(passes: &[PassRecord], prefix: &str, reason: Option<&str>) -> usize {
    passes.iter().filter(|p| p.name.starts_with(prefix) && p.skipped.as_deref() == reason).count()
}

#[test]
fn a_move_renders_again_only_the_light_views_that_see_the_ball() {
    let ctx = context();
    // A small ball (a 16³ region, 0.52 units wide) by the red wall, which the lamp's -x view
    // sees, moves to the front right corner, which that view cannot see (all of its region lies
    // at x > 0): only the view's memory of where the ball was makes it render again. Views that
    // see neither region (the +y one: both lie below the lamp) are left alone.
    let (by_the_wall, in_the_corner) = (Vec3::new(-0.7, 0.5, 0.0), Vec3::new(0.65, -0.75, 0.65));
    let own = || Some(Moving { coarse: None, reach: Reach::Ball });
    let mut moved = Rig::with_dynamic(&ctx, &small_ball_scene(by_the_wall), own());
    let mut built_there = Rig::with_dynamic(&ctx, &small_ball_scene(in_the_corner), own());
    // The same moves with one set of injection sums, every view injected again after a move.
    let mut one_set = Rig::with_dynamic(&ctx, &small_ball_scene(by_the_wall), own());
    let one_set_settings = |output| RenderSettings { view_sums: false, ..settings(output) };
    assert_eq!(moved.voxel_scene.dynamic.as_ref().expect("ball").voxels.grid.resolution, 16);
    let (before, first) = moved.render(&ctx, Output::Final);
    one_set.render_with(&ctx, &one_set_settings(Output::Final));
    assert!(names(&first).contains(&"light views (6 x 256^2)"), "{:?}", names(&first));
    // On the way, a frame that needs no light maps (AO alone): they stay as they were, and the
    // next lit frame still knows where they last saw the ball.
    let on_the_way = Vec3::new(0.0, -0.75, 0.65);
    for rig in [&mut moved, &mut one_set] {
        rig.voxel_scene.dynamic.as_mut().expect("ball").place(&[small_ball_at(on_the_way)]).expect("place");
    }
    let (_, ao_only) = moved.render(&ctx, Output::Ao);
    one_set.render_with(&ctx, &one_set_settings(Output::Ao));
    assert!(!names(&ao_only).iter().any(|name| name.starts_with("light views")), "{:?}", names(&ao_only));
    for rig in [&mut moved, &mut one_set] {
        rig.voxel_scene.dynamic.as_mut().expect("ball").place(&[small_ball_at(in_the_corner)]).expect("place");
    }
    let (after, passes) = moved.render(&ctx, Output::Final);
    let (after_one_set, one_set_passes) = one_set.render_with(&ctx, &one_set_settings(Output::Final));
    let light_views: Vec<&str> = names(&passes).into_iter().filter(|name| name.starts_with("light views")).collect();
    println!("after the move: {light_views:?}");
    // Each view drawn again only over the texels that see where the ball was or is.
    let counts: Vec<usize> =
        light_views[0].split(|c: char| !c.is_ascii_digit()).filter_map(|n| n.parse().ok()).collect();
    assert!(light_views.len() == 1 && light_views[0].ends_with(" in part x 256^2)"), "{light_views:?}");
    let (drawn, of, in_part) = (counts[0], counts[1], counts[2]);
    assert_eq!((of, in_part), (6, drawn), "{light_views:?}");
    // The static structure's sums are kept per view: only the views drawn again are injected
    // again, over the part drawn once that part's old contributions were taken back out, or
    // whole; the others' sums are kept (the static grid, the whole box, is in every view).
    let static_passes = |passes: &[PassRecord], verb: &str, skipped: Option<&str>| {
        let prefix = format!("{verb} light 0 view");
        passes.iter().filter(|p| p.name.starts_with(&prefix) && p.skipped.as_deref() == skipped).count()
    };
    let kept = static_passes(&passes, "inject", Some("its sums are kept: the view's maps did not change"));
    assert_eq!((static_passes(&passes, "inject", None), kept), (drawn, 6 - drawn), "{passes:?}");
    // A part taken out and added back costs about twice its texels, so views whose part is half
    // of what they inject or more are injected again whole instead.
    let taken_back = static_passes(&passes, "take back", None);
    println!("views drawn again: {drawn}, of which updated in part: {taken_back}");
    assert!((1..=drawn).contains(&taken_back), "{passes:?}");
    assert_eq!(static_passes(&one_set_passes, "inject", None), 6, "{one_set_passes:?}");
    let stats = moved.lighting.inject_stats().expect("stats").expect("injected");
    assert_eq!(stats.sums_clamped, 0, "{stats:?}");
    let sets = |rig: &Rig| rig.lighting.radiance().expect("radiance").accumulators().sets;
    assert_eq!((sets(&moved), sets(&one_set)), (6, 1));
    // Injecting the changed parts alone gives the frame of injecting every view again (both
    // static sums are fixed point, in the same units).
    let relative = relative_difference(&after, &after_one_set, 3);
    println!("sums kept per view against one set injected again: {relative:e}");
    assert_eq!(relative, 0.0);
    // The view left alone sees neither place, and the texels outside the parts drawn again see
    // the ball neither then nor now, so the maps hold what a fresh render would; the kept sums
    // are integers, whose sums do not depend on their order, so the frame is the one of the
    // ball built where it moved to.
    let (fresh, _) = built_there.render(&ctx, Output::Final);
    let relative = relative_difference(&after, &fresh, 3);
    println!("the moved ball's frame against the ball built there: {relative:e}");
    assert_eq!(relative, 0.0);
    // Negative control: the move itself changes the frame.
    let moved_by = relative_difference(&before, &fresh, 3);
    println!("the frame before the move against the ball built there: {:.4} %", moved_by * 100.0);
    assert!(moved_by > A_MOVE_CHANGES_AT_LEAST, "{moved_by}");
    // Not moved: no view is rendered again.
    let (_, still) = moved.render(&ctx, Output::Final);
    let reason = still.iter().find(|p| p.name == "light views").and_then(|p| p.skipped.clone());
    assert_eq!(reason.as_deref(), Some("the lights did not change: their maps are reused"), "{still:?}");
    assert_no_validation_errors(&ctx);
}

#[test]
fn small_moves_update_the_static_radiance_only_where_the_ball_changed_it() {
    let ctx = context();
    // The small ball on the floor, far below the lamp, moves a little twice: each move draws the
    // views that see it only over the texels that see where it was or is, takes that part's old
    // light out of the static sums and adds its new light, and the filter recomputes only the
    // nodes that depend on the leaves those texels reach. With injection maps as large as the
    // shadow maps, and half as large (drawn apart, each over its own texels).
    let places = [Vec3::new(0.6, -0.75, 0.6), Vec3::new(0.45, -0.75, 0.6), Vec3::new(0.45, -0.75, 0.45)];
    let own = || Some(Moving { coarse: None, reach: Reach::Ball });
    for injection_stride in [1, 2] {
        let kept = RenderSettings { injection_stride, ..settings(Output::Final) };
        let one_set_settings = RenderSettings { view_sums: false, ..kept.clone() };
        let mut moved = Rig::with_dynamic(&ctx, &small_ball_scene(places[0]), own());
        let mut one_set = Rig::with_dynamic(&ctx, &small_ball_scene(places[0]), own());
        let (before, _) = moved.render_with(&ctx, &kept);
        one_set.render_with(&ctx, &one_set_settings);
        for &place in &places[1..] {
            for rig in [&mut moved, &mut one_set] {
                rig.voxel_scene.dynamic.as_mut().expect("ball").place(&[small_ball_at(place)]).expect("place");
            }
            let (after, passes) = moved.render_with(&ctx, &kept);
            let (after_one_set, _) = one_set.render_with(&ctx, &one_set_settings);
            let kept_reason = Some("its sums are kept: the view's maps did not change");
            let drawn = 6 - count_passes(&passes, "inject light 0 view", kept_reason);
            let in_part = count_passes(&passes, "take back light 0 view", None);
            let filter: Vec<&str> = names(&passes)
                .into_iter()
                .filter(|name| name.starts_with("radiance") && (name.contains(": mip") || name.contains(": bricks")))
                .collect();
            let changed_only = !filter.is_empty() && filter.iter().all(|name| name.ends_with(" (changed leaves)"));
            println!(
                "stride {injection_stride}, ball at {place}: {drawn} views drawn again, {in_part} in part; \
                 filter over the changed leaves only: {changed_only}"
            );
            assert!(drawn > 0 && in_part == drawn && changed_only, "{passes:?}");
            let relative = relative_difference(&after, &after_one_set, 3);
            println!("  against one set of sums injected again whole: {relative:e}");
            assert_eq!(relative, 0.0);
        }
        let (last, _) = moved.render_with(&ctx, &kept);
        let mut built_there = Rig::with_dynamic(&ctx, &small_ball_scene(places[2]), own());
        let (fresh, _) = built_there.render_with(&ctx, &kept);
        let relative = relative_difference(&last, &fresh, 3);
        println!("stride {injection_stride}: after both moves, against the ball built there: {relative:e}");
        assert_eq!(relative, 0.0);
        // Negative control: the two small moves change the frame.
        let moved_by = relative_difference(&before, &fresh, 3);
        println!("stride {injection_stride}: before the moves against the ball built there: {:.4} %", moved_by * 100.0);
        assert!(moved_by > A_MOVE_CHANGES_AT_LEAST, "{moved_by}");
    }
    assert_no_validation_errors(&ctx);
}
