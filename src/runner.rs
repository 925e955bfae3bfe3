//! Whole jobs for the standalone tools (CLI, benchmarks, tests): a dense voxelization, a voxel
//! scene with its octree and brick pool, or a rendered GI frame. Each uploads the scene, runs
//! once untimed (the first use of a pipeline includes the driver's own shader compile; for the
//! octree these are the capacity-finding builds), then times repeated runs and reads the
//! results back.

use std::sync::Arc;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::gi::{
    Averaging, FrameTargets, GiRenderer, RenderSettings, SceneLighting, StructureKind, VoxelBuilders, VoxelScene,
    VoxelSettings, VoxelStructure,
};
use crate::grid::Grid;
use crate::passes::bricks::{BrickBuilder, BrickPool};
use crate::passes::inject::InjectStats;
use crate::passes::octree::{Octree, OctreeData};
use crate::passes::triangle_split::SplitCounts;
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, VoxelPath, VoxelizeStats, Voxelizer};
use crate::scene::{Camera, GpuScene, Scene};
use crate::vk::{
    Gpu, PassRecord, PassTiming, Profiler, host_timings, record_and_time, record_and_wait, record_host_timed,
};
use crate::voxels::VoxelData;

pub use crate::gi::OctreeCapacities;

/// A timed dense voxelization and its result.
pub struct VoxelizeReport {
    /// Median time of each pass over the timed runs: GPU timestamps, or on a software device
    /// (whose timestamps miss compute work) host wall clock with each pass submitted alone.
    pub timings: Vec<PassTiming>,
    /// Timed runs after the warm-up.
    pub runs: u32,
    /// Host wall-clock seconds for the scene upload (buffers, textures and mip chains).
    pub upload_seconds: f64,
    /// GPU memory of the voxel grid (images and sums).
    pub grid_bytes: u64,
    /// GPU memory of the scene's textures.
    pub scene_texture_bytes: u64,
    /// Through the hybrid path: how its split sent the triangles, and the split's memory.
    pub split: Option<(SplitCounts, u64)>,
    /// The voxel grid read back.
    pub voxels: VoxelData,
}

/// What [`run_voxelization`] runs.
#[derive(Clone, Copy, Debug)]
pub struct VoxelizationRun {
    /// The grid voxelized into.
    pub grid: Grid,
    /// Conservative or thin coverage.
    pub mode: VoxelMode,
    /// The attributes averaged besides occupancy.
    pub attributes: Attributes,
    /// How triangles reach the voxels.
    pub path: VoxelPath,
    /// Timed runs after the untimed one.
    pub runs: u32,
}

impl VoxelizationRun {
    /// One timed conservative voxelization of every attribute into `grid` on the
    /// geometry-shader path (the reference).
    pub fn new(grid: Grid) -> Self {
        Self {
            grid,
            mode: VoxelMode::Conservative,
            attributes: Attributes::ALL,
            path: VoxelPath::GeometryShader,
            runs: 1,
        }
    }
}

/// Uploads `scene`, voxelizes it as `run` says once untimed and `run.runs` times timed, and reads
/// the result back.
pub fn run_voxelization(gpu: &Arc<Gpu>, scene: &Scene, run: &VoxelizationRun) -> Result<VoxelizeReport> {
    let VoxelizationRun { grid, mode, attributes, path, runs } = *run;
    let started = Instant::now();
    let gpu_scene = GpuScene::upload(gpu, scene)?;
    let upload_seconds = started.elapsed().as_secs_f64();
    let voxelizer = Voxelizer::new(gpu)?;
    let target = VoxelGrid::new(gpu, &voxelizer, &gpu_scene, grid, mode, attributes)?;
    let mut profiler = Profiler::new(gpu)?;
    let mut samples: Vec<Vec<PassTiming>> = Vec::new();
    for run in 0..=runs.max(1) {
        let timings =
            record_and_time(gpu, &mut profiler, |list| voxelizer.record_path(list, &gpu_scene, &target, path))?;
        if run > 0 {
            samples.push(timings);
        }
    }
    let timings = median_timings(&samples);
    Ok(VoxelizeReport {
        timings,
        runs: samples.len() as u32,
        upload_seconds,
        grid_bytes: target.bytes(),
        scene_texture_bytes: gpu_scene.texture_bytes(),
        split: target.read_split_counts()?.map(|counts| (counts, target.split_bytes())),
        voxels: target.read_back()?,
    })
}

