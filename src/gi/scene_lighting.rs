//! The lights-dependent state of one scene, apart from its static structure
//! ([`crate::gi::VoxelScene`], which a frame only reads): the light maps and tables, the radiance
//! storage of the structure and of the dynamic objects with its accumulators, the injection
//! statistics, the sky map, and what they hold (which lights, which placement of the dynamic objects). A frame
//! ([`crate::gi::GiRenderer::record_frame`]) brings it up to date when the lights, the settings
//! or the dynamic objects changed and reuses it otherwise.

use crate::error::Result;
use crate::gi::frame::FrameConstants;
use crate::gi::lighting::Lighting;
use crate::passes::inject::InjectStats;
use crate::passes::radiance::{DenseRadiance, RadianceStorage};
use crate::passes::sky::SkyTexture;
use crate::scene::{Light, Sky};
use crate::vk::Buffer;

/// A scene's light maps and radiance; one per [`crate::gi::VoxelScene`] that frames render.
/// Empty until a frame needs them: [`SceneLighting::default`].
#[derive(Default)]
pub struct SceneLighting {
    /// The lights' shadow and light-view maps with their tables.
    pub(crate) maps: Option<Lighting>,
    /// The static structure's radiance.
    pub(crate) radiance: Option<RadianceStorage>,
    /// The dynamic objects' radiance.
    pub(crate) dynamic_radiance: Option<DenseRadiance>,
    /// The lights the radiance was injected from; `None` until it was.
    pub(crate) radiance_lights: Option<Vec<Light>>,
    /// The injection's counters (texels outside the volume, texels whose voxel is empty).
    pub(crate) inject_stats: Option<Buffer>,
    /// The sky's map on the GPU, once a frame gathered a sky.
    pub(crate) sky: Option<SkyTexture>,
    /// The placement of the dynamic objects their voxels were last rebuilt for
    /// ([`crate::gi::DynamicVoxels::placement`]); `None` before the first.
    pub(crate) voxelized_placement: Option<u64>,
    /// What the radiance's bounces were last gathered with and how many are done; `None` with
    /// one bounce.
    pub(crate) bounced: Option<Bounced>,
}

/// The bounces the static structure's radiance holds.
#[derive(Clone, Debug)]
pub(crate) struct Bounced {
    /// What they were gathered with.
    pub(crate) key: BounceKey,
    /// Bounces done (1: the direct light alone), at most `key`'s count.
    pub(crate) done: u32,
}

/// What light bounced between the voxels depends on beyond the direct light: the count, the
/// cones that gather it (the frame constants they read) and the sky they see.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BounceKey {
    bounces: u32,
    /// Cone count, offset, step, maximum distance, flags, sky and radiance scales (bits).
    cones: [u32; 7],
    sky: Option<Sky>,
}

impl BounceKey {
    pub(crate) fn new(bounces: u32, constants: &FrameConstants, sky: Option<&Sky>) -> Self {
        let c = constants;
        let cones = [
            c.cone_count,
            c.cone_offset.to_bits(),
            c.step_fraction.to_bits(),
            c.max_distance.to_bits(),
            c.cone_flags,
            c.sky_scale.to_bits(),
            c.radiance_scale.to_bits(),
        ];
        Self { bounces, cones, sky: sky.cloned() }
    }
}

impl SceneLighting {
    /// GPU memory of the radiance storage (the dynamic objects' included), the light maps and
    /// the sky map (0 until a frame needed them).
    pub fn bytes(&self) -> u64 {
        self.radiance.as_ref().map_or(0, RadianceStorage::bytes)
            + self.sky.as_ref().map_or(0, SkyTexture::bytes)
            + self.dynamic_radiance.as_ref().map_or(0, DenseRadiance::bytes)
            + self.maps.as_ref().map_or(0, |l| l.maps.bytes())
    }

    /// Forgets the light maps and the injected radiance, so the next frame renders and injects
    /// them again (for a scene whose geometry the caller changed, and for timing those passes).
    pub fn invalidate(&mut self) {
        if let Some(maps) = &mut self.maps {
            maps.maps_rendered = false;
        }
        if let Some(radiance) = &mut self.radiance {
            radiance.accumulators_mut().injected.fill(0);
        }
        self.radiance_lights = None;
    }

    /// The light maps and light table, once a frame needed them.
    pub fn maps(&self) -> Option<&Lighting> {
        self.maps.as_ref()
    }

    /// The static structure's radiance storage, once a frame needed it.
    pub fn radiance(&self) -> Option<&RadianceStorage> {
        self.radiance.as_ref()
    }

    /// Whether a sky map has been uploaded (only frames that gather light from a sky do).
    pub fn has_sky(&self) -> bool {
        self.sky.is_some()
    }

    /// Whether radiance storage has been allocated (only frames that need radiance do).
    pub fn has_radiance(&self) -> bool {
        self.radiance.is_some()
    }

    /// The counters of the last radiance update, after its frame completed.
    pub fn inject_stats(&self) -> Result<Option<InjectStats>> {
        match &self.inject_stats {
            Some(buffer) => Ok(buffer.read::<InjectStats>()?.first().copied()),
            None => Ok(None),
        }
    }
}
