//! Pictures of voxels: the dense grid seen along each axis, and an octree level rendered by one
//! primary ray per pixel through [`crate::passes::raycast`].

use image::{Rgb, RgbImage};

use crate::error::Result;
use crate::passes::octree::{Octree, OctreeData};
use crate::passes::raycast::{OctreeRaycaster, RaycastRay};
use crate::voxels::VoxelData;

/// Each panel is scaled up to at least this many pixels across, so coarse grids stay legible.
const MIN_PANEL_PIXELS: u32 = 256;
/// Far voxels are darkened down to this factor, so depth reads in a flat colour picture.
const FARTHEST_SHADE: f32 = 0.45;
const BACKGROUND: Rgb<u8> = Rgb([24, 26, 32]);

fn srgb(linear: f32) -> u8 {
    let c = linear.clamp(0.0, 1.0);
    let encoded = if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (encoded * 255.0).round() as u8
}

/// The voxels seen along three axes, side by side: from +z (front), from +x (side) and from
/// +y (top). The bottom row repeats the views cut open at the grid's centre plane, so closed
/// rooms show their inside. Each pixel shows the first occupied voxel's albedo (grey without
/// albedo), darker with depth.
pub fn axis_views(voxels: &VoxelData) -> RgbImage {
    let n = voxels.resolution();
    render_panels(n, |view, u, v| {
        let (steps, (x, y, z)) = (view.first_step..n)
            .map(|s| (s, view.voxel_at(n, u, v, s)))
            .find(|&(_, (x, y, z))| voxels.is_occupied(x, y, z))?;
        Some((steps as f32 / n as f32, voxels.albedo(x, y, z)))
    })
}

/// One of the six panels: `axis` 0 looks along -z from +z, 1 along -x from +x, 2 along -y from
/// +y; `first_step` is 0 for the full view and n / 2 for the cut-open one.
#[derive(Clone, Copy, Debug)]
pub struct PanelView {
    /// The axis the panel looks along (0, 1, 2).
    pub axis: u32,
    /// Voxels skipped along it before the panel starts (a cut through the grid).
    pub first_step: u32,
}

impl PanelView {
    /// The voxel that pixel (u, v) (v up) of an n^3 grid sees at `step` cells into the view.
    pub fn voxel_at(&self, n: u32, u: u32, v: u32, step: u32) -> (u32, u32, u32) {
        match self.axis {
            0 => (u, v, n - 1 - step),
            1 => (n - 1 - step, v, n - 1 - u),
            _ => (u, n - 1 - step, n - 1 - v),
        }
    }
}

/// Lays out the six panels of an n^3 grid; `first_hit` gives, per pixel, the depth of what it
/// sees (0 near .. 1 far) and its albedo.
pub fn render_panels(n: u32, first_hit: impl Fn(PanelView, u32, u32) -> Option<(f32, Option<[f32; 3]>)>) -> RgbImage {
    let scale = MIN_PANEL_PIXELS.div_ceil(n).max(1);
    let panel = n * scale;
    let gap = 4;
    let mut picture = RgbImage::from_pixel(3 * panel + 2 * gap, 2 * panel + gap, BACKGROUND);
    for (row, first_step) in [0, n / 2].into_iter().enumerate() {
        for axis in 0..3 {
            let view = PanelView { axis, first_step };
            for v in 0..n {
                for u in 0..n {
                    let Some((depth, albedo)) = first_hit(view, u, v) else { continue };
                    let shade = 1.0 - (1.0 - FARTHEST_SHADE) * depth.clamp(0.0, 1.0);
                    let colour = Rgb(albedo.unwrap_or([0.7; 3]).map(|c| srgb(c * shade)));
                    let x0 = axis * (panel + gap) + u * scale;
                    let y0 = row as u32 * (panel + gap) + (n - 1 - v) * scale;
                    for dy in 0..scale {
                        for dx in 0..scale {
                            picture.put_pixel(x0 + dx, y0 + dy, colour);
                        }
                    }
                }
            }
        }
    }
    picture
}

/// The octree at `level` seen along the three axes (and cut open at the centre planes, as in
/// [`axis_views`]), by casting one primary ray per pixel on the GPU.
pub fn octree_axis_views(
    raycaster: &OctreeRaycaster,
    octree: &Octree,
    data: &OctreeData,
    level: u32,
) -> Result<image::RgbImage> {
    let level = level.min(octree.leaf_level);
    let n = 1u32 << level;
    let resolution = (1u32 << octree.leaf_level) as f32;
    let cell = resolution / n as f32;
    let views: Vec<PanelView> =
        [0, n / 2].into_iter().flat_map(|first_step| (0..3).map(move |axis| PanelView { axis, first_step })).collect();
    let mut rays = Vec::with_capacity(views.len() * (n * n) as usize);
    for view in &views {
        // The ray starts where the view's first step begins and looks down the view axis.
        let start = resolution - view.first_step as f32 * cell;
        for v in 0..n {
            for u in 0..n {
                let (x, y, z) = view.voxel_at(n, u, v, view.first_step);
                let mut origin = [(x as f32 + 0.5) * cell, (y as f32 + 0.5) * cell, (z as f32 + 0.5) * cell];
                let mut direction = [0.0; 3];
                let axis = [2, 0, 1][view.axis as usize];
                origin[axis] = start;
                direction[axis] = -1.0;
                rays.push(RaycastRay { origin, level, direction, max_t: f32::MAX });
            }
        }
    }
    let hits = raycaster.cast(octree, &rays)?;
    let index = |view: PanelView, u: u32, v: u32| {
        let panel = views.iter().position(|w| w.axis == view.axis && w.first_step == view.first_step).unwrap_or(0);
        panel * (n * n) as usize + (v * n + u) as usize
    };
    Ok(render_panels(n, |view, u, v| {
        let hit = hits[index(view, u, v)];
        hit.is_hit().then(|| {
            let albedo = data.albedo(hit.node as usize);
            let colour =
                (albedo[3] > 0.0).then(|| [albedo[0] / albedo[3], albedo[1] / albedo[3], albedo[2] / albedo[3]]);
            (hit.t / resolution, colour)
        })
    }))
}
