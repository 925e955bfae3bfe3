//! Rendering GI frames in tests, and the pinhole camera's conventions computed independently of
//! the renderer: which pixel sees a world point, and the ray through a pixel's centre.

use glam::Vec3;
use voxgi::gi::{FrameTargets, GiRenderer, RenderSettings, SceneLighting, VoxelScene, VoxelSettings};
use voxgi::runner::{RenderReport, run_render};
use voxgi::scene::{Camera, Scene};
use voxgi::vk::{Context, PassRecord, Profiler, record_and_wait};

pub struct Frame {
    pub report: RenderReport,
    pub camera: Camera,
    pub settings: RenderSettings,
}

/// Builds `scene`, renders one frame (and a steady one) and reads it back; asserts that the
/// validation layer stayed quiet.
pub fn render(
    ctx: &Context,
    scene: &Scene,
    voxels: &VoxelSettings,
    camera: &Camera,
    settings: &RenderSettings,
) -> Frame {
    let report = run_render(ctx.gpu(), scene, voxels, camera, settings, 0).expect("GI frame");
    super::assert_no_validation_errors(ctx);
    Frame { report, camera: camera.clone(), settings: settings.clone() }
}

impl Frame {
    pub fn width(&self) -> usize {
        self.settings.width as usize
    }

    pub fn height(&self) -> usize {
        self.settings.height as usize
    }

    /// The linear output at pixel (column x, row y), row 0 at the top.
    pub fn at(&self, x: usize, y: usize) -> [f32; 4] {
        self.report.linear[y * self.width() + x]
    }

    /// The pixel whose area contains the projection of `world`.
    pub fn pixel_of(&self, world: Vec3) -> (usize, usize) {
        pixel_of(&self.camera, (self.width(), self.height()), world)
    }

    /// The output at the pixel that sees `world`, after checking with a CPU ray cast through
    /// `scene`'s triangles that the pixel's centre ray does hit the scene there (within
    /// `tolerance`), so that a test looks at the surface it means.
    pub fn seen_at(&self, scene: &Scene, world: Vec3, tolerance: f32) -> [f32; 4] {
        let (x, y) = self.pixel_of(world);
        let direction = self.ray(x, y);
        let hit = nearest_hit(scene, self.camera.position, direction)
            .unwrap_or_else(|| panic!("pixel ({x}, {y}) sees nothing, not {world}"));
        let point = self.camera.position + direction * hit;
        assert!(point.distance(world) <= tolerance, "pixel ({x}, {y}) sees {point}, not {world}");
        self.at(x, y)
    }

    /// The unit ray through the centre of pixel (x, y): column x + 0.5, row y + 0.5.
    pub fn ray(&self, x: usize, y: usize) -> Vec3 {
        pixel_ray(&self.camera, (self.width(), self.height()), (x, y))
    }

    /// The names of the passes the frame recorded.
    pub fn recorded(&self) -> Vec<&str> {
        recorded(&self.report.passes)
    }

    /// The reason the frame gives for skipping the pass named `name`.
    pub fn skip_reason(&self, name: &str) -> Option<String> {
        self.report.passes.iter().find(|p| p.name == name).and_then(|p| p.skipped.clone())
    }
}

/// The pixel of a `size` image of `camera` whose area contains the projection of `world`
/// (row 0 at the top).
pub fn pixel_of(camera: &Camera, (width, height): (usize, usize), world: Vec3) -> (usize, usize) {
    let c = camera;
    let right = c.forward.cross(c.up).normalize();
    let d = world - c.position;
    let depth = d.dot(c.forward);
    assert!(depth > 0.0, "{world} is behind the camera");
    let tan = (0.5 * c.fov_y).tan();
    let aspect = width as f32 / height as f32;
    let u = d.dot(right) / (depth * tan * aspect); // -1 left .. 1 right
    let v = d.dot(c.up) / (depth * tan); // -1 bottom .. 1 top
    let x = ((u + 1.0) * 0.5 * width as f32).floor();
    let y = ((1.0 - v) * 0.5 * height as f32).floor();
    assert!(x >= 0.0 && y >= 0.0 && (x as usize) < width && (y as usize) < height, "{world} is off screen");
    (x as usize, y as usize)
}

/// The unit ray of `camera` through the centre of pixel (x, y) of a `size` image: column
/// x + 0.5, row y + 0.5.
pub fn pixel_ray(camera: &Camera, (width, height): (usize, usize), (x, y): (usize, usize)) -> Vec3 {
    let right = camera.forward.cross(camera.up).normalize();
    let tan = (0.5 * camera.fov_y).tan();
    let aspect = width as f32 / height as f32;
    let u = ((x as f32 + 0.5) / width as f32 * 2.0 - 1.0) * tan * aspect;
    let v = (1.0 - (y as f32 + 0.5) / height as f32 * 2.0) * tan;
    (camera.forward + right * u + camera.up * v).normalize()
}

/// Records one frame of `renderer` into `targets` (with the scene's state kept between calls),
/// waits for it and reads it back: its passes and its linear output.
pub fn record_frame(
    ctx: &Context,
    renderer: &GiRenderer,
    (voxel_scene, lighting, targets): (&VoxelScene, &mut SceneLighting, &mut FrameTargets),
    camera: &Camera,
    settings: &RenderSettings,
) -> (Vec<PassRecord>, Vec<[f32; 4]>) {
    let mut profiler = Profiler::new(ctx.gpu()).expect("profiler");
    let (_, passes) = record_and_wait(ctx.gpu(), &mut profiler, |list| {
        renderer.record_frame(list, voxel_scene, lighting, targets, camera, settings)
    })
    .expect("frame");
    (passes, targets.read_linear().expect("linear output"))
}

