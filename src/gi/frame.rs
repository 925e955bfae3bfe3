//! Per-frame state: the frame constants and light tables, the G-buffer and the frame's output
//! images, and what the frame replaced of the scene's lighting. One `FrameTargets` per frame in
//! flight; a frame's targets must not be recorded into while an earlier submission that used
//! them is still running.
//!
//! **Frames in flight without stalls.** Everything the host writes for a frame (its constants,
//! cone layout and light tables) is the frame's own, so recording frame N + 1 never rewrites
//! what frame N reads. The scene's shared GPU state (light maps, radiance) is written only by GPU
//! passes, which the pass list orders after every earlier submission on the queue. Shared state
//! that a frame *replaces* (new light maps for another number of views, radiance storage of
//! another layout) may still be read by earlier frames in flight, so the frame keeps it
//! ([`FrameTargets::retire`]) and drops it the next time it is prepared, when by the contract of
//! [`crate::gi::GiRenderer::record_frame`] its previous submission, and so every earlier one,
//! has completed: a per-frame deletion queue.
//!
//! **The temporal filter's history** ([`crate::passes::temporal`]) is the targets' own: two
//! sets of images, one holding the last frame these targets drew, the other written by the
//! next, so frames in flight never share one; with N frames in flight each set of targets blends
//! with the frame it drew N frames before, reprojected from that frame's camera.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result};
use crate::gi::lighting::{GpuLight, GpuLightView, Lighting, full_table};
use crate::gpu_constants::{FRAME_CONE_INTERLEAVED, MAX_LIGHT_VIEWS, MAX_LIGHTS, TEMPORAL_HISTORY, TEMPORAL_STILL};
use crate::passes::cone_trace::{GPU_CONE_CAPACITY, GpuCone, gpu_cones};
use crate::passes::exposure::{ExposurePush, ExposureReading, ExposureTargets};
use crate::passes::gbuffer::GBuffer;
use crate::passes::light_view::LightBuffers;
use crate::passes::light_view::LightMaps;
use crate::passes::radiance::{Accumulators, DenseRadiance, RadianceStorage};
use crate::passes::sky::SkyTexture;
use crate::passes::temporal::{HistoryImages, TemporalPush};
use crate::scene::Vertex;
use crate::vk::{Buffer, Gpu, Image, ImageDesc};

/// The frame's constants as the shaders read them; twin of `FrameConstants` in glsl/frame.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameConstants {
    /// World to clip (reverse-Z).
    pub view_proj: [[f32; 4]; 4],
    /// Clip to world, for reconstructing positions from depth.
    pub inverse_view_proj: [[f32; 4]; 4],
    /// xyz: the camera; w: distance from it to the far side of the scene.
    pub camera_position: [f32; 4],
    /// xyz: the grid's minimum corner; w: the voxel size.
    pub grid_origin: [f32; 4],
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// log2 of the voxel grid's resolution.
    pub leaf_level: u32,
    /// Lights in the light table.
    pub light_count: u32,
    /// Voxels.
    pub cone_offset: f32,
    /// A cone step as a fraction of its diameter.
    pub step_fraction: f32,
    /// Voxels.
    pub max_distance: f32,
    /// Voxels.
    pub ao_radius: f32,
    /// Diffuse cones per pixel.
    pub cone_count: u32,
    /// `FRAME_OUTPUT_*`.
    pub output_kind: u32,
    /// Linear multiplier before tone mapping.
    pub exposure: f32,
    /// Stored emission is relative to this (the brightest emitter).
    pub emission_scale: f32,
    /// `FRAME_TERM_*` bits: the final image's terms that are on.
    pub terms: u32,
    /// The level [`crate::gi::Output::Voxels`] shows.
    pub voxel_level: u32,
    /// Voxel radiance and G-buffer emission are stored multiplied by this
    /// ([`crate::gi::radiance_scale`]).
    pub radiance_scale: f32,
    /// `FRAME_CONE_*` bits.
    pub cone_flags: u32,
    /// Voxels.
    pub specular_offset: f32,
    /// A sampled sky texel times this is the sky's radiance, physical units
    /// ([`crate::passes::sky::SkyTexture::radiance_scale`]); 0 without a sky.
    pub sky_scale: f32,
    /// 1 for an orthographic camera: parallel rays, each from its pixel on the near plane.
    pub orthographic: u32,
    /// Padding to the GLSL twin's size.
    pub pad2: u32,
}

