//! `voxgi view`: the GI frame every frame in a window. Two frames in flight (each with its own
//! command buffer, fence, acquire semaphore, frame targets and profiler queries), never waited
//! for when the lights, the view or the dynamic objects change, FIFO present,
//! the swapchain recreated on resize, minimise/restore and out-of-date or suboptimal presents.
//! A free-fly camera, light controls, a view cycle and live per-pass timings; `--frames N
//! --screenshot F.png` renders N frames, saves the last presented image and exits.

mod controls;
mod swapchain;
mod timings;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use ash::vk;
use gpu_allocator::MemoryLocation;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, SkySource, VoxelBuilders, VoxelScene,
    VoxelSettings,
};
use voxgi::scene::{Animation, Scene};
use voxgi::vk::barrier;
use voxgi::vk::{Buffer, Context, ContextOptions, PassList, PassRecord, Profiler};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{DeviceEvent, DeviceId, ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

use self::controls::{Controls, KEY_MAP, Request, View};
use self::swapchain::Swapchain;
use self::timings::FrameStats;
use crate::load_scene;
use crate::view::{GiArgs, ViewArgs};

/// Frames the CPU records ahead of the GPU: one recording while the other renders.
const FRAMES_IN_FLIGHT: usize = 2;
/// How often the window title's figures are refreshed, seconds.
const TITLE_INTERVAL_SECONDS: f64 = 0.5;
/// The demo's temporal blend unless --temporal gives one: each frame weighs a quarter, so a
/// change of the light settles to 5 % in 10 frames, and in the flicker study (Cornell box with
/// the ball, 128³, 160×120) AO changes 0.95 times as much as the reference's from frame to frame
/// where unfiltered frames change 1.62 times (0.5: 1.17 times).
const DEMO_TEMPORAL_BLEND: f32 = 0.25;
/// The share of the step toward its measured exposure a demo frame takes (auto exposure): at
/// 30 frames a second, nine tenths of a change in about 0.7 s, as eyes adapt.
const DEMO_EXPOSURE_ADAPTATION: f32 = 0.1;
/// The sizes `--cycle-sizes` steps through, as fractions of the starting size.
const CYCLE_SCALES: [(u32, u32); 4] = [(3, 4), (5, 4), (1, 2), (1, 1)];

#[derive(clap::Args)]
pub struct DemoArgs {
    #[command(flatten)]
    view: ViewArgs,
    #[command(flatten)]
    gi: GiArgs,
    /// Render this many frames, then exit (default: until the window is closed).
    #[arg(long)]
    frames: Option<u64>,
    /// With --frames: save the last presented image to this PNG.
    #[arg(long, requires = "frames")]
    screenshot: Option<PathBuf>,
    /// Every N frames, ask the window for the next of a few sizes: exercises swapchain
    /// recreation while frames are in flight.
    #[arg(long)]
    cycle_sizes: Option<u64>,
    /// Every N frames, minimise the window, and restore it N frames later (a window manager
    /// does it; the exit line counts the frames drawn while the window was minimised).
    #[arg(long)]
    cycle_minimise: Option<u64>,
    /// Move the light every frame as the right arrow key does (the table then shows what a
    /// moving light costs).
    #[arg(long)]
    move_light: bool,
    /// Move the camera forward every frame as the W key does.
    #[arg(long)]
    move_camera: bool,
    /// Seconds between the per-pass tables (one more is printed at exit).
    #[arg(long, default_value_t = 5.0)]
    table_every: f64,
    /// glTF nodes whose meshes (and their children's) are dynamic: voxelized apart, again after
    /// every move, never rebuilding the static structure. Comma-separated or repeated.
    #[arg(long, value_delimiter = ',')]
    dynamic: Vec<String>,
    /// Play the scene's N-th glTF animation (default: the first, if it has any); the nodes it
    /// drives, and the meshes it skins or morphs, are dynamic.
    #[arg(long, conflicts_with = "still")]
    animation: Option<usize>,
    /// Play no animation.
    #[arg(long)]
    still: bool,
    /// Voxels per axis of the dynamic objects' own grid (a power of two no finer than --res;
    /// default --res): coarser costs an eighth per halving.
    #[arg(long)]
    dynamic_res: Option<u32>,
    /// The built-in Cornell box with a glowing ball circling the floor (a dynamic object).
    #[arg(long, conflicts_with = "scene")]
    ball: bool,
    /// Enable the Khronos validation layer and fail on any error it reports.
    #[arg(long)]
    validate: bool,
}

/// The animation time step of a `--frames` run, seconds: frame N shows time N × this, the
/// same on every machine.
const FIXED_STEP_SECONDS: f32 = 1.0 / 30.0;
/// Times at which an animation is sampled to fit the voxel grid around every pose.
const SWEEP_SAMPLES: u32 = 64;

/// How the dynamic part of the scene moves.
struct Motion {
    animation: Option<Animation>,
    started: Instant,
}

/// What one frame in flight owns.
struct FrameSlot {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    /// Signalled when the frame's submission completed.
    done: vk::Fence,
    /// Signalled when the acquired swapchain image may be written.
    acquired: vk::Semaphore,
    targets: FrameTargets,
    /// The passes the frame recorded, read with its timings once it completed.
    passes: Vec<PassRecord>,
    submitted: bool,
    /// The presented image copied out, with its size and format, for `--screenshot`.
    screenshot: Option<(Buffer, vk::Extent2D, vk::Format)>,
}

struct WindowState {
    window: Window,
    surface_loader: ash::khr::surface::Instance,
    surface: vk::SurfaceKHR,
    swapchain: Option<Swapchain>,
    /// The swapchain no longer matches the window.
    stale: bool,
}

/// The demo's state; fields drop in order, the Vulkan context last.
struct Demo {
    args: DemoArgs,
    window: Option<WindowState>,
    slots: Vec<FrameSlot>,
    profiler: Profiler,
    renderer: GiRenderer,
    voxel_scene: VoxelScene,
    /// The scene's light maps and radiance, shared by the frames in flight.
    lighting: SceneLighting,
    _builders: VoxelBuilders,
    base: RenderSettings,
    controls: Controls,
    /// A shift key is held (for Shift+V).
    shift: bool,
    stats: FrameStats,
    /// Swapchains created so far (the first one included).
    swapchains: u32,
    /// Minimise requests made by --cycle-minimise, and frames drawn while the window system
    /// reported the window minimised.
    minimise_requests: u64,
    minimised_frames: u64,
    frame: u64,
    last_step: Instant,
    last_title: Instant,
    start_size: (u32, u32),
    error: Option<anyhow::Error>,
    scene_name: String,
    motion: Option<Motion>,
    context: Context,
}

/// The animation `args` ask the demo to play: --animation N, else the scene's first; none with
/// --still.
fn played_animation(args: &DemoArgs, scene: &Scene) -> anyhow::Result<Option<Animation>> {
    Ok(match (args.still, args.animation) {
        (true, _) => None,
        (false, Some(index)) => {
            Some(
                scene.animations.get(index).cloned().with_context(|| {
                    format!("--animation {index}: the scene has {} animations", scene.animations.len())
                })?,
            )
        }
        (false, None) => scene.animations.first().cloned(),
    })
}

pub fn run(args: DemoArgs) -> anyhow::Result<()> {
    let scene = if args.ball {
        voxgi::scene::cornell::cornell_box_with_ball()
    } else {
        load_scene(args.view.scene.as_deref(), args.view.strict)?.0
    };
    let animation = played_animation(&args, &scene)?;
    // A played animation is framed over all it reaches (a walking figure stays in view).
    let framed = animation.as_ref().map_or_else(|| scene.bounds(), |a| scene.swept_bounds(Some(a), SWEEP_SAMPLES));
    let camera = args.view.camera_framing(&scene, &framed)?;
    let event_loop = EventLoop::new().context("opening the window system (is DISPLAY set?)")?;
    let display = event_loop.display_handle().context("the window system's display")?;
    let surface_extensions = ash_window::enumerate_required_extensions(display.as_raw())
        .context("the Vulkan surface extensions of this window system")?
        .iter()
        // SAFETY: ash-window returns pointers to the extension names' static strings.
        .map(|&name| unsafe { std::ffi::CStr::from_ptr(name) })
        .collect();
    let options = ContextOptions {
        validation: args.validate,
        instance_extensions: surface_extensions,
        device_extensions: vec![ash::khr::swapchain::NAME],
        ..Default::default()
    };
    let context = Context::new(&options).context("setting up Vulkan for a window")?;
    let mut demo = Demo::new(args, &scene, (camera, animation), context)?;
    event_loop.run_app(&mut demo).context("running the window's event loop")?;
    if let Some(error) = demo.error.take() {
        return Err(error);
    }
    demo.stats.print_and_reset(&demo.context.gpu().device_name(), demo.context.gpu().is_software());
    println!("swapchain   created {} times for {} frames", demo.swapchains, demo.frame);
    if demo.args.cycle_minimise.is_some() {
        println!(
            "minimised   {} requests; the window was minimised during {} of {} frames",
            demo.minimise_requests, demo.minimised_frames, demo.frame
        );
    }
    if demo.args.validate {
        let errors = demo.context.validation().errors();
        anyhow::ensure!(errors == 0, "the validation layer reported {errors} errors");
    }
    Ok(())
}

impl Demo {
    fn new(
        args: DemoArgs,
        scene: &Scene,
        (camera, animation): (voxgi::scene::Camera, Option<Animation>),
        context: Context,
    ) -> anyhow::Result<Self> {
        let gpu = context.gpu().clone();
        // The leaves keep their surfaces whatever the count, so that B can turn bounces on.
        let voxel_settings = VoxelSettings {
            dynamic_resolution: args.dynamic_res,
            leaf_surfaces: true,
            ..args.gi.voxel_settings(&args.view)
        };
        let lights = args.view.lights(scene)?;
        // Resolved once: the frames pass the lights the controls move as custom lights, which
        // would take the default sun's sky away; a daylight sky is made again when its sun moves
        // (follow_the_sun).
        let sky = args.view.sky(scene)?.sky(&lights, &scene.lights).map_or(SkySource::None, SkySource::Custom);
        let base = RenderSettings {
            lights,
            sky,
            // A light moved by the arrows relights the scene every frame: one bounce a frame
            // keeps those frames' cost that of one bounce.
            bounces_per_frame: Some(1),
            ..args.gi.settings(&args.view)?
        };
        let base = RenderSettings {
            temporal_blend: base.temporal_blend.or(Some(DEMO_TEMPORAL_BLEND)),
            exposure_adaptation: Some(DEMO_EXPOSURE_ADAPTATION),
            ..base
        };
        let (base, warnings) = base.clamped();
        for warning in warnings {
            eprintln!("warning: {warning}");
        }
        let renderer = GiRenderer::new(&gpu)?;
        renderer.check(&camera, &base)?;
        let started = Instant::now();
        let builders = VoxelBuilders::new(&gpu)?;
        let (voxel_scene, motion) = if args.dynamic.is_empty() && animation.is_none() {
            (VoxelScene::build(&gpu, &builders, scene, &voxel_settings)?, None)
        } else {
            let (fixed, moving) = scene.split_dynamic(&args.dynamic, animation.as_ref())?;
            let mut bounds = fixed.bounds();
            bounds.include(&moving.swept_bounds(animation.as_ref(), SWEEP_SAMPLES));
            let width = moving.placed_width(animation.as_ref(), SWEEP_SAMPLES);
            println!(
                "dynamic     {} instances{}",
                moving.instances.len(),
                animation.as_ref().map_or(String::new(), |a| format!(
                    ", animation '{}' ({:.1} s)",
                    a.name,
                    a.duration()
                ))
            );
            let voxel_scene =
                VoxelScene::build_with_dynamic(&gpu, &builders, &fixed, &moving, &bounds, width, &voxel_settings)?;
            (voxel_scene, Some(Motion { animation, started: Instant::now() }))
        };
        println!("device      {}", gpu.device_name());
        println!(
            "scene       {} — {} triangles; {}^3 {:?} built in {:.2} s",
            scene.name,
            scene.triangle_count(),
            voxel_settings.resolution,
            voxel_settings.structure,
            started.elapsed().as_secs_f64()
        );
        let lights = base.lights.lights(&scene.lights);
        let view = match args.gi.output {
            Output::Voxels => View::Voxels,
            other => View::Frame(other),
        };
        let mut controls =
            Controls::new(camera, lights, view, scene.bounds(), voxel_scene.leaf_level(), base.voxel_level);
        controls.soft_shadows = base.soft_shadows;
        if args.move_light {
            controls.key(KeyCode::ArrowRight, true, false);
        }
        if args.move_camera {
            controls.key(KeyCode::KeyW, true, false);
        }
        let mib = |bytes: u64| bytes as f64 / f64::from(1 << 20);
        let dynamic_bytes = voxel_scene.dynamic.as_ref().map_or(0, voxgi::gi::DynamicVoxels::bytes);
        let dynamic_grid = voxel_scene.dynamic.as_ref().map_or(String::new(), |d| {
            format!(" over a {}^3 region of {}^3", d.voxels.grid.resolution, d.volume_resolution())
        });
        println!(
            "memory      structure {:.1} MiB, of which the dynamic objects' voxels {:.3} MiB{dynamic_grid} (their radiance comes with the first lit frame)",
            mib(voxel_scene.bytes()),
            mib(dynamic_bytes)
        );
        println!("keys:");
        for (keys, what) in KEY_MAP {
            println!("  {keys:<28} {what}");
        }
        let mut slots = Vec::new();
        for _ in 0..FRAMES_IN_FLIGHT {
            slots.push(FrameSlot::new(&context)?);
        }
        let start_size = args.view.size;
        Ok(Self {
            window: None,
            slots,
            profiler: Profiler::with_frames_in_flight(&gpu, FRAMES_IN_FLIGHT)?,
            renderer,
            voxel_scene,
            lighting: SceneLighting::default(),
            _builders: builders,
            base,
            controls,
            shift: false,
            stats: FrameStats::new(Duration::from_secs_f64(args.table_every.max(0.0))),
            swapchains: 0,
            minimise_requests: 0,
            minimised_frames: 0,
            frame: 0,
            last_step: Instant::now(),
            last_title: Instant::now(),
            start_size,
            error: None,
            scene_name: scene.name.clone(),
            motion,
            args,
            context,
        })
    }

    fn open_window(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let (width, height) = self.start_size;
        let attributes = Window::default_attributes()
            .with_title(format!("voxgi — {}", self.scene_name))
            .with_inner_size(PhysicalSize::new(width, height));
        let window = event_loop.create_window(attributes).context("creating the window")?;
        let display = window.display_handle().context("the window's display")?.as_raw();
        let handle = window.window_handle().context("the window's handle")?.as_raw();
        // SAFETY: the display and window handles are valid while `window` lives, and the surface
        // is destroyed before it (WindowState's Drop order in Demo::drop).
        let surface =
            unsafe { ash_window::create_surface(self.context.entry(), self.context.instance(), display, handle, None) }
                .context("creating the window's Vulkan surface")?;
        let surface_loader = ash::khr::surface::Instance::new(self.context.entry(), self.context.instance());
        self.window = Some(WindowState { window, surface_loader, surface, swapchain: None, stale: true });
        Ok(())
    }

    /// Waits until the GPU is done with every submitted frame.
    fn wait_for_frames(&self) -> anyhow::Result<()> {
        let device = &self.context.gpu().device;
        for slot in &self.slots {
            if slot.submitted {
                // SAFETY: the fence belongs to this device and was submitted.
                unsafe { device.wait_for_fences(&[slot.done], true, u64::MAX) }.context("vkWaitForFences")?;
            }
        }
        Ok(())
    }

    /// A new swapchain for the window's current size; the old one is destroyed once the queue
    /// is idle, which also covers its presents.
    fn recreate_swapchain(&mut self) -> anyhow::Result<bool> {
        let gpu = self.context.gpu().clone();
        let Some(state) = self.window.as_mut() else { return Ok(false) };
        let size = state.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        // SAFETY: waiting on the demo's own queue; nothing else submits to it.
        unsafe { gpu.device.queue_wait_idle(gpu.queue) }.context("vkQueueWaitIdle")?;
        let mut old = state.swapchain.take();
        let new = Swapchain::new(&gpu, &state.surface_loader, state.surface, (size.width, size.height), old.as_ref());
        if let Some(old) = old.as_mut() {
            old.destroy(&gpu.device);
        }
        let new = new?;
        if self.args.screenshot.is_some() && !new.readable {
            bail!("--screenshot: this window's images cannot be copied from (no TRANSFER_SRC usage)");
        }
        state.swapchain = Some(new);
        state.stale = false;
        self.swapchains += 1;
        Ok(true)
    }

    /// Makes a daylight sky again for the moved sun (the first directional light), so that its
    /// glow stays where the sun is; other skies stay as they are.
    fn follow_the_sun(&mut self) -> anyhow::Result<()> {
        let SkySource::Custom(sky) = &self.base.sky else { return Ok(()) };
        let Some(made_for) = sky.map.daylight_sun else { return Ok(()) };
        let sun = self.controls.lights.iter().find(|light| light.kind == voxgi::scene::LightKind::Directional);
        if let Some(sun) = sun.filter(|sun| sun.direction != made_for) {
            let followed = voxgi::scene::Sky::daylight(sun.direction)?.with_intensity(sky.intensity);
            self.base.sky = SkySource::Custom(followed);
        }
        Ok(())
    }

    fn frame_settings(&self, extent: vk::Extent2D) -> RenderSettings {
        let (output, voxel_level) = match self.controls.view {
            View::Frame(output) => (output, self.base.voxel_level),
            View::Voxels => (Output::Voxels, Some(self.controls.voxel_level)),
        };
        RenderSettings {
            width: extent.width,
            height: extent.height,
            output,
            voxel_level,
            terms: self.controls.terms,
            lights: LightSource::Custom(self.controls.lights.clone()),
            sky: if self.controls.sky { self.base.sky.clone() } else { SkySource::None },
            bounces: if self.controls.bounces { self.base.bounces } else { 1 },
            soft_shadows: self.controls.soft_shadows,
            temporal_blend: self.base.temporal_blend.filter(|_| self.controls.temporal),
            ..self.base.clone()
        }
    }

    /// Renders and presents one frame; `Ok(false)` when there is nothing to draw into.
    fn draw(&mut self) -> anyhow::Result<bool> {
        let Some(state) = self.window.as_ref() else { return Ok(false) };
        let size = state.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        let extent_now = state.swapchain.as_ref().map(|s| s.extent);
        if (state.stale || extent_now != Some(vk::Extent2D { width: size.width, height: size.height }))
            && !self.recreate_swapchain()?
        {
            return Ok(false);
        }
        let gpu = self.context.gpu().clone();
        let slot_index = (self.frame % FRAMES_IN_FLIGHT as u64) as usize;
        self.finish_slot(slot_index)?;

        let now = Instant::now();
        if self.controls.advance((now - self.last_step).as_secs_f32()) {
            self.follow_the_sun()?;
        }
        self.last_step = now;
        self.pose_dynamic_objects()?;
        let state = self.window.as_ref().expect("checked above");
        let swapchain = state.swapchain.as_ref().expect("recreated above");
        let settings = self.frame_settings(swapchain.extent);
        let camera = self.controls.camera.clone();
        // A change of lights, view or terms, or a move of the dynamic objects, needs no wait:
        // what the host writes for a frame is the frame's own, and what the frame replaces of
        // the scene's lighting its slot keeps until the slot is reused.
        let slot = &mut self.slots[slot_index];
        let Some((image_index, _suboptimal)) = swapchain.acquire(slot.acquired)? else {
            self.window.as_mut().expect("checked above").stale = true;
            return Ok(true);
        };
        let image = swapchain.images[image_index as usize];
        let last_frame = self.args.frames.is_some_and(|n| self.frame + 1 >= n);
        let device = &gpu.device;
        // SAFETY: the slot's previous submission completed (finish_slot waited on its fence).
        unsafe {
            device.reset_command_pool(slot.pool, vk::CommandPoolResetFlags::empty())?;
            let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            device.begin_command_buffer(slot.cmd, &begin)?;
        }
        self.profiler.begin_frame(slot.cmd, slot_index);
        let mut list = PassList::new(&gpu, slot.cmd, &mut self.profiler);
        self.renderer.record_frame(
            &mut list,
            &self.voxel_scene,
            &mut self.lighting,
            &mut slot.targets,
            &camera,
            &settings,
        )?;
        slot.passes = list.finish();
        let display = slot.targets.display.as_ref().context("the frame has a display image")?;
        let screenshot = if last_frame && self.args.screenshot.is_some() {
            let bytes = u64::from(swapchain.extent.width) * u64::from(swapchain.extent.height) * 4;
            let usage = vk::BufferUsageFlags::TRANSFER_DST;
            Some(Buffer::new(&gpu, "screenshot", bytes, usage, MemoryLocation::GpuToCpu)?)
        } else {
            None
        };
        record_present_copy(device, slot.cmd, display, image, swapchain.extent, screenshot.as_ref());
        // SAFETY: the command buffer is recording.
        unsafe { device.end_command_buffer(slot.cmd) }?;
        slot.screenshot = screenshot.map(|b| (b, swapchain.extent, swapchain.format));
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(slot.acquired)
            .stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(swapchain.rendered[image_index as usize])
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let buffers = [vk::CommandBufferSubmitInfo::default().command_buffer(slot.cmd)];
        let submit = vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .signal_semaphore_infos(&signals)
            .command_buffer_infos(&buffers);
        // SAFETY: the fence is unsignalled only from here until the submission completes; every
        // resource the buffer uses lives in the demo until the fence is waited on.
        unsafe {
            device.reset_fences(&[slot.done])?;
            device.queue_submit2(gpu.queue, &[submit], slot.done).context("vkQueueSubmit2")?;
        }
        slot.submitted = true;
        let stale = swapchain.present(gpu.queue, image_index)?;
        self.window.as_mut().expect("checked above").stale |= stale;
        self.stats.presented();
        self.frame += 1;
        Ok(true)
    }

    /// Places the dynamic objects at this frame's time of their animation.
    fn pose_dynamic_objects(&mut self) -> anyhow::Result<()> {
        let Some(motion) = &self.motion else { return Ok(()) };
        let Some(animation) = &motion.animation else { return Ok(()) };
        let time = match self.args.frames {
            Some(_) => self.frame as f32 * FIXED_STEP_SECONDS,
            None => motion.started.elapsed().as_secs_f32(),
        };
        if let Some(dynamic) = self.voxel_scene.dynamic.as_mut() {
            dynamic.pose(Some(animation), time)?;
        }
        Ok(())
    }

    /// Waits for slot `index`'s last submission, records its timings and writes its screenshot.
    fn finish_slot(&mut self, index: usize) -> anyhow::Result<()> {
        let device = self.context.gpu().device.clone();
        let slot = &mut self.slots[index];
        if !slot.submitted {
            return Ok(());
        }
        // SAFETY: the fence was submitted with the slot's last frame.
        unsafe { device.wait_for_fences(&[slot.done], true, u64::MAX) }.context("vkWaitForFences")?;
        slot.submitted = false;
        let timings = self.profiler.read_frame(index)?;
        self.stats.completed(&slot.passes, &timings);
        if let (Some((buffer, extent, format)), Some(path)) = (slot.screenshot.take(), &self.args.screenshot) {
            save_screenshot(path, &buffer, extent, format)?;
            println!("wrote       {}", path.display());
        }
        Ok(())
    }

    fn after_frame(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        if self.last_title.elapsed().as_secs_f64() >= TITLE_INTERVAL_SECONDS {
            if let Some(state) = &self.window {
                let view = match self.controls.moving_light() {
                    Some(light) => format!("{}, arrows move '{light}'", self.controls.view_name()),
                    None => self.controls.view_name(),
                };
                state.window.set_title(&self.stats.title(&view));
            }
            self.last_title = Instant::now();
        }
        if self.stats.due() {
            let gpu = self.context.gpu();
            self.stats.print_and_reset(&gpu.device_name(), gpu.is_software());
        }
        if let (Some(every), Some(state)) = (self.args.cycle_sizes, &self.window) {
            if every > 0 && self.frame % every == 0 {
                let (num, den) = CYCLE_SCALES[((self.frame / every) as usize) % CYCLE_SCALES.len()];
                let (w, h) = self.start_size;
                let size = PhysicalSize::new((w * num / den).max(1), (h * num / den).max(1));
                let _ = state.window.request_inner_size(size);
            }
        }
        if let (Some(every), Some(state)) = (self.args.cycle_minimise, &self.window) {
            if state.window.is_minimized() == Some(true) {
                self.minimised_frames += 1;
            }
            if every > 0 && self.frame % every == 0 {
                let minimise = (self.frame / every) % 2 == 1;
                state.window.set_minimized(minimise);
                self.minimise_requests += u64::from(minimise);
            }
        }
        if self.args.frames.is_some_and(|n| self.frame >= n) {
            self.wait_for_frames()?;
            for index in 0..self.slots.len() {
                self.finish_slot(index)?;
            }
            event_loop.exit();
        }
        Ok(())
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, error: anyhow::Error) {
        self.error.get_or_insert(error);
        event_loop.exit();
    }
}

impl ApplicationHandler for Demo {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(error) = self.open_window(event_loop) {
                self.fail(event_loop, error);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(_) => {
                if let Some(state) = self.window.as_mut() {
                    state.stale = true;
                    state.window.request_redraw();
                }
            }
            WindowEvent::KeyboardInput { event, .. } => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    let pressed = event.state == ElementState::Pressed;
                    if pressed && event.repeat {
                        return;
                    }
                    match self.controls.key(code, pressed, self.shift) {
                        Request::None => {}
                        Request::PrintTable => {
                            let gpu = self.context.gpu();
                            self.stats.print_and_reset(&gpu.device_name(), gpu.is_software());
                        }
                        Request::Note(note) => eprintln!("{note}"),
                        Request::Quit => event_loop.exit(),
                    }
                }
            }
            WindowEvent::ModifiersChanged(modifiers) => self.shift = modifiers.state().shift_key(),
            WindowEvent::MouseInput { state, button: MouseButton::Right, .. } => {
                self.controls.look_button(state == ElementState::Pressed);
            }
            WindowEvent::RedrawRequested => {
                let drawn = self.draw().and_then(|drawn| {
                    if drawn {
                        self.after_frame(event_loop)?;
                    }
                    Ok(drawn)
                });
                match drawn {
                    // Minimised: nothing to draw until the window is restored.
                    Ok(false) => event_loop.set_control_flow(ControlFlow::Wait),
                    Ok(true) => event_loop.set_control_flow(ControlFlow::Poll),
                    Err(error) => self.fail(event_loop, error),
                }
            }
            _ => {}
        }
    }

    fn device_event(&mut self, _event_loop: &ActiveEventLoop, _id: DeviceId, event: DeviceEvent) {
        if let DeviceEvent::MouseMotion { delta } = event {
            self.controls.mouse_motion(delta.0, delta.1);
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // A minimised window (no area) waits for its restore's Resized event instead of spinning.
        if let Some(state) =
            self.window.as_ref().filter(|s| s.window.inner_size().width * s.window.inner_size().height > 0)
        {
            state.window.request_redraw();
        }
    }
}

