//! Deforming dynamic objects: a skinned strip whose knee an animation bends, and a triangle
//! whose morph weight an animation drives, played as dynamic objects beside a static wall. At
//! each pose (`DynamicVoxels::pose`) the frame copies the deformed vertices to the GPU before
//! it re-voxelizes them, and:
//! - their voxels equal, up to ties, the exact CPU voxelization of the same mesh posed on the
//!   host (`Scene::posed`, whose skinning and blending the loader tests check against closed
//!   forms), over the grid the objects were placed in; and differ from the previous pose's;
//! - the G-buffer draws them where the pose puts them: its depth agrees with a CPU ray cast of
//!   the host's pose at nearly every pixel (far fewer than against the previous pose), and the
//!   pixel seeing the knee's closed-form position sees the strip at the bent pose and the wall
//!   behind it at the straight one;
//! - two frames recorded (their host writes made) before either is submitted each draw their
//!   own pose: a frame's copy of the vertices is its own;
//! - a pose that does not fit the objects' grid is refused naming it, and leaves them as they
//!   were (the next frame re-voxelizes nothing and draws the last pose).

mod common;

use std::path::Path;

use ash::vk;

use common::gi::{nearest_hit_of, pixel_of, pixel_ray, record_frame, recorded};
use common::gltf_docs::{animated_morph_gltf, bent_strip_gltf};
use common::*;
use glam::{Mat4, Vec3};
use gpu_allocator::MemoryLocation;
use voxgi::gi::{
    FrameTargets, GiRenderer, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings,
};
use voxgi::passes::voxelize::VoxelMode;
use voxgi::reference;
use voxgi::scene::{Animation, Camera, Instance, Material, Mesh, Scene, load_gltf_slice, shapes};
use voxgi::vk::{Access, Buffer, Context, PassList, Profiler, Use};

const SIZE: u32 = 96;
/// Times an animation is sampled at to size the objects' grid.
const SWEEP_SAMPLES: u32 = 16;
/// How far (world units) the G-buffer's depth may lie from the CPU ray cast's and still agree:
/// depth is stored at half precision (a relative 2^-11, 0.002 at the 4 units the camera stands
/// off), and a pixel on a silhouette is covered by the rasterizer's sample rule, not its ray.
const DEPTH_TOLERANCE: f32 = 0.01;
/// The share of pixels whose depth may disagree with the ray cast of the pose (silhouette
/// pixels, whose centre ray grazes an edge).
const DISAGREEING_SHARE: f64 = 0.01;

/// `document` loaded, with a red wall at z = -0.5 behind what it holds.
fn with_wall(document: &serde_json::Value) -> Scene {
    let mut scene = load_gltf_slice(document.to_string().as_bytes(), Path::new("deforming.gltf")).expect("loads");
    scene.materials.push(Material { name: "wall".into(), ..Default::default() });
    let material = scene.materials.len() - 1;
    let corners = [(-1.6, -0.6), (1.6, -0.6), (1.6, 2.6), (-1.6, 2.6)].map(|(x, y)| Vec3::new(x, y, -0.5));
    scene.meshes.push(Mesh { name: "wall".into(), primitives: vec![shapes::quad(corners, material)] });
    scene.instances.push(Instance { mesh: scene.meshes.len() - 1, transform: Mat4::IDENTITY, node: None });
    scene
}

struct Rig {
    renderer: GiRenderer,
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
    frame: FrameTargets,
    camera: Camera,
    animation: Animation,
    /// The dynamic part, as split (posed on the host for the expectations).
    moving: Scene,
    _builders: VoxelBuilders,
}

impl Rig {
    fn new(ctx: &Context, scene: &Scene) -> Self {
        Self::with_width(ctx, scene, None)
    }

    /// With the objects' grid sized for objects `width` wide (default: their animation's
    /// widest pose).
    fn with_width(ctx: &Context, scene: &Scene, width: Option<f32>) -> Self {
        let gpu = ctx.gpu();
        let animation = scene.animations[0].clone();
        let (fixed, moving) = scene.split_dynamic(&[], Some(&animation)).expect("split");
        assert_eq!(moving.instances.len(), 1, "the deforming mesh is the dynamic part");
        assert_eq!(fixed.instances.len(), scene.instances.len() - 1, "the rest stays static");
        let mut bounds = fixed.bounds();
        bounds.include(&moving.swept_bounds(Some(&animation), SWEEP_SAMPLES));
        let width = width.unwrap_or_else(|| moving.placed_width(Some(&animation), SWEEP_SAMPLES));
        let builders = VoxelBuilders::new(gpu).expect("builders");
        let voxels = VoxelSettings { resolution: 64, ..Default::default() };
        let voxel_scene =
            VoxelScene::build_with_dynamic(gpu, &builders, &fixed, &moving, &bounds, width, &voxels).expect("build");
        Rig {
            renderer: GiRenderer::new(gpu).expect("renderer"),
            voxel_scene,
            lighting: SceneLighting::default(),
            frame: FrameTargets::new(gpu).expect("targets"),
            camera: Camera::framing(&bounds, 45f32.to_radians(), 1.0),
            animation,
            moving,
            _builders: builders,
        }
    }

