//! The soak's scene: the Cornell box at 16³ with the lamp circling and the glowing ball moving
//! along its animation, rendered 16×16 a frame at a time, so every frame re-voxelizes the ball,
//! re-renders the light views and re-injects both structures.

use std::sync::Arc;

use glam::Vec3;
use voxgi::gi::{
    FrameTargets, GiRenderer, LightSource, Output, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene,
    VoxelSettings,
};
use voxgi::scene::{Animation, Camera, Light, Scene, cornell};
use voxgi::vk::{Gpu, Profiler, record_and_wait};

/// Frames a second of the animation and of the lamp's circle.
const FRAMES_PER_SECOND: f32 = 30.0;

pub struct MovingBall {
    gpu: Arc<Gpu>,
    moving: Scene,
    animation: Animation,
    lamp: Light,
    camera: Camera,
    voxel_scene: VoxelScene,
    lighting: SceneLighting,
    renderer: GiRenderer,
    pub frame: FrameTargets,
    profiler: Profiler,
    _builders: VoxelBuilders,
}

/// The Cornell box with its glowing ball as a dynamic object, built at `resolution`³: the
/// static structure, the ball's scene and animation, the lamp and a camera framing the box.
pub struct BallScene {
    pub voxel_scene: VoxelScene,
    pub moving: Scene,
    pub animation: Animation,
    pub lamp: Light,
    pub camera: Camera,
    pub builders: VoxelBuilders,
}

pub fn ball_scene(gpu: &Arc<Gpu>, resolution: u32) -> BallScene {
    let scene = cornell::cornell_box_with_ball();
    let animation = scene.animations[0].clone();
    let (fixed, moving) = scene.split_dynamic(&[], Some(&animation)).expect("split");
    let mut bounds = fixed.bounds();
    bounds.include(&moving.swept_bounds(Some(&animation), 64));
    let width = moving.placed_width(Some(&animation), 64);
    let builders = VoxelBuilders::new(gpu).expect("builders");
    let voxels = VoxelSettings { resolution, ..Default::default() };
    let voxel_scene =
        VoxelScene::build_with_dynamic(gpu, &builders, &fixed, &moving, &bounds, width, &voxels).expect("build");
    let lamp = scene.lights[0].clone();
    let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 1.0);
    BallScene { voxel_scene, moving, animation, lamp, camera, builders }
}

impl MovingBall {
    pub fn new(gpu: &Arc<Gpu>) -> Self {
        let BallScene { voxel_scene, moving, animation, lamp, camera, builders } = ball_scene(gpu, 16);
        Self {
            gpu: gpu.clone(),
            lamp,
            camera,
            moving,
            animation,
            voxel_scene,
            lighting: SceneLighting::default(),
            renderer: GiRenderer::new(gpu).expect("renderer"),
            frame: FrameTargets::new(gpu).expect("targets"),
            profiler: Profiler::new(gpu).expect("profiler"),
            _builders: builders,
        }
    }

    /// Moves the lamp and the ball to frame `index` and renders it, waiting for the GPU.
    pub fn render(&mut self, index: u32) {
        let t = index as f32 / FRAMES_PER_SECOND;
        let lamp = &self.lamp;
        let lights =
            vec![Light { position: lamp.position + Vec3::new(0.4 * t.cos(), 0.0, 0.4 * t.sin()), ..lamp.clone() }];
        let settings = RenderSettings {
            width: 16,
            height: 16,
            output: Output::Final,
            shadow_map_size: 16,
            lights: LightSource::Custom(lights),
            ..Default::default()
        };
        let pose = self.moving.pose(Some(&self.animation), t);
        self.voxel_scene.dynamic.as_mut().expect("the ball").place(&pose).expect("place");
        let (renderer, camera) = (&self.renderer, &self.camera);
        let (voxel_scene, lighting, frame) = (&self.voxel_scene, &mut self.lighting, &mut self.frame);
        record_and_wait(&self.gpu, &mut self.profiler, |list| {
            renderer.record_frame(list, voxel_scene, lighting, frame, camera, &settings)
        })
        .unwrap_or_else(|e| panic!("frame {index}: {e}"));
    }
}