impl Drop for Demo {
    fn drop(&mut self) {
        let gpu = self.context.gpu().clone();
        // SAFETY: nothing else uses the device; waiting makes every object below idle.
        let _ = unsafe { gpu.device.device_wait_idle() };
        for slot in &self.slots {
            // SAFETY: the device is idle; each object is destroyed once.
            unsafe {
                gpu.device.destroy_fence(slot.done, None);
                gpu.device.destroy_semaphore(slot.acquired, None);
                gpu.device.destroy_command_pool(slot.pool, None);
            }
        }
        if let Some(mut state) = self.window.take() {
            if let Some(swapchain) = state.swapchain.as_mut() {
                swapchain.destroy(&gpu.device);
            }
            // SAFETY: the swapchain of the surface is gone; the window still exists.
            unsafe { state.surface_loader.destroy_surface(state.surface, None) };
        }
    }
}

impl FrameSlot {
    fn new(context: &Context) -> anyhow::Result<Self> {
        let gpu = context.gpu();
        let device = &gpu.device;
        let pool_info = vk::CommandPoolCreateInfo::default().queue_family_index(gpu.queue_family_index);
        // SAFETY: valid device and create infos; the objects are destroyed in Demo's Drop.
        unsafe {
            let pool = device.create_command_pool(&pool_info, None)?;
            let alloc = vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1);
            let cmd = device.allocate_command_buffers(&alloc)?[0];
            let done = device.create_fence(&vk::FenceCreateInfo::default(), None)?;
            let acquired = device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)?;
            Ok(Self {
                pool,
                cmd,
                done,
                acquired,
                targets: FrameTargets::new(gpu)?,
                passes: Vec::new(),
                submitted: false,
                screenshot: None,
            })
        }
    }
}

