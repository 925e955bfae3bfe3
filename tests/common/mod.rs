//! Helpers shared by the GPU tests: a validated context, one-call voxelization, and comparison
//! against the CPU reference.
#![allow(dead_code)]

pub mod gi;
pub mod gltf_docs;
pub mod moving_ball;

use glam::{DVec3, Vec3};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, VoxelPath, Voxelizer};
use voxgi::reference::{self, ReferenceVoxels, TIE_EPSILON};
use voxgi::scene::{GpuScene, Scene};
use voxgi::vk::{Context, ContextOptions, PassTiming, Profiler};
use voxgi::voxels::VoxelData;

/// A context with the validation layer; panics with the reason when Vulkan is unusable.
pub fn context() -> Context {
    // SAFETY-free: environment setup for the Vulkan loader, which wants a runtime dir.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // SAFETY: tests set this before any thread reads the environment through Vulkan.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
    Context::new(&ContextOptions { validation: true, ..Default::default() })
        .expect("Vulkan with the Khronos validation layer")
}

pub fn assert_no_validation_errors(ctx: &Context) {
    assert_eq!(ctx.validation().errors(), 0, "the validation layer reported errors (see stderr)");
}

/// Voxelizes `scene` into `grid` through `path` and reads the result back.
pub fn voxelize_on(
    ctx: &Context,
    scene: &Scene,
    grid: Grid,
    mode: VoxelMode,
    attributes: Attributes,
    path: VoxelPath,
) -> (VoxelData, Vec<PassTiming>) {
    let gpu = ctx.gpu();
    let gpu_scene = GpuScene::upload(gpu, scene).expect("scene upload");
    let voxelizer = Voxelizer::new(gpu).expect("voxelizer");
    let target = VoxelGrid::new(gpu, &voxelizer, &gpu_scene, grid, mode, attributes).expect("voxel grid");
    let mut profiler = Profiler::new(gpu).expect("profiler");
    voxgi::vk::record_and_wait(gpu, &mut profiler, |list| voxelizer.record_path(list, &gpu_scene, &target, path))
        .expect("voxelization");
    let timings = profiler.read().expect("timings");
    (target.read_back().expect("readback"), timings)
}

/// Voxelizes `scene` into `grid` on the geometry-shader path, which every test then checks, and
/// on the compute and the hybrid paths (split at 1 column, so that most triangles of a small
/// test scene go each way), which must write exactly the same occupancy, counts, sums and event
/// counters (only the geometry shader's bounding-box fallbacks are its own).
pub fn voxelize(
    ctx: &Context,
    scene: &Scene,
    grid: Grid,
    mode: VoxelMode,
    attributes: Attributes,
) -> (VoxelData, Vec<PassTiming>) {
    let (rasterised, timings) = voxelize_on(ctx, scene, grid, mode, attributes, VoxelPath::GeometryShader);
    // Every path: compute alone; a split that shares every triangle it computes (at most a
    // column wide) and rasterises the rest; the default split, with all three kinds.
    for path in [VoxelPath::Compute, VoxelPath::Hybrid { split_side: 1, shared_side: 0 }, VoxelPath::default()] {
        let (other, _) = voxelize_on(ctx, scene, grid, mode, attributes, path);
        assert_same_voxels(&rasterised, &other, &format!("{} through {path:?}", scene.name));
    }
    (rasterised, timings)
}

/// Two paths' results are equal, word for word.
pub fn assert_same_voxels(rasterised: &VoxelData, computed: &VoxelData, name: &str) {
    let differing = |a: &[u32], b: &[u32]| a.iter().zip(b).filter(|(a, b)| a != b).count();
    assert_eq!(rasterised.occupancy.len(), computed.occupancy.len());
    let occupancy = differing(&rasterised.occupancy, &computed.occupancy);
    assert_eq!(occupancy, 0, "{name}: {occupancy} occupancy words differ from the geometry-shader path");
    if let (Some(a), Some(b)) = (&rasterised.count, &computed.count) {
        assert_eq!(differing(a, b), 0, "{name}: fragment counts differ from the geometry-shader path");
    }
    for (i, (a, b)) in rasterised.sums.iter().zip(&computed.sums).enumerate() {
        if let (Some(a), Some(b)) = (a, b) {
            assert_eq!(differing(a, b), 0, "{name}: attribute sum {i} differs from the geometry-shader path");
        }
    }
    let events = |s: &voxgi::passes::voxelize::VoxelizeStats| {
        (s.zero_area_triangles, s.column_overflows, s.cas_exhausted, s.count_saturated, s.fragment_count)
    };
    assert_eq!(
        events(&rasterised.stats),
        events(&computed.stats),
        "{name}: event counters differ from the geometry-shader path"
    );
}