/// Per-pass medians of runs that recorded the same passes in the same order.
pub fn median_timings(samples: &[Vec<PassTiming>]) -> Vec<PassTiming> {
    let Some(first) = samples.first() else { return Vec::new() };
    first
        .iter()
        .enumerate()
        .map(|(i, pass)| {
            let mut values: Vec<f64> = samples.iter().filter_map(|s| s.get(i)).map(|t| t.milliseconds).collect();
            values.sort_by(f64::total_cmp);
            let mid = values.len() / 2;
            let median = if values.len() % 2 == 0 { (values[mid - 1] + values[mid]) / 2.0 } else { values[mid] };
            PassTiming { name: pass.name.clone(), milliseconds: median }
        })
        .collect()
}

/// A timed octree build and its result.
pub struct OctreeReport {
    /// Median time of each pass (voxelization and every octree pass) over the timed runs: GPU
    /// timestamps, or on a software device host wall clock with each pass submitted alone.
    pub timings: Vec<PassTiming>,
    /// Host wall-clock milliseconds of one brick pool fill (submission and wait included).
    pub brick_fill_wall_ms: f64,
    /// Timed runs after the warm-up.
    pub runs: u32,
    /// Voxel fragments the voxelizer produced.
    pub fragment_count: u32,
    /// The capacities the final build ran with.
    pub fragment_capacity: u32,
    /// See `fragment_capacity`.
    pub tile_capacity: u32,
    /// See `fragment_capacity`.
    pub leaf_capacity: u32,
    /// Builds repeated because a capacity was too small.
    pub regrowths: u32,
    /// Node pool plus node values on the GPU.
    pub octree_bytes: u64,
    /// Fragment list, leaf accumulator and build state.
    pub scratch_bytes: u64,
    /// The octree read back.
    pub octree: OctreeData,
    /// The voxelizer's counters of rare events.
    pub stats: VoxelizeStats,
    /// The build pipelines (kept for further GPU work on the result).
    pub builders: VoxelBuilders,
    /// The octree, its bricks and the scene on the GPU, for ray casting and sampling.
    pub voxel_scene: VoxelScene,
}

impl OctreeReport {
    /// The octree on the GPU.
    pub fn gpu_octree(&self) -> &Octree {
        match &self.voxel_scene.structure {
            VoxelStructure::Octree { octree, .. } => octree,
            VoxelStructure::Dense { .. } => unreachable!("run_octree builds an octree"),
        }
    }

    /// Its brick pool.
    pub fn bricks(&self) -> &BrickPool {
        match &self.voxel_scene.structure {
            VoxelStructure::Octree { bricks, .. } => bricks,
            VoxelStructure::Dense { .. } => unreachable!("run_octree builds an octree"),
        }
    }

    /// The brick fill pipeline.
    pub fn brick_builder(&self) -> &BrickBuilder {
        &self.builders.bricks
    }
}

/// What [`run_octree`] runs.
#[derive(Clone, Copy, Debug)]
pub struct OctreeRun {
    /// The grid voxelized into (a power-of-two resolution).
    pub grid: Grid,
    /// Conservative or thin coverage.
    pub mode: VoxelMode,
    /// Starting capacities of the build (grown on the GPU's count when too small).
    pub capacities: OctreeCapacities,
    /// How triangles reach the voxels.
    pub path: VoxelPath,
    /// Complete rebuilds timed after the first build.
    pub runs: u32,
}

impl OctreeRun {
    /// One timed conservative build into `grid` from the estimated capacities, voxelized on the
    /// geometry-shader path (the reference).
    pub fn new(grid: Grid) -> Self {
        Self {
            grid,
            mode: VoxelMode::Conservative,
            capacities: OctreeCapacities::default(),
            path: VoxelPath::GeometryShader,
            runs: 1,
        }
    }
}