/// Blits the frame's display image into the swapchain image (converting RGBA to the
/// swapchain's byte order), copies it out for a screenshot if asked, and leaves it ready to
/// present.
fn record_present_copy(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    display: &voxgi::vk::Image,
    target: vk::Image,
    extent: vk::Extent2D,
    screenshot: Option<&Buffer>,
) {
    use vk::AccessFlags2 as A;
    use vk::ImageLayout as L;
    use vk::PipelineStageFlags2 as S;
    // The display image goes back to GENERAL afterwards, the layout voxgi's passes expect.
    barrier::image_layout(
        device,
        cmd,
        display.raw,
        1,
        (L::GENERAL, L::TRANSFER_SRC_OPTIMAL),
        (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE),
        (S::BLIT, A::TRANSFER_READ),
    );
    // The acquire semaphore is waited on at ALL_TRANSFER: the transition waits for it.
    barrier::image_layout(
        device,
        cmd,
        target,
        1,
        (L::UNDEFINED, L::TRANSFER_DST_OPTIMAL),
        (S::ALL_TRANSFER, A::NONE),
        (S::BLIT, A::TRANSFER_WRITE),
    );
    let layers = vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1);
    let corner = vk::Offset3D { x: extent.width as i32, y: extent.height as i32, z: 1 };
    let region = vk::ImageBlit::default()
        .src_subresource(layers)
        .src_offsets([vk::Offset3D::default(), corner])
        .dst_subresource(layers)
        .dst_offsets([vk::Offset3D::default(), corner]);
    // SAFETY: both images are in the layouts named, of the same size, and alive for the frame.
    unsafe {
        device.cmd_blit_image(
            cmd,
            display.raw,
            L::TRANSFER_SRC_OPTIMAL,
            target,
            L::TRANSFER_DST_OPTIMAL,
            &[region],
            vk::Filter::NEAREST,
        )
    };
    barrier::image_layout(
        device,
        cmd,
        display.raw,
        1,
        (L::TRANSFER_SRC_OPTIMAL, L::GENERAL),
        (S::BLIT, A::NONE),
        (S::ALL_COMMANDS, A::NONE),
    );
    let mut layout = L::TRANSFER_DST_OPTIMAL;
    if let Some(buffer) = screenshot {
        barrier::image_layout(
            device,
            cmd,
            target,
            1,
            (layout, L::TRANSFER_SRC_OPTIMAL),
            (S::BLIT, A::TRANSFER_WRITE),
            (S::COPY, A::TRANSFER_READ),
        );
        layout = L::TRANSFER_SRC_OPTIMAL;
        let copy = vk::BufferImageCopy::default().image_subresource(layers).image_extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        });
        // SAFETY: the buffer holds width x height texels of 4 bytes; the image is a transfer source.
        unsafe { device.cmd_copy_image_to_buffer(cmd, target, layout, buffer.raw, &[copy]) };
        barrier::memory(device, cmd, (S::COPY, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
    }
    // Presentation waits on the frame's semaphore, which orders it after everything here.
    barrier::image_layout(
        device,
        cmd,
        target,
        1,
        (layout, L::PRESENT_SRC_KHR),
        (S::ALL_TRANSFER, A::TRANSFER_WRITE),
        (S::NONE, A::NONE),
    );
}

/// Writes the copied swapchain image as an RGB PNG, in the same form as `voxgi render`'s.
fn save_screenshot(
    path: &std::path::Path,
    buffer: &Buffer,
    extent: vk::Extent2D,
    format: vk::Format,
) -> anyhow::Result<()> {
    let bytes: Vec<u8> = buffer.read()?;
    let bgra = format == vk::Format::B8G8R8A8_UNORM;
    let rgb: Vec<u8> =
        bytes.chunks_exact(4).flat_map(|p| if bgra { [p[2], p[1], p[0]] } else { [p[0], p[1], p[2]] }).collect();
    let picture = image::RgbImage::from_raw(extent.width, extent.height, rgb).context("screenshot size")?;
    picture.save(path).with_context(|| format!("writing {}", path.display()))
}
