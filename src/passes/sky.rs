//! The sky map on the GPU ([`crate::scene::Sky`]): its whole mip chain uploaded once as an
//! RGBA16F equirectangular texture, sampled by the cone passes (`glsl/sky.glsl`) where a cone
//! leaves the volume with transmittance left, and by the composite behind the final image.
//!
//! Texels are stored divided by the map's brightest component, so every value lies in [0, 1],
//! where half floats keep 11 significant bits down to 6e-5 of the brightest (an HDR sky's dim
//! texels below that lose precision, not range); the frame constants carry that scale times
//! the sky's intensity back ([`SkyTexture::radiance_scale`]).

use std::sync::Arc;

use ash::vk;

use crate::error::{Result, VkResultExt};
use crate::scene::{Sky, SkyMap};
use crate::vk::{Gpu, Image};

/// The sky texture's format: filterable on every Vulkan device.
pub const SKY_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// A sky map on the GPU with its sampler (trilinear, wrapping in u and clamped in v).
pub struct SkyTexture {
    gpu: Arc<Gpu>,
    /// The mip chain, in SHADER_READ_ONLY_OPTIMAL.
    pub image: Image,
    /// Trilinear over the mip chain.
    pub sampler: vk::Sampler,
    /// The map it holds, to tell whether a frame's sky is the same.
    map: Arc<SkyMap>,
    /// What each stored texel is multiplied by to get the map's radiance.
    texel_scale: f32,
}

impl SkyTexture {
    /// Uploads `sky`'s map with its mip chain (one submission, waited for).
    pub fn new(gpu: &Arc<Gpu>, sky: &Sky) -> Result<Self> {
        let map = sky.map.clone();
        let brightest = map.brightest();
        let texel_scale = if brightest > 0.0 { brightest } else { 1.0 };
        let top = &map.levels[0];
        let extent = vk::Extent3D { width: top.width, height: top.height, depth: 1 };
        let levels = map.levels.len() as u32;
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
        let image = Image::new(gpu, &map.name, vk::ImageType::TYPE_2D, extent, SKY_FORMAT, levels, usage)?;
        let texels: Vec<Vec<[half::f16; 4]>> = map
            .levels
            .iter()
            .map(|level| {
                let stored = |t: &[f32; 3]| {
                    let [r, g, b] = t.map(|c| half::f16::from_f32(c / texel_scale));
                    [r, g, b, half::f16::ONE]
                };
                level.texels.iter().map(stored).collect()
            })
            .collect();
        image.upload_levels(&texels)?;
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::REPEAT)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(levels as f32);
        // SAFETY: valid device and create info.
        let sampler = unsafe { gpu.device.create_sampler(&info, None) }.vk("vkCreateSampler")?;
        Ok(Self { gpu: gpu.clone(), image, sampler, map, texel_scale })
    }

    /// Whether this texture holds `sky`'s map (its intensity aside).
    pub fn holds(&self, sky: &Sky) -> bool {
        Arc::ptr_eq(&self.map, &sky.map) || *self.map == *sky.map
    }

    /// What the shaders multiply a sampled texel by to get `sky`'s radiance.
    pub fn radiance_scale(&self, sky: &Sky) -> f32 {
        self.texel_scale * sky.intensity
    }

    /// GPU memory of the mip chain.
    pub fn bytes(&self) -> u64 {
        self.image.bytes()
    }
}

impl Drop for SkyTexture {
    fn drop(&mut self) {
        // SAFETY: the lighting state that owns it is dropped only after the GPU is done with it.
        unsafe { self.gpu.device.destroy_sampler(self.sampler, None) };
    }
}