    /// Poses the objects at `time`, renders the depth and returns it with the names of the
    /// passes recorded.
    fn pose_and_render(&mut self, ctx: &Context, time: f32) -> (Vec<[f32; 4]>, Vec<String>) {
        let dynamic = self.voxel_scene.dynamic.as_mut().expect("dynamic objects");
        let started = std::time::Instant::now();
        dynamic.pose(Some(&self.animation), time).expect("pose");
        println!("posed on the host in {:.2} ms", started.elapsed().as_secs_f64() * 1e3);
        self.render(ctx)
    }

    /// Renders the depth as the objects stand; returns it with the names of the passes recorded.
    fn render(&mut self, ctx: &Context) -> (Vec<[f32; 4]>, Vec<String>) {
        let settings = RenderSettings { width: SIZE, height: SIZE, output: Output::Depth, ..Default::default() };
        let state = (&self.voxel_scene, &mut self.lighting, &mut self.frame);
        let (passes, depth) = record_frame(ctx, &self.renderer, state, &self.camera, &settings);
        (depth, recorded(&passes).into_iter().map(str::to_owned).collect())
    }

    /// Compares the objects' voxels with the exact voxelization of their mesh posed on the host
    /// at `time`; returns the count of real (non-tie) mismatches and of reference voxels.
    fn voxels_against_host_pose(&self, time: f32) -> (usize, u64) {
        let dynamic = self.voxel_scene.dynamic.as_ref().expect("dynamic objects");
        let data = dynamic.voxels.read_back().expect("read back");
        let grid = dynamic.voxels.grid;
        let triangles = grid.grid_triangles(&self.moving.posed(Some(&self.animation), time));
        let expected = reference::voxelize(&triangles, grid.resolution, VoxelMode::Conservative);
        let comparison = compare(&data, &expected, &triangles, VoxelMode::Conservative);
        (comparison.real_mismatches.len(), comparison.reference)
    }

    /// Whether the pixel that sees `world` sees it (its depth is `world`'s distance).
    fn sees(&self, depth: &[[f32; 4]], world: Vec3) -> bool {
        let (x, y) = pixel_of(&self.camera, (SIZE as usize, SIZE as usize), world);
        (depth[y * SIZE as usize + x][0] - world.distance(self.camera.position)).abs() < DEPTH_TOLERANCE
    }

    /// The pixels whose depth disagrees with a CPU ray cast of `scene` (one sees geometry and
    /// the other not, or both do, more than `DEPTH_TOLERANCE` apart).
    fn depth_disagreements(&self, depth: &[[f32; 4]], scene: &Scene) -> usize {
        let triangles = scene.world_triangles();
        let size = (SIZE as usize, SIZE as usize);
        (0..size.0 * size.1)
            .filter(|&i| {
                let ray = pixel_ray(&self.camera, size, (i % size.0, i / size.0));
                let (seen, cast) = (depth[i][0], nearest_hit_of(&triangles, self.camera.position, ray));
                match cast {
                    Some(t) => seen.is_nan() || (seen - t).abs() >= DEPTH_TOLERANCE,
                    None => !seen.is_nan(),
                }
            })
            .count()
    }
}

/// Plays `scene`'s animation at `times` and checks the voxels and the depth at each against the
/// host's pose, and that consecutive poses differ in both; returns the depth frames.
fn play(ctx: &Context, scene: &Scene, times: &[f32]) -> (Rig, Vec<Vec<[f32; 4]>>) {
    let mut rig = Rig::new(ctx, scene);
    let mut frames = Vec::new();
    for (i, &time) in times.iter().enumerate() {
        let (depth, recorded) = rig.pose_and_render(ctx, time);
        assert!(recorded.iter().any(|n| n == "dynamic: vertices"), "{recorded:?}");
        let (mismatches, voxels) = rig.voxels_against_host_pose(time);
        println!("{} at {time} s: {voxels} voxels, {mismatches} real mismatches against the host's pose", scene.name);
        assert!(voxels > 0, "the posed mesh covers voxels");
        assert_eq!(mismatches, 0, "at {time} s the voxels are not those of the posed mesh");
        let animation = &scene.animations[0];
        let disagreeing = rig.depth_disagreements(&depth, &scene.posed(Some(animation), time));
        println!("  depth: {disagreeing} of {} pixels disagree with the ray cast of the pose", depth.len());
        assert!((disagreeing as f64) < DISAGREEING_SHARE * depth.len() as f64, "at {time} s");
        if let Some(&before) = i.checked_sub(1).map(|j| &times[j]) {
            // Negative controls: the previous pose's voxels and depth are not this one's.
            let (stale, _) = rig.voxels_against_host_pose(before);
            let stale_depth = rig.depth_disagreements(&depth, &scene.posed(Some(animation), before));
            println!("  against the pose at {before} s: {stale} real mismatches, {stale_depth} pixels disagree");
            assert!(stale > 0, "the poses at {before} s and {time} s voxelize alike: the test cannot tell");
            assert!(stale_depth > 4 * disagreeing.max(1), "the poses at {before} s and {time} s look alike");
        }
        frames.push(depth);
    }
    assert_no_validation_errors(ctx);
    (rig, frames)
}