/// Voxelizes `scene` into a fragment list and builds its octree with every brick image (see
/// [`VoxelScene::build`] for the capacity policy) as `run` says, then times `run.runs` complete
/// rebuilds.
pub fn run_octree(gpu: &Arc<Gpu>, scene: &Scene, run: &OctreeRun) -> Result<OctreeReport> {
    let OctreeRun { grid, mode, capacities, path, runs } = *run;
    let builders = VoxelBuilders::new(gpu)?;
    let settings = VoxelSettings {
        resolution: grid.resolution,
        structure: StructureKind::Octree,
        mode,
        normals: true,
        averaging: Averaging::ExactSums,
        capacities,
        dynamic_resolution: None,
        voxelizer: path,
        attribute_bricks: true,
        // The runs below record the build again and read the node values back.
        keep_build_scratch: true,
        leaf_surfaces: false,
    };
    let voxel_scene = VoxelScene::build_in(gpu, &builders, scene, grid, &settings)?;
    let mut profiler = Profiler::new(gpu)?;
    let mut samples = Vec::new();
    for _ in 0..runs.max(1) {
        samples.push(record_and_time(gpu, &mut profiler, |list| voxel_scene.record_build(list, &builders))?);
    }
    let VoxelStructure::Octree { voxels, octree, bricks } = &voxel_scene.structure else {
        return Err(Error::InvalidArgument("the octree settings built another structure".into()));
    };
    // lavapipe's timestamps miss the brick pass (its compute finishes after the closing
    // timestamp), so the fill is also timed on the host, alone in a submission.
    let started = Instant::now();
    record_and_wait(gpu, &mut profiler, |list| builders.bricks.record(list, octree, bricks))?;
    let brick_fill_wall_ms = started.elapsed().as_secs_f64() * 1e3;
    let stats = &voxel_scene.stats;
    Ok(OctreeReport {
        timings: median_timings(&samples),
        brick_fill_wall_ms,
        runs: samples.len() as u32,
        fragment_count: stats.fragment_count,
        fragment_capacity: stats.fragment_capacity,
        tile_capacity: stats.tile_capacity,
        leaf_capacity: stats.leaf_capacity,
        regrowths: stats.regrowths,
        octree_bytes: octree.bytes(),
        scratch_bytes: octree.scratch_bytes() + voxels.fragment_buffer().map_or(0, |fragments| fragments.size),
        octree: octree.download()?,
        stats: voxels.read_stats()?,
        builders,
        voxel_scene,
    })
}

/// A rendered GI frame with what it cost.
pub struct RenderReport {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Host wall-clock seconds of the static build (upload, voxelization, structure).
    pub build_seconds: f64,
    /// GPU time of each pass of the static build.
    pub build_timings: Vec<PassTiming>,
    /// Median GPU time of each pass over the timed frames (every pass recorded, the lights
    /// refreshed in each), by timestamps.
    pub timings: Vec<PassTiming>,
    /// Median host wall-clock time of each pass over the same frames, each pass submitted alone:
    /// the measure that counts on drivers whose timestamps miss work (lavapipe).
    pub host_timings: Vec<PassTiming>,
    /// Every timed frame's GPU and host times, for spreads (min, max) beside the medians.
    pub timing_samples: Vec<Vec<PassTiming>>,
    /// See `timing_samples`.
    pub host_timing_samples: Vec<Vec<PassTiming>>,
    /// Timed runs after the warm-up.
    pub runs: u32,
    /// The passes of a frame, recorded or skipped with the reason.
    pub passes: Vec<PassRecord>,
    /// The passes of a second frame with the same camera and lights.
    pub steady_passes: Vec<PassRecord>,
    /// The linear output, RGBA per pixel (NaN where no geometry).
    pub linear: Vec<[f32; 4]>,
    /// The display image, RGBA8 per pixel.
    pub display: Vec<[u8; 4]>,
    /// The exposure the frame measured, with auto exposure.
    pub exposure: Option<crate::passes::exposure::ExposureReading>,
    /// GPU memory of the voxel structure.
    pub structure_bytes: u64,
    /// GPU memory of the light maps and radiance.
    pub lighting_bytes: u64,
    /// GPU memory of the frame targets.
    pub frame_bytes: u64,
    /// Injection's counts of skipped texels (when the frame injected).
    pub inject: Option<InjectStats>,
    /// The build pipelines (kept for further GPU work on the result).
    pub builders: VoxelBuilders,
    /// The frame's pipelines (kept for more frames).
    pub renderer: GiRenderer,
    /// The built scene (kept for more frames).
    pub voxel_scene: VoxelScene,
    /// Its light maps and radiance (kept for more frames).
    pub lighting: SceneLighting,
    /// The frame targets (kept for more frames).
    pub frame: FrameTargets,
}