/// The names of the passes of `passes` that were recorded, in order.
pub fn recorded(passes: &[PassRecord]) -> Vec<&str> {
    passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.as_str()).collect()
}

/// The distance to the nearest triangle of `scene` along the unit ray (Möller–Trumbore).
pub fn nearest_hit(scene: &Scene, origin: Vec3, direction: Vec3) -> Option<f32> {
    nearest_hit_of(&scene.world_triangles(), origin, direction)
}

/// The distance to the nearest of `triangles` (world space) along the unit ray.
pub fn nearest_hit_of(triangles: &[[Vec3; 3]], origin: Vec3, direction: Vec3) -> Option<f32> {
    triangles
        .iter()
        .filter_map(|[a, b, c]| {
            let (e1, e2) = (*b - *a, *c - *a);
            let p = direction.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-12 {
                return None;
            }
            let s = origin - *a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = direction.dot(q) / det;
            let t = e2.dot(q) / det;
            (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
        })
        .min_by(f32::total_cmp)
}

/// Every value the frame computed, read back: the linear output is NaN exactly where the
/// G-buffer saw no geometry and finite elsewhere; the G-buffer, the lit images, the light maps
/// and the radiance storage (leaves, interior nodes, bricks or lattice) hold no NaN or Inf.
pub fn assert_finite_buffers(frame: &Frame) {
    use voxgi::passes::radiance::RadianceStorage;
    let report = &frame.report;
    let targets = &report.frame;
    let gbuffer = targets.gbuffer.as_ref().expect("a G-buffer");
    // Only texels a pass wrote have defined contents: `written(x, y, z)` says which.
    let halves_where = |image: &voxgi::vk::Image, what: &str, written: &dyn Fn(u32, u32, u32) -> bool| {
        let texels: Vec<[u16; 4]> = image.download().expect(what);
        let e = image.extent;
        let mut bad = 0;
        for (i, texel) in texels.iter().enumerate() {
            let i = i as u32;
            let (x, y, z) = (i % e.width, (i / e.width) % e.height, i / (e.width * e.height));
            if written(x, y, z) {
                bad += texel.iter().filter(|&&h| !half::f16::from_bits(h).is_finite()).count();
            }
        }
        assert_eq!(bad, 0, "{what}: {bad} values are NaN or Inf");
    };
    let halves = |image: &voxgi::vk::Image, what: &str| halves_where(image, what, &|_, _, _| true);
    halves(&gbuffer.normal, "g-buffer normal");
    if let Some(emission) = &gbuffer.emission {
        halves(emission, "g-buffer emission");
    }
    for (image, what) in [(&targets.direct, "direct"), (&targets.diffuse, "diffuse"), (&targets.specular, "specular")] {
        if let Some(image) = image {
            let texels: Vec<[f32; 4]> = image.download().expect(what);
            assert!(texels.iter().flatten().all(|v| v.is_finite()), "{what} holds NaN or Inf");
        }
    }
    let depth: Vec<f32> = gbuffer.depth.download().expect("depth");
    for (i, (value, depth)) in report.linear.iter().zip(&depth).enumerate() {
        let geometry = *depth > 0.0;
        let channels = frame.settings.output.channels();
        for (c, v) in value.iter().take(channels).enumerate() {
            assert!(
                if geometry { v.is_finite() } else { v.is_nan() },
                "output pixel {i} channel {c}: {v} (depth {depth})"
            );
        }
    }
    assert!(depth.iter().all(|d| d.is_finite() && (0.0..=1.0).contains(d)), "depth out of [0, 1]");
    let scene = &report.voxel_scene;
    if let Some(lighting) = report.lighting.maps() {
        let depth: Vec<f32> = lighting.maps.depth.download().expect("light depth");
        assert!(depth.iter().all(|d| d.is_finite()), "light-view depth holds NaN or Inf");
        if let Some(normal) = &lighting.maps.normal {
            halves(normal, "light-view normal");
        }
    }
    match report.lighting.radiance() {
        Some(RadianceStorage::Octree(radiance)) => {
            for (buffer, what) in
                [(&radiance.leaf_radiance, "leaf radiance"), (&radiance.interior_radiance, "interior radiance")]
            {
                let values: Vec<[f32; 4]> = buffer.download().expect(what);
                assert!(values.iter().flatten().all(|v| v.is_finite()), "{what} holds NaN or Inf");
            }
            let voxgi::gi::VoxelStructure::Octree { bricks, .. } = &scene.structure else { panic!("octree radiance") };
            let (width, size) = (voxgi::gpu_constants::BRICK_POOL_WIDTH, voxgi::gpu_constants::BRICK_SIZE);
            let used = |x: u32, y: u32, z: u32| {
                let brick = (x / size) % width + width * (y / size) + width * width * (z / size);
                brick < bricks.bricks
            };
            halves_where(&radiance.bricks, "radiance bricks", &used);
        }
        Some(RadianceStorage::Dense(radiance)) => {
            halves(&radiance.leaves, "radiance leaves");
            let lattice = &radiance.lattice;
            let n = 1u32 << lattice.leaf_level;
            let used = |x: u32, y: u32, z: u32| {
                (0..lattice.leaf_level).any(|level| {
                    let points = (1 << (level + 1)) + 1;
                    let z0 = (1 << (level + 1)) - 2 + level;
                    (x % (n + 1)) < points && y < points && (z0..z0 + points).contains(&z)
                })
            };
            halves_where(&lattice.image, "radiance lattice", &used);
        }
        None => {}
    }
}