#[test]
fn a_skinned_strip_is_voxelized_and_drawn_where_its_joints_put_it() {
    let ctx = context();
    let scene = with_wall(&bent_strip_gltf());
    // Straight at 0 s, the knee turned 45° at 0.5 s and 67.5° at 0.75 s (90° at 1 s, where the
    // animation loops back to straight).
    let (rig, frames) = play(&ctx, &scene, &[0.0, 0.5, 0.75]);
    // Closed form: straight, the upper half runs up to (0, 2); turned by 67.5° about (0, 1), it
    // runs along (-sin, cos) of that angle. A point on each, off the other pose's strip.
    let turned = 67.5f32.to_radians();
    let upper_straight = Vec3::new(0.0, 1.6, 0.0);
    let upper_bent = Vec3::new(0.0, 1.0, 0.0) + 0.6 * Vec3::new(-turned.sin(), turned.cos(), 0.0);
    let (straight, bent) = (&frames[0], &frames[2]);
    for (depth, on, off, pose) in
        [(straight, upper_straight, upper_bent, "straight"), (bent, upper_bent, upper_straight, "bent")]
    {
        assert!(rig.sees(depth, on), "{pose}: the strip is not drawn at {on}");
        assert!(!rig.sees(depth, off), "{pose}: the strip is drawn at {off}");
    }
}

#[test]
fn a_triangle_whose_weight_is_animated_is_voxelized_at_its_blend() {
    let ctx = context();
    let scene = with_wall(&animated_morph_gltf());
    play(&ctx, &scene, &[0.0, 1.0, 1.5]);
}

#[test]
fn a_walking_figure_is_voxelized_at_each_step() {
    let Some(folder) = shared_assets("gltf-samples/CesiumMan") else { return };
    let ctx = context();
    let scene = voxgi::scene::load_gltf(&folder.join("CesiumMan.glb")).expect("loads");
    play(&ctx, &scene, &[0.0, 0.5, 1.0]);
}

