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

/// Empty voxels kept around a [`Grid::region`] on every side: [`GRID_PADDING_VOXELS`] rounded
/// up to whole voxels, so that the region stays on its parent's voxel lattice.
pub const REGION_PADDING_VOXELS: i64 = 2;

/// Where a [`Grid::region`] lies in its parent grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// Its voxels are 2^shift times the parent's.
    pub shift: u32,
    /// Its minimum corner, in its own voxels from the parent's origin.
    pub offset: [u32; 3],
    /// How many levels coarser than its own root the parent's root is: the parent's volume,
    /// divided into the region's voxels, is 2^levels_above times the region's resolution.
    pub levels_above: u32,
}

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

    /// The smallest power-of-two cube of voxels 2^`shift` times this grid's (which must divide
    /// its resolution) that holds `bounds` with [`REGION_PADDING_VOXELS`] around it, on this
    /// grid's voxel lattice and inside it. Refuses bounds that are empty, not finite or outside
    /// the grid.
    pub fn region(&self, bounds: &Aabb, shift: u32) -> Result<(Grid, Region)> {
        let parent = self.resolution.checked_shr(shift).filter(|r| r << shift == self.resolution && *r > 0);
        let Some(parent) = parent else {
            return Err(Error::InvalidArgument(format!(
                "a region 2^{shift} times coarser does not divide the grid's {} voxels",
                self.resolution
            )));
        };
        let voxel_size = self.voxel_size * f64::from(1u32 << shift);
        let (min, max) =
            ((bounds.min.as_dvec3() - self.origin) / voxel_size, (bounds.max.as_dvec3() - self.origin) / voxel_size);
        let inside = min.cmple(DVec3::splat(f64::from(parent))).all() && max.cmpge(DVec3::ZERO).all();
        if !(bounds.min.is_finite() && bounds.max.is_finite()) || bounds.is_empty() || !inside {
            return Err(Error::InvalidArgument(format!(
                "the region {:?}..{:?} is empty, not finite or outside the grid {:?}..{:?}",
                bounds.min,
                bounds.max,
                self.origin,
                self.origin + DVec3::splat(self.voxel_size * f64::from(self.resolution))
            )));
        }
        let first = |v: f64| (v.floor() as i64 - REGION_PADDING_VOXELS).clamp(0, i64::from(parent));
        let end = |v: f64| (v.ceil() as i64 + REGION_PADDING_VOXELS).clamp(0, i64::from(parent));
        let (first, end) = ([first(min.x), first(min.y), first(min.z)], [end(max.x), end(max.y), end(max.z)]);
        let extent = (0..3).map(|axis| end[axis] - first[axis]).max().unwrap_or(1).max(1) as u32;
        let resolution = extent.next_power_of_two().clamp(MIN_RESOLUTION.min(parent), parent);
        // Slid back where the cube would reach past the grid's far side.
        let offset = first.map(|f| f.min(i64::from(parent - resolution)) as u32);
        let origin = self.origin + DVec3::from_array(offset.map(f64::from)) * voxel_size;
        let region = Region { shift, offset, levels_above: (parent / resolution).trailing_zeros() };
        Ok((Grid::new(origin, voxel_size, resolution)?, region))
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    fn grid() -> Grid {
        Grid::new(DVec3::splat(-8.0), 0.125, 128).expect("grid")
    }

    #[test]
    fn a_region_is_the_padded_power_of_two_cube_around_its_bounds() {
        // x spans voxels 32.4..38.4 of 0.25 (shift 1): 30..41 with the padding, 11 → 16.
        let bounds = Aabb { min: Vec3::new(0.1, -2.0, 3.0), max: Vec3::new(1.6, -1.0, 3.5) };
        let (region_grid, region) = grid().region(&bounds, 1).expect("region");
        assert_eq!(region_grid.resolution, 16);
        assert_eq!(region_grid.voxel_size, 0.25);
        assert_eq!(region, Region { shift: 1, offset: [30, 22, 42], levels_above: 2 });
        assert_eq!(region_grid.origin, DVec3::new(-0.5, -2.5, 2.5));
        let (lo, hi) = (region_grid.origin, region_grid.origin + DVec3::splat(16.0 * 0.25));
        assert!(lo.cmple(bounds.min.as_dvec3()).all() && hi.cmpge(bounds.max.as_dvec3()).all());
    }

    #[test]
    fn a_region_stays_inside_its_grid() {
        // Reaches past the far corner: slid back to end on the grid's side.
        let bounds = Aabb { min: Vec3::splat(7.0), max: Vec3::splat(7.9) };
        let (region_grid, region) = grid().region(&bounds, 0).expect("region");
        assert_eq!(region_grid.resolution, 16);
        assert_eq!(region.offset, [112; 3]);
        // The whole grid's bounds give the whole grid.
        let all = Aabb { min: Vec3::splat(-8.0), max: Vec3::splat(8.0) };
        let (whole, region) = grid().region(&all, 2).expect("region");
        assert_eq!(
            (whole.resolution, whole.origin, region.levels_above, region.offset),
            (32, grid().origin, 0, [0; 3])
        );
    }

    #[test]
    fn a_region_outside_the_grid_or_empty_is_refused() {
        let outside = Aabb { min: Vec3::splat(9.0), max: Vec3::splat(10.0) };
        assert!(grid().region(&outside, 0).is_err());
        assert!(grid().region(&Aabb::EMPTY, 0).is_err());
        assert!(grid().region(&Aabb { min: Vec3::ZERO, max: Vec3::ONE }, 3).is_ok());
        assert!(grid().region(&Aabb { min: Vec3::ZERO, max: Vec3::ONE }, 8).is_err());
    }
}