impl RenderReport {
    /// Renders one more frame of the same voxel scene with other frame settings (another output,
    /// say) and reads its linear output back.
    pub fn render_again(
        &mut self,
        gpu: &Arc<Gpu>,
        camera: &Camera,
        settings: &RenderSettings,
    ) -> Result<Vec<[f32; 4]>> {
        self.renderer.check(camera, settings)?;
        let mut profiler = Profiler::new(gpu)?;
        let (renderer, voxel_scene, frame) = (&self.renderer, &self.voxel_scene, &mut self.frame);
        let lighting = &mut self.lighting;
        record_and_wait(gpu, &mut profiler, |list| {
            renderer.record_frame(list, voxel_scene, lighting, frame, camera, settings)
        })?;
        frame.read_linear()
    }

    /// Host wall-clock milliseconds of each pass of the static build, each submitted alone, over
    /// `runs` rebuilds (for drivers whose timestamps miss compute work).
    pub fn time_build_passes(&mut self, gpu: &Arc<Gpu>, runs: u32) -> Result<Vec<Vec<PassTiming>>> {
        time_build_on_host(gpu, &self.builders, &mut self.voxel_scene, runs)
    }
}

/// Host wall-clock milliseconds of each pass of `voxel_scene`'s static build, each submitted
/// alone, over `runs` rebuilds (its build scratch is allocated again if it was given back).
pub fn time_build_on_host(
    gpu: &Arc<Gpu>,
    builders: &VoxelBuilders,
    voxel_scene: &mut VoxelScene,
    runs: u32,
) -> Result<Vec<Vec<PassTiming>>> {
    voxel_scene.restore_build_scratch()?;
    let mut profiler = Profiler::new(gpu)?;
    let mut samples = Vec::new();
    for _ in 0..runs {
        let ((), records) = record_host_timed(gpu, &mut profiler, |list| voxel_scene.record_build(list, builders))?;
        samples.push(host_timings(&records));
    }
    Ok(samples)
}

/// Builds the voxel scene, renders one untimed frame, then `runs` frames with the lights
/// refreshed (so every pass of a moving-light frame is timed; none for 0) and one steady frame,
/// and reads the output back.
pub fn run_render(
    gpu: &Arc<Gpu>,
    scene: &Scene,
    voxel_settings: &VoxelSettings,
    camera: &Camera,
    settings: &RenderSettings,
    runs: u32,
) -> Result<RenderReport> {
    let renderer = GiRenderer::new(gpu)?;
    renderer.check(camera, settings)?;
    let started = Instant::now();
    let builders = VoxelBuilders::new(gpu)?;
    let voxel_scene = VoxelScene::build(gpu, &builders, scene, voxel_settings)?;
    let build_seconds = started.elapsed().as_secs_f64();
    let mut lighting = SceneLighting::default();
    let mut frame = FrameTargets::new(gpu)?;
    let mut profiler = Profiler::new(gpu)?;
    let render = |lighting: &mut SceneLighting, frame: &mut FrameTargets, profiler: &mut Profiler| {
        record_and_wait(gpu, profiler, |list| {
            renderer.record_frame(list, &voxel_scene, lighting, frame, camera, settings)
        })
        .map(|((), passes)| passes)
    };
    let passes = render(&mut lighting, &mut frame, &mut profiler)?;
    let mut samples = Vec::new();
    let mut host_samples = Vec::new();
    for _ in 0..runs {
        lighting.invalidate();
        let ((), records) = record_host_timed(gpu, &mut profiler, |list| {
            renderer.record_frame(list, &voxel_scene, &mut lighting, &mut frame, camera, settings)
        })?;
        samples.push(profiler.read()?);
        host_samples.push(host_timings(&records));
    }
    let steady_passes = render(&mut lighting, &mut frame, &mut profiler)?;
    Ok(RenderReport {
        width: settings.width,
        height: settings.height,
        build_seconds,
        build_timings: voxel_scene.stats.timings.clone(),
        timings: median_timings(&samples),
        host_timings: median_timings(&host_samples),
        runs: samples.len() as u32,
        timing_samples: samples,
        host_timing_samples: host_samples,
        passes,
        steady_passes,
        linear: frame.read_linear()?,
        display: frame.read_display()?,
        exposure: frame.exposure_reading()?,
        structure_bytes: voxel_scene.bytes(),
        lighting_bytes: lighting.bytes(),
        frame_bytes: frame.bytes(),
        inject: lighting.inject_stats()?,
        builders,
        renderer,
        voxel_scene,
        lighting,
        frame,
    })
}
