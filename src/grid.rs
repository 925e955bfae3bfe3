//! The cubic voxel grid: where it sits in the world and how fine it is.

use glam::{DMat4, DVec3, Mat4, Vec3};

use crate::error::{Error, Result};
use crate::scene::{Aabb, Scene};

/// Empty space kept around a fitted scene on every side, in voxels. The half voxel puts the
/// scene's bounding planes on voxel centres rather than on faces, so that boundary walls (a
/// room's floor, a box's sides) come out one voxel thick instead of touching two layers.
pub const GRID_PADDING_VOXELS: f64 = 1.5;

/// Grids coarser than this cannot hold a padded scene.
pub const MIN_RESOLUTION: u32 = 4;

/// A cubic voxel grid placed in the world: voxel (i, j, k) spans
/// origin + [i, i + 1] × [j, j + 1] × [k, k + 1] · voxel_size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// World position of the grid's minimum corner.
    pub origin: DVec3,
    /// Edge length of one voxel in world units.
    pub voxel_size: f64,
    /// Voxels along each axis.
    pub resolution: u32,
}

impl Grid {
    /// A grid at `origin` with `resolution` voxels of `voxel_size` per axis; refuses a
    /// non-finite origin, a voxel size that is not finite and positive, and fewer than
    /// [`MIN_RESOLUTION`] voxels.
    pub fn new(origin: DVec3, voxel_size: f64, resolution: u32) -> Result<Self> {
        if !(origin.is_finite() && voxel_size.is_finite() && voxel_size > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "grid origin {origin} / voxel size {voxel_size} must be finite and positive"
            )));
        }
        if resolution < MIN_RESOLUTION {
            return Err(Error::Limit {
                what: "grid resolution",
                requested: u64::from(resolution),
                limit: u64::from(MIN_RESOLUTION),
                why: "a coarser grid cannot hold a padded scene (the limit is a minimum)",
            });
        }
        Ok(Self { origin, voxel_size, resolution })
    }

    /// The smallest cubic grid around `bounds` with [`GRID_PADDING_VOXELS`] free on each side.
    pub fn fit(bounds: &Aabb, resolution: u32) -> Result<Self> {
        let size = bounds.size().as_dvec3();
        let extent = size.max_element();
        let finite = bounds.min.is_finite() && bounds.max.is_finite();
        if !finite || bounds.is_empty() || extent <= 0.0 {
            return Err(Error::InvalidArgument(format!(
                "the scene's bounds {:?}..{:?} enclose no volume to voxelize",
                bounds.min, bounds.max
            )));
        }
        if resolution < MIN_RESOLUTION {
            return Self::new(DVec3::ZERO, 1.0, resolution);
        }
        let voxel_size = extent / (f64::from(resolution) - 2.0 * GRID_PADDING_VOXELS);
        let origin = bounds.center().as_dvec3() - DVec3::splat(voxel_size * f64::from(resolution) * 0.5);
        Self::new(origin, voxel_size, resolution)
    }

    /// The f32 matrix the GPU applies to a mesh placed by `transform`: composed in f64 so that
    /// large offsets cancel before rounding.
    pub fn model_to_grid(&self, transform: Mat4) -> Mat4 {
        let world_to_grid =
            DMat4::from_scale(DVec3::splat(1.0 / self.voxel_size)) * DMat4::from_translation(-self.origin);
        (world_to_grid * transform.as_dmat4()).as_mat4()
    }

    /// The scene's triangles in grid units exactly as the GPU computes them (f32, through
    /// [`Grid::model_to_grid`]), widened to f64 for the CPU reference.
    pub fn grid_triangles(&self, scene: &Scene) -> Vec<[DVec3; 3]> {
        scene
            .triangles_with(|transform| self.model_to_grid(transform))
            .into_iter()
            .map(|t| t.map(Vec3::as_dvec3))
            .collect()
    }

    /// resolution³.
    pub fn voxel_count(&self) -> u64 {
        u64::from(self.resolution).pow(3)
    }
}
