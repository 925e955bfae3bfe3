//! Frames in flight without stalls: GI frames of the Cornell box with its lamp circling and its
//! glowing ball moving along its animation (so every frame re-renders the light views, re-voxelizes
//! the ball and re-injects both structures), recorded two in flight on one queue — frame N + 1
//! recorded and submitted while frame N may still run, each slot waited on only before it is
//! reused — against the same frames rendered one at a time, each waited on before the next.
//!
//! It checks: every frame in flight equals its one-at-a-time twin to the bit (every injection
//! sum is fixed point, so the atomics' order cannot move it), while consecutive frames differ by
//! more than `CONSECUTIVE_FRAMES_DIFFER_BY`, so a frame that read its neighbour's lamp or pose
//! fails; voxgi makes no
//! submit-and-wait of its own in a frame that allocates nothing (`Gpu::waited_submissions`: no
//! queue or device wait in the frame path); and the validation
//! layer, synchronization validation included, reports nothing. A change of light layout in
//! flight (the lamp switched off and on, two views' worth of maps retired) is among the frames.

mod common;

use std::sync::Arc;

use ash::vk;
use common::moving_ball::{BallScene, ball_scene};
use common::{assert_no_validation_errors, context};
use glam::Vec3;
use gpu_allocator::MemoryLocation;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene,
};
use voxgi::scene::{Animation, Camera, Light, LightKind, Scene};
use voxgi::vk::{Access, Buffer, Gpu, PassList, Profiler, Use, record_and_wait};

const SIZE: u32 = 24;
const FRAMES: u32 = 10;
const FRAMES_IN_FLIGHT: usize = 2;
/// Frames a second of the animation and of the lamp's circle.
const FRAMES_PER_SECOND: f32 = 8.0;
/// The least difference, relative to the frames' brightest value, between consecutive frames
/// (the lamp and the ball move every frame): the control that a frame reading its neighbour's
/// state would fail.
const CONSECUTIVE_FRAMES_DIFFER_BY: f32 = 1e-2;
/// At this frame the lamp becomes a spot light (one view instead of six: new light maps and
/// injection sums, the old ones retired while the frame before may still read them); the frame
/// after it returns to six views.
const RELAYOUT_FRAME: u32 = 5;

/// Whether frame `index` allocates storage (each slot's first frame, the new light layouts),
/// whose first clear may wait; every other frame must make voxgi wait for nothing.
fn allocates(index: u32) -> bool {
    index < FRAMES_IN_FLIGHT as u32 || index == RELAYOUT_FRAME || index == RELAYOUT_FRAME + 1
}

struct Rig {
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
    renderer: GiRenderer,
    moving: Scene,
    animation: Animation,
    lamp: Light,
    camera: Camera,
    _builders: VoxelBuilders,
}

impl Rig {
    fn new(gpu: &Arc<Gpu>) -> Self {
        let BallScene { voxel_scene, moving, animation, lamp, camera, builders } = ball_scene(gpu, 32);
        Self {
            voxel_scene,
            lighting: SceneLighting::default(),
            renderer: GiRenderer::new(gpu).expect("renderer"),
            lamp,
            camera,
            moving,
            animation,
            _builders: builders,
        }
    }

    /// Moves the ball to frame `index` and gives that frame's settings, its lamp moved too.
    fn frame(&mut self, index: u32) -> RenderSettings {
        let t = index as f32 / FRAMES_PER_SECOND;
        let pose = self.moving.pose(Some(&self.animation), t);
        self.voxel_scene.dynamic.as_mut().expect("the ball").place(&pose).expect("place");
        let mut lamp =
            Light { position: self.lamp.position + Vec3::new(0.3 * t.cos(), 0.0, 0.3 * t.sin()), ..self.lamp.clone() };
        if index == RELAYOUT_FRAME {
            lamp.kind = LightKind::Spot { inner_cone_angle: 0.6, outer_cone_angle: 0.9 };
            lamp.direction = Vec3::NEG_Y;
        }
        RenderSettings {
            width: SIZE,
            height: SIZE,
            output: Output::Final,
            shadow_map_size: 64,
            lights: LightSource::Custom(vec![lamp]),
            ..Default::default()
        }
    }
}