#[test]
fn two_poses_recorded_before_either_runs_each_draw_their_own() {
    let ctx = context();
    let gpu = ctx.gpu();
    let device = &gpu.device;
    let scene = with_wall(&bent_strip_gltf());
    let mut rig = Rig::new(&ctx, &scene);
    let times = [0.0, 0.75];
    let mut profiler = Profiler::with_frames_in_flight(gpu, times.len()).expect("profiler");
    // SAFETY: the pool, its command buffers and the fence belong to this device and live until
    // the end of the test, after the fence is waited on.
    let (pool, cmds, done) = unsafe {
        let info = vk::CommandPoolCreateInfo::default().queue_family_index(gpu.queue_family_index);
        let pool = device.create_command_pool(&info, None).expect("command pool");
        let allocate =
            vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(times.len() as u32);
        let cmds = device.allocate_command_buffers(&allocate).expect("command buffers");
        (pool, cmds, device.create_fence(&vk::FenceCreateInfo::default(), None).expect("fence"))
    };
    let bytes = u64::from(SIZE * SIZE) * 16;
    let mut slots: Vec<(FrameTargets, Buffer)> = (0..times.len())
        .map(|_| {
            let usage = vk::BufferUsageFlags::TRANSFER_DST;
            let readback = Buffer::new(gpu, "depth readback", bytes, usage, MemoryLocation::GpuToCpu).expect("buffer");
            (FrameTargets::new(gpu).expect("targets"), readback)
        })
        .collect();
    let settings = RenderSettings { width: SIZE, height: SIZE, output: Output::Depth, ..Default::default() };
    // Both frames are recorded, their host writes made, before either is submitted: a frame that
    // copied vertices from a buffer the next frame rewrites would draw the next frame's pose.
    for (index, (&time, &cmd)) in times.iter().zip(&cmds).enumerate() {
        let (targets, readback) = &mut slots[index];
        rig.voxel_scene.dynamic.as_mut().expect("dynamic objects").pose(Some(&rig.animation), time).expect("pose");
        // SAFETY: a fresh command buffer of this device.
        unsafe { device.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default()) }.expect("begin");
        profiler.begin_frame(cmd, index);
        let mut list = PassList::new(gpu, cmd, &mut profiler);
        rig.renderer
            .record_frame(&mut list, &rig.voxel_scene, &mut rig.lighting, targets, &rig.camera, &settings)
            .expect("frame");
        let linear = targets.linear.as_ref().expect("the frame's output");
        let uses = [Use::image(linear, Access::TransferRead), Use::buffer(readback, Access::TransferWrite)];
        let (raw_buffer, raw_image, layout) = (readback.raw, linear.raw, linear.layout());
        list.pass("read back", &uses, |cmd| {
            let layers = vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1);
            let region = vk::BufferImageCopy::default().image_subresource(layers).image_extent(vk::Extent3D {
                width: SIZE,
                height: SIZE,
                depth: 1,
            });
            // SAFETY: the list put the image in a transfer-source layout; the buffer holds it.
            unsafe { device.cmd_copy_image_to_buffer(cmd, raw_image, layout, raw_buffer, &[region]) };
            Ok(())
        })
        .expect("readback pass");
        list.finish();
        let to_host = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ);
        // SAFETY: the buffer is recording.
        unsafe {
            let dependency = vk::DependencyInfo::default().memory_barriers(std::slice::from_ref(&to_host));
            device.cmd_pipeline_barrier2(cmd, &dependency);
            device.end_command_buffer(cmd).expect("end");
        }
    }
    // SAFETY: each buffer is submitted once; everything they use lives until the fence is waited on.
    unsafe {
        device.queue_submit(gpu.queue, &[vk::SubmitInfo::default().command_buffers(&cmds)], done).expect("submit");
        device.wait_for_fences(&[done], true, u64::MAX).expect("wait");
    }
    let animation = &scene.animations[0];
    for (index, &time) in times.iter().enumerate() {
        let depth: Vec<[f32; 4]> = slots[index].1.read().expect("read back");
        let own = rig.depth_disagreements(&depth, &scene.posed(Some(animation), time));
        let other = rig.depth_disagreements(&depth, &scene.posed(Some(animation), times[1 - index]));
        println!("frame {index} ({time} s): {own} pixels disagree with its pose, {other} with the other frame's");
        assert!((own as f64) < DISAGREEING_SHARE * depth.len() as f64, "frame {index} does not draw its pose");
        assert!(other > 4 * own.max(1), "frame {index}: the two poses look alike");
    }
    // SAFETY: the GPU is done with both (the fence was waited on).
    unsafe {
        device.destroy_fence(done, None);
        device.destroy_command_pool(pool, None);
    }
    assert_no_validation_errors(&ctx);
}

#[test]
fn a_pose_that_does_not_fit_is_refused_and_leaves_the_objects_as_they_were() {
    let ctx = context();
    let scene = with_wall(&bent_strip_gltf());
    // A grid for objects 1.2 units wide (a 32-voxel region): the strip bent 90° (1.1 high)
    // fits, straight (2 high) does not.
    let mut rig = Rig::with_width(&ctx, &scene, Some(1.2));
    let bent = 0.999;
    let (before, _) = rig.pose_and_render(&ctx, bent);
    let dynamic = rig.voxel_scene.dynamic.as_mut().expect("dynamic objects");
    assert_eq!(dynamic.voxels.grid.resolution, 32);
    let placement = dynamic.placement();
    let message = dynamic.pose(Some(&rig.animation), 0.0).expect_err("straight does not fit").to_string();
    println!("refused: {message}");
    assert!(message.contains("do not fit the 32^3 region"), "{message}");
    assert_eq!(dynamic.placement(), placement, "a refused pose moved the objects");
    // The next frame is the last one again: nothing re-voxelized, the same depth, the voxels
    // still those of the bent pose.
    let (after, recorded) = rig.render(&ctx);
    assert!(!recorded.iter().any(|name| name.starts_with("dynamic")), "{recorded:?}");
    assert_eq!(
        after.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>(),
        before.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(rig.voxels_against_host_pose(bent).0, 0);
    // Placed again as it stands (a skinned mesh's instance stays at the identity), the strip is
    // voxelized anew with the bent vertices, not the refused ones.
    let dynamic = rig.voxel_scene.dynamic.as_mut().expect("dynamic objects");
    dynamic.place(&[Mat4::IDENTITY]).expect("the bent strip fits");
    let (_, recorded) = rig.render(&ctx);
    assert!(recorded.iter().any(|name| name == "dynamic: vertices"), "{recorded:?}");
    assert_eq!(rig.voxels_against_host_pose(bent).0, 0, "the refused pose's vertices were voxelized");
    assert_no_validation_errors(&ctx);
}
