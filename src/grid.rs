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

/// Empty voxels kept around the objects of a [`Grid::region_around`] region on every side:
/// [`GRID_PADDING_VOXELS`] rounded up to whole voxels, since the region lies on its parent's
/// voxel lattice.
pub const REGION_PADDING_VOXELS: u32 = 2;

/// Where a [`Grid::region_around`] region lies in its parent grid.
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
            return Err(Error::Minimum {
                what: "grid resolution",
                requested: u64::from(resolution),
                minimum: u64::from(MIN_RESOLUTION),
                why: "a coarser grid cannot hold a padded scene",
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

    /// Voxels per axis of this grid 2^`shift` times coarser (the shift must divide its
    /// resolution).
    fn coarser_resolution(&self, shift: u32) -> Result<u32> {
        let coarser = self.resolution.checked_shr(shift).filter(|r| r << shift == self.resolution && *r > 0);
        coarser.ok_or_else(|| {
            Error::InvalidArgument(format!(
                "voxels 2^{shift} times the grid's do not divide its {} voxels",
                self.resolution
            ))
        })
    }

    /// Voxels per axis of the smallest power-of-two cube of voxels 2^`shift` times this grid's
    /// that holds objects `size` wide (world units, along any axis) wherever
    /// [`Grid::region_around`] centres it, with [`REGION_PADDING_VOXELS`] free around them
    /// (one more voxel for the centring's rounding); at most this grid's volume.
    pub fn region_resolution(&self, size: f64, shift: u32) -> Result<u32> {
        let coarser = self.coarser_resolution(shift)?;
        if !(size.is_finite() && size >= 0.0) {
            return Err(Error::InvalidArgument(format!("dynamic objects {size} units wide: not a size")));
        }
        let voxels =
            (size / (self.voxel_size * f64::from(1u32 << shift))).ceil() + f64::from(2 * REGION_PADDING_VOXELS + 1);
        let voxels = voxels.min(f64::from(coarser)) as u32;
        Ok(voxels.next_power_of_two().clamp(MIN_RESOLUTION.min(coarser), coarser))
    }

    /// The cube of `resolution` voxels 2^`shift` times this grid's, on this grid's voxel lattice
    /// and inside it, centred on `bounds` (slid back inside where it would reach past the
    /// grid's side). Refuses bounds that are empty, not finite, or not inside that cube.
    pub fn region_around(&self, bounds: &Aabb, resolution: u32, shift: u32) -> Result<(Grid, Region)> {
        let coarser = self.coarser_resolution(shift)?;
        if !(resolution.is_power_of_two() && resolution <= coarser) {
            return Err(Error::InvalidArgument(format!(
                "a region of {resolution} voxels: not a power of two up to the grid's {coarser}"
            )));
        }
        let voxel_size = self.voxel_size * f64::from(1u32 << shift);
        let finite = bounds.min.is_finite() && bounds.max.is_finite() && !bounds.is_empty();
        let centre = (bounds.min.as_dvec3() + bounds.max.as_dvec3()) * 0.5;
        let first = ((centre - self.origin) / voxel_size - f64::from(resolution) / 2.0).floor();
        let last = i64::from(coarser - resolution);
        let offset = first.to_array().map(|f| if f.is_finite() { (f as i64).clamp(0, last) as u32 } else { 0 });
        let origin = self.origin + DVec3::from_array(offset.map(f64::from)) * voxel_size;
        let high = origin + DVec3::splat(voxel_size * f64::from(resolution));
        let inside = bounds.min.as_dvec3().cmpge(origin).all() && bounds.max.as_dvec3().cmple(high).all();
        if !(finite && inside) {
            return Err(Error::InvalidArgument(format!(
                "objects placed at {:?}..{:?} do not fit the {resolution}^3 region {origin:?}..{high:?} of the grid \
                 (they are larger than the size they were built for, or outside the grid)",
                bounds.min, bounds.max
            )));
        }
        let region = Region { shift, offset, levels_above: (coarser / resolution).trailing_zeros() };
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
    fn a_region_holds_the_objects_size_with_its_padding() {
        // 1.5 units are 6 voxels of 0.25 (shift 1); 2 free each side and 1 for rounding: 11 → 16.
        assert_eq!(grid().region_resolution(1.5, 1).expect("size"), 16);
        assert_eq!(grid().region_resolution(0.0, 0).expect("size"), 8);
        // Never more than the grid's volume.
        assert_eq!(grid().region_resolution(100.0, 2).expect("size"), 32);
        assert!(grid().region_resolution(f64::NAN, 0).is_err());
        assert!(grid().region_resolution(1.0, 8).is_err());
    }

    #[test]
    fn a_region_is_centred_on_its_objects_on_the_grids_lattice() {
        let bounds = Aabb { min: Vec3::new(0.1, -2.0, 3.0), max: Vec3::new(1.6, -1.0, 3.5) };
        let (region_grid, region) = grid().region_around(&bounds, 16, 1).expect("region");
        // Centre (0.85, -1.5, 3.25) is voxel (35.4, 26, 45) of 0.25 from -8; 8 back, floored.
        assert_eq!(region, Region { shift: 1, offset: [27, 18, 37], levels_above: 2 });
        assert_eq!((region_grid.resolution, region_grid.voxel_size), (16, 0.25));
        assert_eq!(region_grid.origin, DVec3::new(-1.25, -3.5, 1.25));
        // Past the far corner: slid back to end on the grid's side.
        let corner = Aabb { min: Vec3::splat(7.0), max: Vec3::splat(7.9) };
        let (_, region) = grid().region_around(&corner, 16, 0).expect("region");
        assert_eq!(region.offset, [112; 3]);
        // The whole volume.
        let all = Aabb { min: Vec3::splat(-8.0), max: Vec3::splat(8.0) };
        let (whole, region) = grid().region_around(&all, 32, 2).expect("region");
        assert_eq!((whole.origin, region.levels_above, region.offset), (grid().origin, 0, [0; 3]));
    }

    #[test]
    fn objects_too_large_for_their_region_or_outside_the_grid_are_refused() {
        let big = Aabb { min: Vec3::ZERO, max: Vec3::new(2.1, 0.1, 0.1) };
        assert!(grid().region_around(&big, 16, 0).is_err());
        let outside = Aabb { min: Vec3::splat(9.0), max: Vec3::splat(10.0) };
        assert!(grid().region_around(&outside, 16, 0).is_err());
        assert!(grid().region_around(&Aabb::EMPTY, 16, 0).is_err());
        let unit = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
        assert!(grid().region_around(&unit, 12, 0).is_err());
        assert!(grid().region_around(&unit, 16, 0).is_ok());
    }
}