/// The frames one at a time: each recorded, submitted and waited on before the next.
fn one_at_a_time(gpu: &Arc<Gpu>) -> Vec<Vec<[f32; 4]>> {
    let mut rig = Rig::new(gpu);
    let mut targets = FrameTargets::new(gpu).expect("targets");
    let mut profiler = Profiler::new(gpu).expect("profiler");
    (0..FRAMES)
        .map(|index| {
            let settings = rig.frame(index);
            let Rig { voxel_scene, lighting, renderer, camera, .. } = &mut rig;
            record_and_wait(gpu, &mut profiler, |list| {
                renderer.record_frame(list, voxel_scene, lighting, &mut targets, camera, &settings)
            })
            .unwrap_or_else(|e| panic!("frame {index}: {e}"));
            targets.read_linear().expect("read back")
        })
        .collect()
}

/// One frame in flight's own command buffer, fence, targets and readback buffer.
struct Slot {
    cmd: vk::CommandBuffer,
    done: vk::Fence,
    targets: FrameTargets,
    readback: Buffer,
    /// The frame it last submitted, until read back.
    submitted: Option<u32>,
}

#[test]
fn two_frames_in_flight_equal_the_frames_one_at_a_time() {
    let ctx = context();
    let gpu = ctx.gpu();
    let expected = one_at_a_time(gpu);
    let brightest =
        expected.iter().flatten().flat_map(|p| p[..3].to_vec()).filter(|v| v.is_finite()).fold(0.0, f32::max);
    assert!(brightest > 0.0, "the frames are lit");
    let difference = |a: &[[f32; 4]], b: &[[f32; 4]]| {
        a.iter()
            .zip(b)
            .flat_map(|(p, q)| (0..3).map(move |c| (p[c], q[c])))
            .fold(0.0f32, |worst, (x, y)| if x.is_nan() && y.is_nan() { worst } else { worst.max((x - y).abs()) })
            / brightest
    };
    for index in 1..FRAMES as usize {
        let step = difference(&expected[index - 1], &expected[index]);
        assert!(step > CONSECUTIVE_FRAMES_DIFFER_BY, "frames {} and {index} differ by only {step}", index - 1);
    }

    let device = &gpu.device;
    let mut rig = Rig::new(gpu);
    let mut profiler = Profiler::with_frames_in_flight(gpu, FRAMES_IN_FLIGHT).expect("profiler");
    let pixels = u64::from(SIZE * SIZE);
    // SAFETY: the pool and the command buffers belong to this device and live until the end.
    let pool = unsafe {
        device.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(gpu.queue_family_index)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
            None,
        )
    }
    .expect("command pool");
    let mut slots: Vec<Slot> = (0..FRAMES_IN_FLIGHT)
        .map(|_| {
            let allocate = vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1);
            // SAFETY: as above.
            let cmd = unsafe { device.allocate_command_buffers(&allocate) }.expect("command buffer")[0];
            // SAFETY: a fence of this device.
            let done = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }.expect("fence");
            let usage = vk::BufferUsageFlags::TRANSFER_DST;
            let readback = Buffer::new(gpu, "frame readback", pixels * 16, usage, MemoryLocation::GpuToCpu)
                .expect("readback buffer");
            Slot { cmd, done, targets: FrameTargets::new(gpu).expect("targets"), readback, submitted: None }
        })
        .collect();
    let mut got: Vec<Option<Vec<[f32; 4]>>> = vec![None; FRAMES as usize];
    let mut still_running = 0;
    let mut waited_in_steady_frames = Vec::new();
    let finish = |slot: &mut Slot, got: &mut Vec<Option<Vec<[f32; 4]>>>| {
        if let Some(frame) = slot.submitted.take() {
            // SAFETY: the fence was submitted with the slot's frame.
            unsafe {
                device.wait_for_fences(&[slot.done], true, u64::MAX).and_then(|()| device.reset_fences(&[slot.done]))
            }
            .expect("wait for the slot's frame");
            got[frame as usize] = Some(slot.readback.read().expect("read back"));
        }
    };
    for index in 0..FRAMES {
        let previous = &slots[(index as usize + FRAMES_IN_FLIGHT - 1) % FRAMES_IN_FLIGHT];
        // SAFETY: the fence belongs to this device.
        if previous.submitted.is_some() && unsafe { device.get_fence_status(previous.done) } == Ok(false) {
            still_running += 1;
        }
        let slot = &mut slots[index as usize % FRAMES_IN_FLIGHT];
        finish(slot, &mut got);
        let settings = rig.frame(index);
        let Rig { voxel_scene, lighting, renderer, camera, .. } = &mut rig;
        let waits_before = gpu.waited_submissions();
        // SAFETY: the slot's previous submission completed (waited on above).
        unsafe { device.begin_command_buffer(slot.cmd, &vk::CommandBufferBeginInfo::default()) }.expect("begin");
        profiler.begin_frame(slot.cmd, index as usize);
        let mut list = PassList::new(gpu, slot.cmd, &mut profiler);
        renderer
            .record_frame(&mut list, voxel_scene, lighting, &mut slot.targets, camera, &settings)
            .unwrap_or_else(|e| panic!("frame {index}: {e}"));
        let linear = slot.targets.linear.as_ref().expect("the frame's output");
        let uses = [Use::image(linear, Access::TransferRead), Use::buffer(&slot.readback, Access::TransferWrite)];
        let (readback, raw_image, layout) = (slot.readback.raw, linear.raw, linear.layout());
        list.pass("read back", &uses, |cmd| {
            let region = vk::BufferImageCopy::default()
                .image_subresource(
                    vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1),
                )
                .image_extent(vk::Extent3D { width: SIZE, height: SIZE, depth: 1 });
            // SAFETY: the pass list put the image in a transfer-source layout and the buffer holds
            // every texel.
            unsafe { device.cmd_copy_image_to_buffer(cmd, raw_image, layout, readback, &[region]) };
            Ok(())
        })
        .expect("readback pass");
        list.finish();
        if !allocates(index) {
            waited_in_steady_frames.push((index, gpu.waited_submissions() - waits_before));
        }
        let to_host = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ);
        let cmds = [slot.cmd];
        // SAFETY: recording ends and the buffer is submitted once, with the slot's fence; all it
        // uses lives until the fence is waited on.
        unsafe {
            device.cmd_pipeline_barrier2(
                slot.cmd,
                &vk::DependencyInfo::default().memory_barriers(std::slice::from_ref(&to_host)),
            );
            device.end_command_buffer(slot.cmd).expect("end");
            device
                .queue_submit(gpu.queue, &[vk::SubmitInfo::default().command_buffers(&cmds)], slot.done)
                .expect("submit");
        }
        slot.submitted = Some(index);
    }
    for slot in &mut slots {
        finish(slot, &mut got);
    }
    println!("a frame was recorded while the one before still ran {still_running} times of {}", FRAMES - 1);
    assert!(waited_in_steady_frames.len() >= 5, "{waited_in_steady_frames:?}");
    assert!(
        waited_in_steady_frames.iter().all(|&(_, waits)| waits == 0),
        "voxgi waited on the GPU while recording frames in flight (frame, waits): {waited_in_steady_frames:?}"
    );
    for (index, (frame, twin)) in got.iter().zip(&expected).enumerate() {
        let frame = frame.as_ref().expect("every frame read back");
        let off = difference(frame, twin);
        assert_eq!(off, 0.0, "frame {index} in flight is off its one-at-a-time twin");
    }
    // SAFETY: every submission completed (finish waited on each slot's fence).
    unsafe {
        for slot in &slots {
            device.destroy_fence(slot.done, None);
        }
        device.destroy_command_pool(pool, None);
    }
    assert_no_validation_errors(&ctx);
}