/// Format of [`FrameTargets::linear`]: the requested output's linear values, with room for NaN
/// where no geometry is seen.
pub const LINEAR_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Format of [`FrameTargets::display`]: a storage-writable UNORM image holding sRGB-encoded
/// values (compute shaders cannot store to sRGB formats), ready to blit or copy to an 8-bit
/// sRGB swapchain image.
pub const DISPLAY_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// Which of a frame's lit images to keep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub(crate) struct TargetNeeds {
    pub direct: bool,
    pub diffuse: bool,
    /// The cones are interleaved: they write `interleaved`, which the diffuse filter reads.
    pub interleaved: bool,
    pub specular: bool,
    /// AO and indirect light are blended with a history (`RenderSettings::temporal_blend`).
    pub temporal: bool,
    /// The frame measures its exposure (`RenderSettings::auto_exposure`, a lit output).
    pub exposure: bool,
}

/// The temporal filter's two history sets: one holds the last frame recorded with these
/// targets, the next frame's filter writes the other.
pub(crate) struct TemporalHistory {
    sets: [HistoryImages; 2],
    /// The set holding the last frame.
    held_set: usize,
    /// What the history holds; `None` until a frame is recorded.
    held: Option<HistoryKey>,
}

/// What a history holds: the world to clip of the frame it was drawn from, and what that
/// frame's AO and indirect light were (its output and final terms): a history of another
/// output or terms holds other values and is not blended with.
#[derive(Clone, Copy, PartialEq)]
pub(crate) struct HistoryKey {
    pub view_proj: [[f32; 4]; 4],
    pub output_kind: u32,
    pub terms: u32,
}

/// Shared lighting state a frame replaced while earlier frames in flight may still read it.
#[expect(dead_code, reason = "held only to be dropped once no frame in flight can read it")]
pub(crate) enum Retired {
    LightMaps(Lighting),
    Radiance(RadianceStorage),
    DynamicRadiance(DenseRadiance),
    Accumulators(Accumulators),
    Sky(SkyTexture),
}

/// Per-frame state: the G-buffer, the lit images and the outputs, the frame's constants, cone
/// layout and light tables. Keep one per frame in flight; images are allocated (and reallocated on a size or
/// output change) by [`crate::gi::GiRenderer::record_frame`] as the settings need them.
pub struct FrameTargets {
    gpu: Arc<Gpu>,
    pub(crate) constants: Buffer,
    pub(crate) cones: Buffer,
    /// The cone count and interleaving `cones` holds the layouts of.
    cone_layout: (u32, bool),
    /// The deferred G-buffer of the last recorded frame.
    pub gbuffer: Option<GBuffer>,
    /// Direct diffuse radiance (RGBA32F).
    pub direct: Option<Image>,
    /// rgb: indirect diffuse radiance, a: AO (RGBA32F).
    pub diffuse: Option<Image>,
    /// The same as each pixel's own copy of an interleaved cone layout traced it, before the
    /// diffuse filter (RGBA32F).
    pub interleaved: Option<Image>,
    /// Specular radiance (RGBA32F).
    pub specular: Option<Image>,
    /// The requested output in linear values (RGBA32F; NaN where no geometry).
    pub linear: Option<Image>,
    /// The requested output for display: 8-bit, sRGB-encoded where lit.
    pub display: Option<Image>,
    /// The temporal filter's history, with the filter on.
    temporal: Option<TemporalHistory>,
    /// Auto exposure's histograms and reading, with it on.
    pub(crate) exposure: Option<ExposureTargets>,
    /// The G-buffer is the engine's ([`FrameTargets::use_engine_gbuffer`]): voxgi neither
    /// renders nor reallocates it.
    engine_gbuffer: bool,
    /// The display image is the engine's ([`FrameTargets::use_engine_display`]).
    engine_display: bool,
    /// The frame's copy of the light table and the light views (uniform blocks), once a frame
    /// read light maps.
    light_tables: Option<[Buffer; 2]>,
    /// The frame's copy of the dynamic objects' deformed vertices, once a frame re-voxelized
    /// objects that deform.
    pub(crate) deformed_vertices: Option<Buffer>,
    /// What this frame replaced of the scene's lighting, dropped when it is next prepared.
    retired: Vec<Retired>,
}