/// Result of comparing a GPU voxelization with the reference.
#[derive(Debug)]
pub struct Comparison {
    pub reference: u64,
    pub gpu: u64,
    pub true_positive: u64,
    /// Disagreements that are not ties.
    pub real_mismatches: Vec<([u32; 3], f64)>,
    pub tie_mismatches: u64,
}

impl Comparison {
    pub fn recall(&self) -> f64 {
        self.true_positive as f64 / self.reference.max(1) as f64
    }
    pub fn precision(&self) -> f64 {
        self.true_positive as f64 / self.gpu.max(1) as f64
    }
}

pub fn compare(gpu: &VoxelData, reference: &ReferenceVoxels, triangles: &[[DVec3; 3]], mode: VoxelMode) -> Comparison {
    let n = gpu.resolution();
    let mut comparison =
        Comparison { reference: 0, gpu: 0, true_positive: 0, real_mismatches: Vec::new(), tie_mismatches: 0 };
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let (g, r) = (gpu.is_occupied(x, y, z), reference.contains(x, y, z));
                comparison.gpu += u64::from(g);
                comparison.reference += u64::from(r);
                comparison.true_positive += u64::from(g && r);
                if g != r {
                    let margin = reference::voxel_margin(triangles, [x, y, z], mode);
                    if margin.abs() <= TIE_EPSILON {
                        comparison.tie_mismatches += 1;
                    } else {
                        comparison.real_mismatches.push(([x, y, z], margin));
                    }
                }
            }
        }
    }
    comparison
}

/// Voxelizes on the GPU and asserts equality with the reference up to ties.
pub fn assert_matches_reference(ctx: &Context, scene: &Scene, grid: Grid, mode: VoxelMode) -> Comparison {
    let (data, _) = voxelize(ctx, scene, grid, mode, Attributes::NONE);
    let triangles = grid.grid_triangles(scene);
    let reference = reference::voxelize(&triangles, grid.resolution, mode);
    let comparison = compare(&data, &reference, &triangles, mode);
    println!(
        "{}: {:?} n={} reference {} gpu {} recall {:.6} precision {:.6} ties {} real mismatches {}",
        scene.name,
        mode,
        grid.resolution,
        comparison.reference,
        comparison.gpu,
        comparison.recall(),
        comparison.precision(),
        comparison.tie_mismatches,
        comparison.real_mismatches.len()
    );
    assert!(
        comparison.real_mismatches.is_empty(),
        "{} voxels disagree beyond ties, e.g. {:?}",
        comparison.real_mismatches.len(),
        &comparison.real_mismatches[..comparison.real_mismatches.len().min(8)]
    );
    assert_no_validation_errors(ctx);
    comparison
}

/// A deterministic xorshift generator, so every run tests the same triangles.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn in_range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    pub fn point(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.in_range(lo, hi), self.in_range(lo, hi), self.in_range(lo, hi))
    }
}

/// A grid with its origin at the world origin and unit voxels: grid units equal world units, so
/// the GPU's transform is exact.
pub fn unit_grid(resolution: u32) -> Grid {
    Grid::new(DVec3::ZERO, 1.0, resolution).expect("valid grid")
}

/// `../shared/assets/<name>` (or `$VOXGI_ASSETS/<name>`), or `None` with a printed reason.
pub fn shared_assets(name: &str) -> Option<std::path::PathBuf> {
    let root = std::env::var_os("VOXGI_ASSETS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/assets"));
    let dir = root.join(name);
    if dir.is_dir() {
        Some(dir)
    } else {
        println!("skipped: {} not found (set VOXGI_ASSETS to the shared assets folder)", dir.display());
        None
    }
}
