//! Auto exposure ([`crate::gi::RenderSettings::auto_exposure`]): the frame measures the
//! exposure of its own lit output, so that a 100,000-lux sun and a 1-lux lamp both give a
//! readable picture. Two dispatches over the composite's linear output:
//!
//! 1. **histogram** (`glsl/exposure_histogram.comp`): each workgroup counts the pixels of one
//!    `EXPOSURE_TILE_EDGE`-pixel tile that see geometry in `EXPOSURE_BINS` bins of log2
//!    luminance (Rec. 709), `EXPOSURE_BIN_STOPS` wide, and writes its tile's row whole;
//! 2. **key** (`glsl/exposure_key.comp`): one workgroup sums the rows and takes the mean log2
//!    luminance of the pixels between `EXPOSURE_LOW_FRACTION` and `EXPOSURE_HIGH_FRACTION` of
//!    the luminance order (the brighter half, less the brightest 5 %), bins at their centres;
//!    black pixels (the first bin) are left out, as they tell nothing of the light (a frame
//!    that sees only black is not brightened by 2^30). The exposure is the one that brings that
//!    mean to `EXPOSURE_KEY` (0.3, shown at 0.7), plus [`crate::gi::RenderSettings::exposure`]
//!    as compensation.
//!
//! With [`crate::gi::RenderSettings::exposure_adaptation`] the key pass moves the exposure only
//! part of the way from the last frame's, which the reading buffer keeps. No atomics cross
//! workgroups and nothing is cleared: a frame's exposure is the same to the bit from run to
//! run. The display pass ([`crate::passes::display`]) then shows the output at the measured
//! exposure; [`measure_exposure`] is the rule on the CPU, for images read back and for the
//! reference renderer.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::Result;
use crate::gpu_constants::{
    EXPOSURE_BIN_STOPS, EXPOSURE_BINS, EXPOSURE_HIGH_FRACTION, EXPOSURE_KEY, EXPOSURE_LOG2_MIN, EXPOSURE_LOW_FRACTION,
    EXPOSURE_TILE_EDGE,
};
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Access, Buffer, Gpu, Image, PassList};

/// The exposure a frame measured; twin of `ExposureReading` in glsl/exposure.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ExposureReading {
    /// The exposure applied, stops: the measured one plus the compensation.
    pub ev: f32,
    /// 2^ev, the linear multiplier before tone mapping.
    pub multiplier: f32,
    /// The mean log2 luminance of the pixels weighed.
    pub mean_log2_luminance: f32,
    /// Pixels that saw geometry.
    pub pixels: u32,
}

/// Rec. 709 luminance of linear sRGB primaries (`luminance` in glsl/exposure.glsl).
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

/// The auto-exposure rule on the CPU, the shaders' twin: the reading of a linear image (NaN
/// where no geometry is seen) with `compensation` stops on top.
pub fn measure_exposure(linear: impl IntoIterator<Item = [f32; 3]>, compensation: f32) -> ExposureReading {
    let mut bins = [0u32; EXPOSURE_BINS as usize];
    for rgb in linear.into_iter().filter(|rgb| !rgb.iter().any(|v| v.is_nan())) {
        let stops = luminance(rgb).max(EXPOSURE_LOG2_MIN.exp2()).log2() - EXPOSURE_LOG2_MIN;
        bins[(stops / EXPOSURE_BIN_STOPS).floor().clamp(0.0, (EXPOSURE_BINS - 1) as f32) as usize] += 1;
    }
    // The first bin holds black, which tells nothing of the light.
    let lit: u32 = bins[1..].iter().sum();
    let (low, high) = (EXPOSURE_LOW_FRACTION * lit as f32, EXPOSURE_HIGH_FRACTION * lit as f32);
    let (mut below, mut weight, mut weighted) = (0.0f32, 0.0f32, 0.0f32);
    for (bin, &count) in bins.iter().enumerate().skip(1) {
        let above = below + count as f32;
        let inside = (above.min(high) - below.max(low)).max(0.0);
        weight += inside;
        weighted += inside * (EXPOSURE_LOG2_MIN + (bin as f32 + 0.5) * EXPOSURE_BIN_STOPS);
        below = above;
    }
    let mean = if weight > 0.0 { weighted / weight } else { EXPOSURE_KEY.log2() };
    let ev = EXPOSURE_KEY.log2() - mean + compensation;
    ExposureReading { ev, multiplier: ev.exp2(), mean_log2_luminance: mean, pixels: bins[0] + lit }
}

/// The key pass's push constants; twin of `ExposurePush` in glsl/exposure_key.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ExposurePush {
    /// The share of the step from the last reading to this frame's measure that the frame takes
    /// (1: all of it).
    pub adaptation: f32,
    /// 1 where the reading holds the exposure an earlier frame applied, 0 for the first.
    pub has_last: u32,
}

/// The buffers of a frame's auto exposure: the tiles' histograms and the reading.
pub struct ExposureTargets {
    tile_bins: Buffer,
    /// The [`ExposureReading`] the key pass writes (device-local; read back with
    /// [`Buffer::download`]); the next frame adapts from it.
    pub reading: Buffer,
    /// `reading` holds a frame's exposure.
    pub(crate) has_last: bool,
}