impl FrameTargets {
    /// Empty targets; the renderer allocates what each frame needs.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let uniform = vk::BufferUsageFlags::UNIFORM_BUFFER;
        let constants = Buffer::with_data(gpu, "frame constants", &[FrameConstants::default()], uniform)?;
        let mut layouts = gpu_cones(1, false)?;
        layouts.resize(GPU_CONE_CAPACITY, GpuCone::default());
        let cones = Buffer::with_data(gpu, "cone layouts", &layouts, vk::BufferUsageFlags::STORAGE_BUFFER)?;
        Ok(Self {
            gpu: gpu.clone(),
            constants,
            cones,
            cone_layout: (1, false),
            gbuffer: None,
            direct: None,
            diffuse: None,
            interleaved: None,
            specular: None,
            linear: None,
            display: None,
            temporal: None,
            exposure: None,
            engine_gbuffer: false,
            engine_display: false,
            light_tables: None,
            deformed_vertices: None,
            retired: Vec::new(),
        })
    }

    /// Makes frames read the engine's own G-buffer (see [`GBuffer::from_images`]) instead of
    /// rendering one: the frame then skips its G-buffer pass. Frames must be of its size.
    pub fn use_engine_gbuffer(&mut self, gbuffer: GBuffer) {
        self.gbuffer = Some(gbuffer);
        self.engine_gbuffer = true;
    }

    /// Makes frames write their display output into the engine's `image` (wrapped with
    /// [`Image::from_raw`]): [`DISPLAY_FORMAT`] with STORAGE usage, of the frames' size. The
    /// composite leaves it in GENERAL layout.
    pub fn use_engine_display(&mut self, image: Image) -> Result<()> {
        if image.format != DISPLAY_FORMAT || !image.usage.contains(vk::ImageUsageFlags::STORAGE) {
            return Err(Error::InvalidArgument(format!(
                "the engine's display image must be {DISPLAY_FORMAT:?} with STORAGE usage, not {:?} with {:?}",
                image.format, image.usage
            )));
        }
        self.display = Some(image);
        self.engine_display = true;
        Ok(())
    }

    /// Whether the G-buffer is the engine's.
    pub fn has_engine_gbuffer(&self) -> bool {
        self.engine_gbuffer
    }

    /// Allocates (or reallocates, after a resize) what a `width` x `height` frame needs and
    /// frees the lit images it does not.
    pub(crate) fn prepare(&mut self, width: u32, height: u32, emission: bool, needs: TargetNeeds) -> Result<()> {
        let resized = self.gbuffer.as_ref().is_none_or(|g| g.width != width || g.height != height);
        let engine_size = |what: &str, size: Option<(u32, u32)>| match size {
            Some(size) if size != (width, height) => Err(Error::InvalidArgument(format!(
                "the engine's {what} is {}x{}, the frame {width}x{height}",
                size.0, size.1
            ))),
            _ => Ok(()),
        };
        if self.engine_gbuffer {
            engine_size("G-buffer", self.gbuffer.as_ref().map(|g| (g.width, g.height)))?;
        } else if resized || self.gbuffer.as_ref().is_some_and(|g| g.emission.is_some() != emission) {
            self.gbuffer = Some(GBuffer::new(&self.gpu, width, height, emission)?);
        }
        if self.engine_display {
            engine_size("display image", self.display.as_ref().map(|d| (d.extent.width, d.extent.height)))?;
        }
        let gpu = &self.gpu;
        let image = |name: &str, format| {
            // Transfer destination: the temporal filter copies its result over the diffuse image.
            let usage =
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC | vk::ImageUsageFlags::TRANSFER_DST;
            Image::with_desc(gpu, name, &ImageDesc::image_2d(width, height, format, usage))
        };
        let keep = |slot: &mut Option<Image>, needed: bool, name: &str| -> Result<()> {
            if !needed {
                *slot = None;
            } else if resized || slot.is_none() {
                *slot = Some(image(name, LINEAR_FORMAT)?);
            }
            Ok(())
        };
        keep(&mut self.direct, needs.direct, "direct light")?;
        keep(&mut self.diffuse, needs.diffuse, "indirect diffuse and AO")?;
        keep(&mut self.interleaved, needs.interleaved, "interleaved indirect diffuse and AO")?;
        keep(&mut self.specular, needs.specular, "specular light")?;
        keep(&mut self.linear, true, "frame output (linear)")?;
        if !needs.temporal {
            self.temporal = None;
        } else if resized || self.temporal.is_none() {
            let history = |which: &str| -> Result<HistoryImages> {
                Ok(HistoryImages {
                    diffuse: image(&format!("temporal history {which} (AO and indirect light)"), LINEAR_FORMAT)?,
                    surface: image(&format!("temporal history {which} (surfaces)"), LINEAR_FORMAT)?,
                })
            };
            let sets = [history("A")?, history("B")?];
            self.temporal = Some(TemporalHistory { sets, held_set: 0, held: None });
        }
        if !needs.exposure {
            self.exposure = None;
        } else if resized || self.exposure.is_none() {
            self.exposure = Some(ExposureTargets::new(gpu, width, height)?);
        }
        if !self.engine_display && (resized || self.display.is_none()) {
            self.display = Some(image("frame output (display)", DISPLAY_FORMAT)?);
        }
        Ok(())
    }

    /// Forgets the temporal filter's history and the last exposure, so that the next frame
    /// stands alone: for a cut to another camera, another scene, or light that changed at once.
    /// (A frame of another output or other final terms than the history's stands alone by
    /// itself.)
    pub fn reset_history(&mut self) {
        if let Some(history) = &mut self.temporal {
            history.held = None;
        }
        if let Some(exposure) = &mut self.exposure {
            exposure.has_last = false;
        }
    }

    /// The exposure key pass's push constants, with auto exposure on: adapting at
    /// `adaptation` (`None`: at once) from the last frame's reading where these targets hold
    /// one; the reading then holds this frame's.
    pub(crate) fn advance_exposure(&mut self, adaptation: Option<f32>) -> Option<ExposurePush> {
        let exposure = self.exposure.as_mut()?;
        let push = ExposurePush { adaptation: adaptation.unwrap_or(1.0), has_last: u32::from(exposure.has_last) };
        exposure.has_last = true;
        Some(push)
    }

    /// The temporal filter's push constants for the frame `key` says, where the filter is on;
    /// the history then holds that frame once it is recorded.
    pub(crate) fn advance_history(&mut self, key: HistoryKey, blend: f32) -> Option<TemporalPush> {
        let history = self.temporal.as_mut()?;
        let held = history.held.replace(key);
        let (flags, history_view_proj) = match held {
            Some(held) if held == key => (TEMPORAL_HISTORY | TEMPORAL_STILL, held.view_proj),
            Some(held) if (held.output_kind, held.terms) == (key.output_kind, key.terms) => {
                (TEMPORAL_HISTORY, held.view_proj)
            }
            _ => (0, key.view_proj),
        };
        history.held_set = 1 - history.held_set;
        Some(TemporalPush { history_view_proj, blend, flags, ..Default::default() })
    }

    /// The history the frame last advanced to reads and the set it writes.
    pub(crate) fn history_sets(&self) -> Option<(&HistoryImages, &HistoryImages)> {
        let history = self.temporal.as_ref()?;
        Some((&history.sets[1 - history.held_set], &history.sets[history.held_set]))
    }

    /// Keeps `retired` (shared state this frame replaced) until the frame is next prepared.
    pub(crate) fn retire(&mut self, retired: Retired) {
        self.retired.push(retired);
    }

    /// Drops what the frame retired when it was last recorded: its previous submission, and so
    /// every earlier one, has completed.
    pub(crate) fn release_retired(&mut self) {
        self.retired.clear();
    }

    /// Writes the frame's copy of the light table and views (allocated the first time).
    pub(crate) fn write_light_tables(&mut self, table: &[GpuLight], views: &[GpuLightView]) -> Result<()> {
        let uniform = vk::BufferUsageFlags::UNIFORM_BUFFER;
        let (table, views) = (full_table(table, MAX_LIGHTS), full_table(views, MAX_LIGHT_VIEWS));
        match &mut self.light_tables {
            Some([lights, view_buffer]) => {
                lights.write(&table)?;
                view_buffer.write(&views)?;
            }
            None => {
                let lights = Buffer::with_data(&self.gpu, "lights", &table, uniform)?;
                let view_buffer = Buffer::with_data(&self.gpu, "light views", &views, uniform)?;
                self.light_tables = Some([lights, view_buffer]);
            }
        }
        Ok(())
    }

    /// Writes the frame's copy of the dynamic objects' deformed vertices (allocated, or grown,
    /// the first time they need more room), which the frame then copies to their vertex buffer.
    pub(crate) fn stage_deformed_vertices(&mut self, vertices: &[Vertex]) -> Result<()> {
        let bytes = size_of_val(vertices) as u64;
        match &mut self.deformed_vertices {
            Some(staging) if staging.size >= bytes => staging.write(vertices),
            _ => {
                let usage = vk::BufferUsageFlags::TRANSFER_SRC;
                self.deformed_vertices = Some(Buffer::with_data(&self.gpu, "deformed vertices", vertices, usage)?);
                Ok(())
            }
        }
    }

    /// The frame's light tables with `maps`, for the passes that read them.
    pub(crate) fn light_buffers<'a>(&'a self, maps: &'a LightMaps) -> LightBuffers<'a> {
        let [lights, views] = self.light_tables.as_ref().expect("written by the frame that reads light maps");
        LightBuffers { lights, views, maps }
    }

    /// Writes this frame's constants, and the cone layouts when the cone count or interleaving
    /// changed; the GPU must be done with the last submission that read them.
    pub(crate) fn write_constants(&mut self, constants: &FrameConstants) -> Result<()> {
        self.constants.write(std::slice::from_ref(constants))?;
        let layout = (constants.cone_count, constants.cone_flags & FRAME_CONE_INTERLEAVED != 0);
        if self.cone_layout != layout {
            self.cones.write(&gpu_cones(layout.0, layout.1)?)?;
            self.cone_layout = layout;
        }
        Ok(())
    }

    /// GPU memory of the frame's images.
    pub fn bytes(&self) -> u64 {
        let images = [&self.direct, &self.diffuse, &self.interleaved, &self.specular, &self.linear, &self.display];
        let history = self.temporal.iter().flat_map(|h| &h.sets).map(|set| set.diffuse.bytes() + set.surface.bytes());
        self.gbuffer.as_ref().map_or(0, GBuffer::bytes)
            + images.iter().filter_map(|i| i.as_ref()).map(|i| i.bytes()).sum::<u64>()
            + history.sum::<u64>()
            + self.exposure.as_ref().map_or(0, ExposureTargets::bytes)
    }

    /// The exposure the last frame measured, with auto exposure on (after the frame completed).
    pub fn exposure_reading(&self) -> Result<Option<ExposureReading>> {
        let Some(exposure) = &self.exposure else { return Ok(None) };
        Ok(exposure.reading.download::<ExposureReading>()?.first().copied())
    }

    /// The linear output read back (RGBA, rows top to bottom); after the frame completed.
    pub fn read_linear(&self) -> Result<Vec<[f32; 4]>> {
        self.linear.as_ref().map_or(Ok(Vec::new()), |image| image.download())
    }

    /// The display output read back (RGBA8, rows top to bottom); after the frame completed.
    pub fn read_display(&self) -> Result<Vec<[u8; 4]>> {
        self.display.as_ref().map_or(Ok(Vec::new()), |image| image.download())
    }
}
