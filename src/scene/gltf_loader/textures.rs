//! The textures materials use: numbered in order of first use, decoded in parallel (PNG, JPEG,
//! KTX2, Basis Universal in KTX2), each with its sampler's wrap modes. A texture's image is its
//! `KHR_texture_basisu` one where it names one (preferred over the fallback `source`, as the
//! extension asks of readers that decode it), else its `source`.

use std::collections::HashMap;
use std::sync::Arc;

use super::Loader;
use super::ktx2_image::{KTX2_MAGIC, decode_ktx2};
use crate::error::Result;
use crate::scene::{ColorSpace, Texture, Wrap};

/// glTF textures that materials use, numbered in order of first use; a texture used both as
/// colour and as data is two textures.
#[derive(Default)]
pub(super) struct TextureTable {
    by_use: HashMap<(usize, ColorSpace), usize>,
    used: Vec<(usize, ColorSpace)>,
}

impl TextureTable {
    pub(super) fn use_texture(&mut self, texture: &gltf::Texture, color_space: ColorSpace) -> usize {
        *self.by_use.entry((texture.index(), color_space)).or_insert_with(|| {
            self.used.push((texture.index(), color_space));
            self.used.len() - 1
        })
    }

    /// Decodes the images behind the used textures, in parallel, each image once. An image that
    /// cannot be read or decoded is a warning: its textures are left out, and the returned
    /// table (per used texture, its index among those kept) tells the materials, which then
    /// take their factors alone.
    pub(super) fn decode(
        &self,
        loader: &Loader,
        document: &gltf::Document,
        buffers: &[Vec<u8>],
        warnings: &mut Vec<String>,
    ) -> (Vec<Texture>, Vec<Option<usize>>) {
        let gltf_textures: Vec<gltf::Texture> = document.textures().collect();
        let images: Vec<gltf::Image> = document.images().collect();
        let shown: Vec<Option<usize>> = self
            .used
            .iter()
            .map(|&(t, _)| {
                let shown = image_of(&gltf_textures[t], images.len());
                if let Err(why) = &shown {
                    let texture = &gltf_textures[t];
                    let element = format!("texture {t} '{}'", texture.name().unwrap_or(""));
                    warnings.push(format!(
                        "{}: the materials that use it take their factors alone",
                        loader.error(element, why.clone())
                    ));
                }
                shown.ok()
            })
            .collect();
        let mut image_indices: Vec<usize> = shown.iter().flatten().copied().collect();
        image_indices.sort_unstable();
        image_indices.dedup();
        let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
        let decoded: Vec<Result<(usize, DecodedImage)>> = std::thread::scope(|scope| {
            let chunks: Vec<Vec<usize>> =
                (0..workers).map(|w| image_indices.iter().copied().skip(w).step_by(workers).collect()).collect();
            let handles: Vec<_> = chunks
                .into_iter()
                .map(|chunk| {
                    let images = &images;
                    scope.spawn(move || {
                        chunk
                            .into_iter()
                            .map(|i| loader.decode_image(&images[i], buffers).map(|d| (i, d)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap_or_else(|_| vec![Err(loader.error("image", "decoder panicked"))]))
                .collect()
        });
        let mut by_image = HashMap::new();
        for result in decoded {
            match result {
                Ok((index, image)) => {
                    by_image.insert(index, image);
                }
                Err(error) => warnings.push(format!("{error}: the materials that use it take their factors alone")),
            }
        }
        let mut kept = Vec::with_capacity(self.used.len());
        let mut textures = Vec::new();
        for (&(t, color_space), shown) in self.used.iter().zip(&shown) {
            let texture = &gltf_textures[t];
            let Some(image) = shown.and_then(|i| by_image.get(&i)) else {
                kept.push(None);
                continue;
            };
            kept.push(Some(textures.len()));
            textures.push({
                let sampler = texture.sampler();
                let wrap = |mode: gltf::texture::WrappingMode| match mode {
                    gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
                    gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
                    gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
                };
                Texture {
                    name: texture.name().or(shown.and_then(|i| images[i].name())).unwrap_or("").to_owned(),
                    width: image.width,
                    height: image.height,
                    rgba8: image.rgba8.clone(),
                    color_space,
                    wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())],
                    linear_filter: sampler.mag_filter() != Some(gltf::texture::MagFilter::Nearest),
                }
            });
        }
        (textures, kept)
    }
}

/// The image `texture` shows (see the module documentation), or why it has none voxgi reads.
fn image_of(texture: &gltf::Texture, image_count: usize) -> std::result::Result<usize, String> {
    let extensions = texture.extensions();
    match extensions.and_then(|e| e.get("KHR_texture_basisu")).map(|basisu| basisu.get("source")) {
        Some(Some(source)) => match source.as_u64().and_then(|i| usize::try_from(i).ok()) {
            Some(index) if index < image_count => Ok(index),
            _ => Err(format!("KHR_texture_basisu names image {source} of the file's {image_count}")),
        },
        Some(None) => Err("KHR_texture_basisu names no source".into()),
        None => texture.source().map(|image| image.index()).ok_or_else(|| {
            let named: Vec<&str> = extensions.into_iter().flat_map(|e| e.keys().map(String::as_str)).collect();
            format!(
                "has no image voxgi reads (its images: {})",
                if named.is_empty() { "none".into() } else { named.join(", ") }
            )
        }),
    }
}

struct DecodedImage {
    width: u32,
    height: u32,
    rgba8: Arc<Vec<u8>>,
}

impl Loader {
    fn decode_image(&self, image: &gltf::Image, buffers: &[Vec<u8>]) -> Result<DecodedImage> {
        let uri = match image.source() {
            gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => format!(" ({uri})"),
            _ => String::new(),
        };
        let element = format!("image {} '{}'{uri}", image.index(), image.name().unwrap_or(""));
        let encoded = match image.source() {
            gltf::image::Source::View { view, .. } => {
                let data = &buffers[view.buffer().index()];
                data.get(view.offset()..view.offset() + view.length())
                    .ok_or_else(|| self.error(&element, "bufferView runs past the end of its buffer"))?
                    .to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => self.read_uri(uri, &element)?,
        };
        if encoded.starts_with(&KTX2_MAGIC) {
            let image = decode_ktx2(&encoded).map_err(|why| self.error(&element, format!("a KTX2 image, {why}")))?;
            return Ok(DecodedImage { width: image.width, height: image.height, rgba8: Arc::new(image.rgba8) });
        }
        let decoded =
            image::load_from_memory(&encoded).map_err(|e| self.error(&element, format!("cannot decode: {e}")))?;
        let rgba = decoded.to_rgba8();
        Ok(DecodedImage { width: rgba.width(), height: rgba.height(), rgba8: Arc::new(rgba.into_raw()) })
    }
}