impl ExposureTargets {
    /// Buffers for a `width` x `height` frame.
    pub fn new(gpu: &Arc<Gpu>, width: u32, height: u32) -> Result<Self> {
        let tiles = u64::from(width.div_ceil(EXPOSURE_TILE_EDGE)) * u64::from(height.div_ceil(EXPOSURE_TILE_EDGE));
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let bytes = tiles * u64::from(EXPOSURE_BINS) * 4;
        let tile_bins = Buffer::new(gpu, "exposure histograms", bytes, storage, MemoryLocation::GpuOnly)?;
        let usage = storage | vk::BufferUsageFlags::TRANSFER_SRC;
        let size = size_of::<ExposureReading>() as u64;
        let reading = Buffer::new(gpu, "exposure reading", size, usage, MemoryLocation::GpuOnly)?;
        Ok(Self { tile_bins, reading, has_last: false })
    }

    /// GPU memory of the buffers.
    pub fn bytes(&self) -> u64 {
        self.tile_bins.size + self.reading.size
    }
}

/// Measures a frame's exposure from its linear output. Create once per device.
pub struct ExposurePass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    histogram: (vk::Pipeline, vk::PipelineLayout),
    key: (vk::Pipeline, vk::PipelineLayout),
}

impl ExposurePass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let (uniform, storage_image, storage_buffer) =
            (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::STORAGE_IMAGE, vk::DescriptorType::STORAGE_BUFFER);
        let mut objects = PassObjects::new(gpu);
        let histogram_set = objects.push_set_layout(&compute_bindings(&[uniform, storage_image, storage_buffer]))?;
        let histogram_layout = objects.compute_layout(&[histogram_set], 0)?;
        let histogram = (objects.compute(histogram_layout, shaders::EXPOSURE_HISTOGRAM_COMP)?, histogram_layout);
        let key_set = objects.push_set_layout(&compute_bindings(&[uniform, storage_buffer, storage_buffer]))?;
        let key_layout = objects.compute_layout(&[key_set], size_of::<ExposurePush>() as u32)?;
        let key = (objects.compute(key_layout, shaders::EXPOSURE_KEY_COMP)?, key_layout);
        Ok(Self { gpu: gpu.clone(), _objects: objects, histogram, key })
    }

    /// Records the measurement of `linear` (the composite's output) into `targets.reading`,
    /// adapting from the reading it holds as `push` says.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        linear: &Image,
        targets: &ExposureTargets,
        push: ExposurePush,
    ) -> Result<()> {
        let (width, height) = (linear.extent.width, linear.extent.height);
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::storage_read(linear),
            Bound::storage_buffer(&targets.tile_bins, Access::ComputeWrite).discard(),
        ]);
        list.pass("exposure: histogram", &uses, |cmd| {
            let groups = Groups::covering(width, height, EXPOSURE_TILE_EDGE);
            dispatch(&self.gpu, cmd, self.histogram, &descriptors, &[], groups);
            Ok(())
        })?;
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::storage_buffer(&targets.tile_bins, Access::ComputeRead),
            Bound::storage_buffer(&targets.reading, Access::ComputeWrite),
        ]);
        list.pass("exposure: key", &uses, |cmd| {
            dispatch(&self.gpu, cmd, self.key, &descriptors, bytemuck::bytes_of(&push), Groups::Direct([1, 1, 1]));
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The centre of the bin a luminance falls in, stops.
    fn centre(luminance: f32) -> f32 {
        let bin = ((luminance.log2() - EXPOSURE_LOG2_MIN) / EXPOSURE_BIN_STOPS).floor();
        EXPOSURE_LOG2_MIN + (bin + 0.5) * EXPOSURE_BIN_STOPS
    }

    #[test]
    fn an_even_grey_is_exposed_to_the_key_and_the_sky_is_not_weighed() {
        let grey = 0.3f32;
        let image = (0..100).map(|i| if i % 3 == 0 { [f32::NAN; 3] } else { [grey; 3] });
        let reading = measure_exposure(image, 1.0);
        assert_eq!(reading.pixels, 66);
        let mean = centre(luminance([grey; 3]));
        assert!((reading.mean_log2_luminance - mean).abs() < 1e-5, "{reading:?}");
        assert!((reading.ev - (EXPOSURE_KEY.log2() - mean + 1.0)).abs() < 1e-5, "{reading:?}");
        assert!((reading.multiplier - reading.ev.exp2()).abs() < 1e-6);
        // No geometry: the compensation alone.
        let empty = measure_exposure([[f32::NAN; 3]; 4], -2.0);
        assert_eq!((empty.ev, empty.pixels), (-2.0, 0));
    }

    #[test]
    fn the_dark_half_and_the_brightest_twentieth_do_not_move_the_exposure() {
        // 50 dark pixels, 45 at 1.2, 5 lamps at 1e4: the weighed pixels are the 45.
        let mut image = vec![[1e-3f32; 3]; 50];
        image.extend(vec![[1.2; 3]; 45]);
        image.extend(vec![[1e4; 3]; 5]);
        let reading = measure_exposure(image, 0.0);
        assert!((reading.mean_log2_luminance - centre(luminance([1.2; 3]))).abs() < 1e-4, "{reading:?}");
        // Luminance past the histogram's top counts in its last bin.
        let extremes = measure_exposure([[0.0; 3], [1e30; 3]], 0.0);
        assert!(extremes.ev.is_finite() && extremes.pixels == 2, "{extremes:?}");
        // Black tells nothing: a black frame takes the compensation alone.
        let black = measure_exposure([[0.0; 3]; 10], 0.5);
        assert_eq!((black.ev, black.pixels), (0.5, 10));
    }
}
