//! glTF 2.0 → [`Scene`]. Every failure names the file and the element; what is sensible to skip
//! (points and lines, unusable normals) is skipped and listed in `Scene::warnings`.
//!
//! Extensions read: `KHR_lights_punctual`, `KHR_materials_emissive_strength`,
//! `KHR_texture_transform` and `KHR_texture_basisu`. A vertex keeps one set of texture coordinates, the base colour
//! texture's, moved by that texture's transform when it has one (which may also pick the set);
//! a material's other textures are sampled with the same coordinates. Sparse accessors are read
//! (from zeros where they have no bufferView), their indices checked to rise and stay in range.
//! A file that requires any other extension (Draco mesh compression, say) is refused with that
//! extension's name.
//! Images are PNG, JPEG or KTX2 ([`ktx2_image`]: uncompressed 8-bit formats, raw or
//! Zstandard-supercompressed, and Basis Universal, ETC1S or UASTC, transcoded).
//! Morph targets are blended at load by the mesh's weights (or by a node's own, which gives that
//! node a copy of the mesh); a node whose weights an animation drives keeps its mesh posable
//! ([`crate::scene::Morph`]). A skinned mesh is posed at load by its joints at their rest
//! transforms, in world space (its own node's transform ignored, as glTF requires), and keeps
//! its binding ([`crate::scene::Skin`]). [`Scene::posed`] poses both at a time of an animation,
//! and the GI's dynamic objects that deform are posed so every time they move.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{Mat4, Quat, Vec3, Vec4};
use gltf::mesh::Mode;

use super::animation::rest_world_transforms;
use super::{
    AlphaMode, AnimatedProperty, Animation, Camera, Channel, ColorSpace, Instance, Interpolation, Light, LightKind,
    Material, Mesh, Primitive, Scene, SceneNode, Vertex, WeightsChannel,
};
use crate::error::{Error, Result};

mod deform;
mod ktx2_image;
mod textures;

use textures::TextureTable;

/// Every node's name, parent and rest transform (translation, rotation, scale).
fn nodes(document: &gltf::Document) -> Vec<SceneNode> {
    let mut parents = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            parents[child.index()] = Some(node.index());
        }
    }
    document
        .nodes()
        .map(|node| {
            let (translation, rotation, scale) = node.transform().decomposed();
            SceneNode {
                name: node.name().unwrap_or("").to_owned(),
                parent: parents[node.index()],
                translation: Vec3::from(translation),
                rotation: Quat::from_array(rotation),
                scale: Vec3::from(scale),
            }
        })
        .collect()
}

fn interpolation_of(interpolation: gltf::animation::Interpolation) -> Interpolation {
    match interpolation {
        gltf::animation::Interpolation::Step => Interpolation::Step,
        gltf::animation::Interpolation::Linear => Interpolation::Linear,
        gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
    }
}

/// Whether a primitive's mode draws triangles (the loader skips points and lines).
fn has_triangles(mode: Mode) -> bool {
    matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan)
}

/// A `KHR_texture_transform`: texture coordinates scaled, rotated by `rotation` radians about
/// the origin (u towards v: counter-clockwise in the texture's space, whose v runs down), then
/// offset, as the extension's matrix translation · rotation · scale does.
struct UvTransform {
    offset: [f32; 2],
    rotation: f32,
    scale: [f32; 2],
}

impl UvTransform {
    fn of(transform: &gltf::texture::TextureTransform) -> Self {
        Self { offset: transform.offset(), rotation: transform.rotation(), scale: transform.scale() }
    }

    fn apply(&self, [u, v]: [f32; 2]) -> [f32; 2] {
        let (sin, cos) = self.rotation.sin_cos();
        let (x, y) = (u * self.scale[0], v * self.scale[1]);
        [cos * x + sin * y + self.offset[0], -sin * x + cos * y + self.offset[1]]
    }
}

/// The first four bytes of a binary glTF.
const GLB_MAGIC: &[u8; 4] = b"glTF";

/// The UTF-8 byte-order mark some editors put before a JSON glTF's `{`.
const UTF8_BOM: &[u8; 3] = b"\xef\xbb\xbf";

/// Bytes of a file that is not glTF shown in the error (escaped): enough to recognise it.
const FILE_START_SHOWN: usize = 24;

/// The document's JSON (a .glb's JSON chunk) as a plain value, read without the glTF 2.0
/// schema: what the schema's validation would report less clearly is read from it.
fn raw_json(bytes: &[u8]) -> Option<gltf::json::Value> {
    let json = if bytes.starts_with(GLB_MAGIC) {
        gltf::Glb::from_slice(bytes).ok()?.json
    } else {
        std::borrow::Cow::Borrowed(bytes)
    };
    gltf::json::deserialize::from_slice(&json).ok()
}

/// `asset.version` of a document the glTF 2.0 parser refused, if it has one (glTF 1.0 files
/// also wrote it as a number).
fn asset_version(json: &gltf::json::Value) -> Option<String> {
    let version = json.get("asset")?.get("version")?;
    match version.as_str() {
        Some(text) => Some(text.to_owned()),
        None => version.as_f64().map(|number| format!("{number:.1}")),
    }
}

/// The extensions the loader reads (a file may require them).
const READ_EXTENSIONS: [&str; 4] =
    ["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_texture_transform", "KHR_texture_basisu"];

/// The first of a document's `extensionsRequired` that the loader does not read. The schema's
/// validation reports it too, but after an error for every element the extension stores
/// elsewhere (a Draco-compressed accessor has no bufferView); and the parser lets through
/// texture extensions (EXT_texture_webp) it leaves to its user.
fn unread_required_extension<'a>(required: impl IntoIterator<Item = &'a str>) -> Option<String> {
    required.into_iter().find(|name| !READ_EXTENSIONS.contains(name)).map(str::to_owned)
}

/// A document's `extensionsRequired`, read without the schema.
fn raw_required_extensions(json: &gltf::json::Value) -> Vec<&str> {
    let required = json.get("extensionsRequired").and_then(|r| r.as_array());
    required.into_iter().flatten().filter_map(|name| name.as_str()).collect()
}

/// Node hierarchies deeper than this are treated as cyclic: glTF forbids cycles, and a corrupt
/// file must not recurse without end.
const MAX_NODE_DEPTH: usize = 512;

/// Loads a `.gltf` (with external or embedded buffers) or `.glb` file.
pub fn load_gltf(path: &Path) -> Result<Scene> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { file: path.to_owned(), source })?;
    load_gltf_slice(&bytes, path)
}

/// Loads glTF from memory; relative URIs resolve next to `path`, which also names the scene in
/// errors.
pub fn load_gltf_slice(bytes: &[u8], path: &Path) -> Result<Scene> {
    let loader = Loader { file: path.to_owned(), base: path.parent().map(Path::to_owned).unwrap_or_default() };
    // The gltf crate's validation indexes some arrays unchecked and panics on a few malformed
    // documents (found by tests/fuzz_loader.rs); a file must give an error, never a panic.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| loader.load(bytes))).unwrap_or_else(|payload| {
        let reason = panic_reason(payload.as_ref());
        Err(Error::scene(path, "document", format!("is malformed (the glTF parser failed: {reason})")))
    })
}

/// The message a caught panic carried (empty if it carried none).
fn panic_reason(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_default()
}

struct Loader {
    file: PathBuf,
    base: PathBuf,
}

impl Loader {
    fn error(&self, element: impl Into<String>, message: impl Into<String>) -> Error {
        Error::scene(&self.file, element, message)
    }

    fn load(&self, bytes: &[u8]) -> Result<Scene> {
        // glTF's JSON has no byte-order mark, but some editors write one: it is skipped.
        let bytes = bytes.strip_prefix(UTF8_BOM).unwrap_or(bytes);
        self.check_container(bytes)?;
        let parsed = gltf::Gltf::from_slice(bytes);
        // A document of another glTF version fails or passes the 2.0 parser by chance: its
        // asset.version says why either way.
        let raw = if parsed.is_err() { raw_json(bytes) } else { None };
        let version = match &parsed {
            Ok(gltf) => Some(gltf.document.as_json().asset.version.clone()),
            Err(_) => raw.as_ref().and_then(asset_version),
        };
        if let Some(version) = version.filter(|v| !v.starts_with("2.")) {
            return Err(self.error(
                "asset.version",
                format!("is \"{version}\": glTF {version} is not supported (voxgi reads glTF 2.0)"),
            ));
        }
        let unread = match (&parsed, &raw) {
            (Ok(gltf), _) => unread_required_extension(gltf.document.extensions_required()),
            (Err(_), Some(raw)) => unread_required_extension(raw_required_extensions(raw)),
            (Err(_), None) => None,
        };
        if let Some(extension) = unread {
            let read = READ_EXTENSIONS.join(", ");
            return Err(self.error(
                "extensionsRequired",
                format!("names {extension}, which voxgi does not read (it reads {read})"),
            ));
        }
        let gltf = parsed.map_err(|e| self.error("document", e.to_string()))?;
        let document = &gltf.document;
        let buffers = document
            .buffers()
            .map(|buffer| self.load_buffer(&buffer, gltf.blob.as_deref()))
            .collect::<Result<Vec<_>>>()?;

        let mut warnings = Vec::new();
        let mut textures = TextureTable::default();
        let mut materials =
            document.materials().map(|material| self.material(&material, &mut textures)).collect::<Result<Vec<_>>>()?;
        let default_material = materials.len();
        // glTF's default material is a rough metal.
        materials.push(Material { name: "glTF default".into(), metallic: 1.0, ..Default::default() });

        let mut meshes = document
            .meshes()
            .map(|mesh| self.mesh(&mesh, &buffers, default_material, mesh.weights().unwrap_or(&[]), &mut warnings))
            .collect::<Result<Vec<_>>>()?;
        let mut placed = Placed::default();
        let nodes = nodes(document);
        let rest = rest_world_transforms(&nodes);
        let (mut skins, mut morphs) = (Vec::new(), Vec::new());
        // Nodes whose morph weights an animation drives.
        let weighted: Vec<usize> = document
            .animations()
            .flat_map(|animation| animation.channels().collect::<Vec<_>>())
            .filter(|channel| channel.target().property() == gltf::animation::Property::MorphTargetWeights)
            .map(|channel| channel.target().node().index())
            .collect();
        for node in document.nodes() {
            let Some(mesh) = node.mesh() else { continue };
            // A node's own morph weights replace its mesh's: it gets a copy blended by them, as
            // does one whose weights are animated, or that is skinned.
            let own_weights = node.weights().filter(|&weights| mesh.weights() != Some(weights));
            let animated = weighted.contains(&node.index());
            if own_weights.is_none() && !animated && node.skin().is_none() {
                continue;
            }
            if animated {
                morphs.push(self.morph_binding(&node, &mesh, &buffers, (default_material, meshes.len()))?);
            }
            let mut copy = match own_weights {
                Some(weights) => self.mesh(&mesh, &buffers, default_material, weights, &mut warnings)?,
                None => meshes[mesh.index()].clone(),
            };
            copy.name = format!("{} (node {})", copy.name, node.index());
            if let Some(skin) = node.skin() {
                skins.push(self.pose_skin(&skin, (&mesh, meshes.len()), &buffers, &rest, &mut copy)?);
            }
            let skinned = node.skin().is_some();
            placed.own_meshes.insert(node.index(), OwnMesh { mesh: meshes.len(), skinned });
            meshes.push(copy);
        }

        let roots: Vec<gltf::Node> = match document.default_scene().or_else(|| document.scenes().next()) {
            Some(scene) => scene.nodes().collect(),
            None => {
                // No scene: every node that is nobody's child is a root.
                let children: Vec<usize> = document.nodes().flat_map(|n| n.children().map(|c| c.index())).collect();
                document.nodes().filter(|n| !children.contains(&n.index())).collect()
            }
        };
        for root in roots {
            self.place(&root, Mat4::IDENTITY, 0, &mut placed)?;
        }
        placed.cameras.sort_by_key(|(index, _)| *index);

        let (textures, kept) = textures.decode(self, document, &buffers, &mut warnings);
        for material in &mut materials {
            for slot in [
                &mut material.base_color_texture,
                &mut material.emissive_texture,
                &mut material.metallic_roughness_texture,
            ] {
                *slot = slot.and_then(|used| kept[used]);
            }
        }
        let name = self.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let animations = document
            .animations()
            .map(|animation| self.animation(&animation, &buffers, nodes.len()))
            .collect::<Result<Vec<_>>>()?;
        Ok(Scene {
            name,
            meshes,
            instances: placed.instances,
            nodes,
            animations,
            skins,
            morphs,
            materials,
            textures,
            lights: placed.lights,
            cameras: placed.cameras.into_iter().map(|(_, camera)| camera).collect(),
            warnings,
        })
    }

    /// Refuses what is not a glTF container by its first bytes: a binary glTF is "glTF", its
    /// version (2) and its length (at most the file's); a JSON glTF opens with `{` (after white
    /// space); anything else (an HTML page saved as .glb, an image) is named with the text it
    /// starts with.
    fn check_container(&self, bytes: &[u8]) -> Result<()> {
        if let Some(header) = bytes.strip_prefix(GLB_MAGIC) {
            let word = |at: usize| header.get(at..at + 4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]));
            let (Some(version), Some(length)) = (word(0), word(4)) else {
                let message = format!("is a truncated .glb: {} bytes, less than its 12-byte header", bytes.len());
                return Err(self.error("file", message));
            };
            if version != 2 {
                return Err(self.error("file", format!("is binary glTF version {version}: voxgi reads glTF 2.0")));
            }
            if length as usize > bytes.len() {
                let message =
                    format!("is a truncated .glb: its header says {length} bytes, the file has {}", bytes.len());
                return Err(self.error("file", message));
            }
            return Ok(());
        }
        let text = bytes.trim_ascii_start();
        if text.starts_with(b"{") {
            return Ok(());
        }
        let start: String = text.iter().take(FILE_START_SHOWN).flat_map(|b| b.escape_ascii()).map(char::from).collect();
        const HTML_OPENINGS: [&[u8]; 2] = [b"<!doctype html", b"<html"];
        let opens = |opening: &[u8]| text.get(..opening.len()).is_some_and(|start| start.eq_ignore_ascii_case(opening));
        let what = if HTML_OPENINGS.iter().any(|opening| opens(opening)) {
            "an HTML page, not a glTF file"
        } else if text.is_empty() {
            return Err(self.error("file", "is empty: not a glTF file"));
        } else {
            "not a glTF file"
        };
        Err(self.error("file", format!("is {what}: it starts with \"{start}\"")))
    }

    fn load_buffer(&self, buffer: &gltf::Buffer, blob: Option<&[u8]>) -> Result<Vec<u8>> {
        let element = format!("buffer {}", buffer.index());
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => {
                blob.ok_or_else(|| self.error(&element, "refers to the GLB binary chunk, which is missing"))?.to_vec()
            }
            gltf::buffer::Source::Uri(uri) => self.read_uri(uri, &element)?,
        };
        if data.len() < buffer.length() {
            return Err(self.error(
                element,
                format!("holds {} bytes but the document declares byteLength {}", data.len(), buffer.length()),
            ));
        }
        Ok(data)
    }

    fn read_uri(&self, uri: &str, element: &str) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let (header, payload) =
                rest.split_once(',').ok_or_else(|| self.error(element, "data URI without a ',' separator"))?;
            if !header.ends_with(";base64") {
                return Err(self.error(element, "data URI is not base64-encoded"));
            }
            return base64::engine::general_purpose::STANDARD
                .decode(payload)
                .map_err(|e| self.error(element, format!("data URI is not valid base64: {e}")));
        }
        let path = self.base.join(percent_decode(uri));
        std::fs::read(&path).map_err(|e| self.error(element, format!("cannot read '{}': {e}", path.display())))
    }

    fn material(&self, material: &gltf::Material, textures: &mut TextureTable) -> Result<Material> {
        let pbr = material.pbr_metallic_roughness();
        let strength = material.emissive_strength().unwrap_or(1.0);
        let result = Material {
            name: material.name().unwrap_or("").to_owned(),
            base_color: Vec4::from(pbr.base_color_factor()),
            base_color_texture: pbr
                .base_color_texture()
                .map(|info| textures.use_texture(&info.texture(), ColorSpace::Srgb)),
            emissive: Vec3::from(material.emissive_factor()) * strength,
            emissive_texture: material
                .emissive_texture()
                .map(|info| textures.use_texture(&info.texture(), ColorSpace::Srgb)),
            metallic: pbr.metallic_factor(),
            roughness: pbr.roughness_factor(),
            metallic_roughness_texture: pbr
                .metallic_roughness_texture()
                .map(|info| textures.use_texture(&info.texture(), ColorSpace::Linear)),
            alpha_mode: match material.alpha_mode() {
                gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
                gltf::material::AlphaMode::Mask => AlphaMode::Mask,
                gltf::material::AlphaMode::Blend => AlphaMode::Blend,
            },
            alpha_cutoff: material.alpha_cutoff().unwrap_or(0.5),
            double_sided: material.double_sided(),
        };
        let element = format!("material {} '{}'", material.index().unwrap_or(0), result.name);
        let factors = [result.alpha_cutoff, result.metallic, result.roughness];
        if !result.base_color.is_finite() || !result.emissive.is_finite() || !factors.iter().all(|f| f.is_finite()) {
            return Err(self.error(element, "has a non-finite factor"));
        }
        Ok(result)
    }

    /// A mesh, its morph targets blended by `weights` (the mesh's own, or those of a node that
    /// sets other weights; none: every target at 0).
    fn mesh(
        &self,
        mesh: &gltf::Mesh,
        buffers: &[Vec<u8>],
        default_material: usize,
        weights: &[f32],
        warnings: &mut Vec<String>,
    ) -> Result<Mesh> {
        let name = mesh.name().unwrap_or("").to_owned();
        let mut primitives = Vec::new();
        for primitive in mesh.primitives() {
            let element = format!("mesh {} '{}' primitive {}", mesh.index(), name, primitive.index());
            if !has_triangles(primitive.mode()) {
                let mode = primitive.mode();
                warnings.push(format!("{}: {element}: skipped, mode {mode:?} has no triangles", self.file.display()));
                continue;
            }
            primitives.push(self.primitive(&primitive, buffers, (default_material, weights), &element, warnings)?);
        }
        Ok(Mesh { name, primitives })
    }

    /// Checks that what the reader will slice lies inside the buffers: the accessor's elements
    /// in its bufferView and, for a sparse accessor, its indices and values in theirs (a sparse
    /// accessor without a bufferView starts from zeros).
    fn check_accessor(&self, accessor: &gltf::Accessor, buffers: &[Vec<u8>], element: &str) -> Result<()> {
        let element = format!("{element}: accessor {}", accessor.index());
        let sparse = accessor.sparse();
        match accessor.view() {
            Some(view) => {
                self.check_elements(buffers, &element, &view, (accessor.offset(), accessor.size()), accessor.count())?
            }
            None if sparse.is_none() => return Err(self.error(element, "has no bufferView")),
            None => {}
        }
        if let Some(sparse) = sparse {
            let element = format!("{element}: sparse");
            if sparse.count() == 0 || sparse.count() > accessor.count() {
                let message = format!("replaces {} of the accessor's {} elements", sparse.count(), accessor.count());
                return Err(self.error(element, format!("{message}: from 1 to all of them")));
            }
            let (indices, values) = (sparse.indices(), sparse.values());
            let index = (indices.offset(), indices.index_type().size());
            self.check_elements(buffers, &format!("{element} indices"), &indices.view(), index, sparse.count())?;
            let value = (values.offset(), accessor.size());
            self.check_elements(buffers, &format!("{element} values"), &values.view(), value, sparse.count())?;
            // The reader substitutes values while the indices rise in step with the elements:
            // indices that fall back or run past the end would be dropped without a word.
            let view = indices.view();
            let data = &buffers[view.buffer().index()][view.offset()..view.offset() + view.length()];
            let stride = view.stride().unwrap_or(index.1);
            let mut previous = None;
            for i in 0..sparse.count() {
                let at = index.0 + i * stride;
                let bytes = &data[at..at + index.1];
                let value = bytes.iter().rev().fold(0usize, |sum, &byte| (sum << 8) | usize::from(byte));
                if value >= accessor.count() || previous.is_some_and(|p| value <= p) {
                    let message =
                        format!("index {i} is {value}: indices must increase and lie below {}", accessor.count());
                    return Err(self.error(format!("{element} indices"), message));
                }
                previous = Some(value);
            }
        }
        Ok(())
    }

    /// Checks that `count` elements of `size` bytes from `offset` fit `view`, and `view` its
    /// buffer.
    fn check_elements(
        &self,
        buffers: &[Vec<u8>],
        element: &str,
        view: &gltf::buffer::View,
        (offset, size): (usize, usize),
        count: usize,
    ) -> Result<()> {
        let data_len = buffers[view.buffer().index()].len();
        let view_end = view.offset().checked_add(view.length());
        if view_end.is_none_or(|end| end > data_len) {
            return Err(self.error(element, format!("bufferView {} runs past the end of its buffer", view.index())));
        }
        if count > 0 {
            let stride = view.stride().unwrap_or(size);
            let needed =
                (count - 1).checked_mul(stride).and_then(|n| n.checked_add(offset)).and_then(|n| n.checked_add(size));
            if needed.is_none_or(|n| n > view.length()) {
                return Err(self.error(
                    element,
                    format!("{count} elements do not fit in bufferView {} ({} bytes)", view.index(), view.length()),
                ));
            }
        }
        Ok(())
    }

    fn primitive(
        &self,
        primitive: &gltf::Primitive,
        buffers: &[Vec<u8>],
        (default_material, weights): (usize, &[f32]),
        element: &str,
        warnings: &mut Vec<String>,
    ) -> Result<Primitive> {
        for (_, accessor) in primitive.attributes() {
            self.check_accessor(&accessor, buffers, element)?;
        }
        if let Some(indices) = primitive.indices() {
            self.check_accessor(&indices, buffers, element)?;
        }
        let reader = primitive.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
        let mut positions: Vec<[f32; 3]> =
            reader.read_positions().ok_or_else(|| self.error(element, "has no POSITION attribute"))?.collect();
        let mut normals: Vec<[f32; 3]> = reader.read_normals().map(Iterator::collect).unwrap_or_default();
        self.morph(primitive, buffers, weights, element, (&mut positions, &mut normals))?;
        if let Some(bad) = positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(self.error(element, format!("vertex {bad} has a non-finite position {:?}", positions[bad])));
        }
        // One set of texture coordinates per vertex: the base colour texture's, through its
        // KHR_texture_transform (which may pick another set).
        let base_colour = primitive.material().pbr_metallic_roughness().base_color_texture();
        let transform = base_colour.as_ref().and_then(|info| info.texture_transform());
        let tex_set = transform
            .as_ref()
            .and_then(|t| t.tex_coord())
            .or(base_colour.as_ref().map(|info| info.tex_coord()))
            .unwrap_or(0);
        let mut uvs: Vec<[f32; 2]> =
            reader.read_tex_coords(tex_set).map(|t| t.into_f32().collect()).unwrap_or_default();
        if let Some(transform) = &transform {
            let uv_transform = UvTransform::of(transform);
            for uv in &mut uvs {
                *uv = uv_transform.apply(*uv);
            }
        }
        let unusable_normals = normals.iter().filter(|n| !n.iter().all(|c| c.is_finite())).count();
        let unusable_uvs = uvs.iter().filter(|uv| !uv.iter().all(|c| c.is_finite())).count();
        if unusable_normals + unusable_uvs > 0 {
            warnings.push(format!(
                "{}: {element}: {unusable_normals} non-finite normals and {unusable_uvs} non-finite texture coordinates replaced by zero",
                self.file.display()
            ));
        }
        normals.resize(positions.len(), [0.0; 3]);
        uvs.resize(positions.len(), [0.0; 2]);
        let vertices = positions
            .iter()
            .zip(&normals)
            .zip(&uvs)
            .map(|((&position, &normal), &uv)| Vertex {
                position,
                normal: if normal.iter().all(|c| c.is_finite()) { normal } else { [0.0; 3] },
                uv: if uv.iter().all(|c| c.is_finite()) { uv } else { [0.0; 2] },
            })
            .collect::<Vec<_>>();

        let raw: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..vertices.len() as u32).collect(),
        };
        if let Some(&bad) = raw.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(self.error(element, format!("index {bad} is out of range for {} vertices", vertices.len())));
        }
        let indices = match primitive.mode() {
            Mode::TriangleStrip => (0..raw.len().saturating_sub(2))
                .flat_map(
                    |i| if i % 2 == 0 { [raw[i], raw[i + 1], raw[i + 2]] } else { [raw[i + 1], raw[i], raw[i + 2]] },
                )
                .collect(),
            Mode::TriangleFan => (1..raw.len().saturating_sub(1)).flat_map(|i| [raw[0], raw[i], raw[i + 1]]).collect(),
            _ => {
                if raw.len() % 3 != 0 {
                    warnings.push(format!(
                        "{}: {element}: {} trailing indices that form no triangle ignored",
                        self.file.display(),
                        raw.len() % 3
                    ));
                }
                let whole = raw.len() - raw.len() % 3;
                raw[..whole].to_vec()
            }
        };
        let material = primitive.material().index().unwrap_or(default_material);
        Ok(Primitive { vertices, indices, material })
    }

    fn place(&self, node: &gltf::Node, parent: Mat4, depth: usize, placed: &mut Placed) -> Result<()> {
        let element = format!("node {} '{}'", node.index(), node.name().unwrap_or(""));
        if depth > MAX_NODE_DEPTH {
            return Err(self.error(element, format!("is nested deeper than {MAX_NODE_DEPTH} levels (a cycle?)")));
        }
        let local = Mat4::from_cols_array_2d(&node.transform().matrix());
        if !local.is_finite() {
            return Err(self.error(element, "has a non-finite transform"));
        }
        let transform = parent * local;
        if let Some(mesh) = node.mesh() {
            let instance = match placed.own_meshes.get(&node.index()) {
                // A skinned mesh is placed by its joints alone (the glTF rule), in world space,
                // and is not moved with its node.
                Some(own) if own.skinned => Instance { mesh: own.mesh, transform: Mat4::IDENTITY, node: None },
                Some(own) => Instance { mesh: own.mesh, transform, node: Some(node.index()) },
                None => Instance { mesh: mesh.index(), transform, node: Some(node.index()) },
            };
            placed.instances.push(instance);
        }
        if let Some(light) = node.light() {
            placed.lights.push(self.light(&light, transform, &element)?);
        }
        if let Some(camera) = node.camera() {
            placed.cameras.push((camera.index(), self.camera(&camera, transform, &element)?));
        }
        for child in node.children() {
            self.place(&child, transform, depth + 1, placed)?;
        }
        Ok(())
    }

    /// A node animation's translation, rotation and scale channels (morph-target weights are
    /// skipped with a warning), each checked for playable keyframes.
    fn animation(&self, animation: &gltf::Animation, buffers: &[Vec<u8>], node_count: usize) -> Result<Animation> {
        use gltf::animation::util::ReadOutputs;
        let name = animation.name().map_or_else(|| format!("animation {}", animation.index()), str::to_owned);
        let (mut channels, mut morph_weights) = (Vec::new(), Vec::new());
        for (index, channel) in animation.channels().enumerate() {
            let element = format!("animation {} '{name}' channel {index}", animation.index());
            let sampler = channel.sampler();
            self.check_accessor(&sampler.input(), buffers, &element)?;
            self.check_accessor(&sampler.output(), buffers, &element)?;
            let reader = channel.reader(|buffer| buffers.get(buffer.index()).map(Vec::as_slice));
            let times: Vec<f32> =
                reader.read_inputs().ok_or_else(|| self.error(&element, "has no keyframe times"))?.collect();
            let outputs = reader.read_outputs().ok_or_else(|| self.error(&element, "has no keyframe values"))?;
            let (property, values): (AnimatedProperty, Vec<Vec4>) = match outputs {
                ReadOutputs::Translations(t) => {
                    (AnimatedProperty::Translation, t.map(|v| Vec3::from(v).extend(0.0)).collect())
                }
                ReadOutputs::Rotations(r) => (AnimatedProperty::Rotation, r.into_f32().map(Vec4::from).collect()),
                ReadOutputs::Scales(s) => (AnimatedProperty::Scale, s.map(|v| Vec3::from(v).extend(0.0)).collect()),
                ReadOutputs::MorphTargetWeights(read) => {
                    let node = channel.target().node();
                    let targets =
                        node.mesh().and_then(|m| m.primitives().next()).map_or(0, |p| p.morph_targets().len());
                    let interpolation = interpolation_of(sampler.interpolation());
                    let weights = WeightsChannel {
                        node: node.index(),
                        interpolation,
                        times,
                        weights: read.into_f32().collect(),
                        targets,
                    };
                    weights.validate(node_count).map_err(|message| self.error(&element, message))?;
                    morph_weights.push(weights);
                    continue;
                }
            };
            let interpolation = interpolation_of(sampler.interpolation());
            let channel = Channel { node: channel.target().node().index(), property, interpolation, times, values };
            channel.validate(node_count).map_err(|message| self.error(&element, message))?;
            channels.push(channel);
        }
        Ok(Animation { name, channels, weights: morph_weights })
    }

    fn light(&self, light: &gltf::khr_lights_punctual::Light, transform: Mat4, node: &str) -> Result<Light> {
        use gltf::khr_lights_punctual::Kind;
        let kind = match light.kind() {
            Kind::Point => LightKind::Point,
            Kind::Directional => LightKind::Directional,
            Kind::Spot { inner_cone_angle, outer_cone_angle } => LightKind::Spot { inner_cone_angle, outer_cone_angle },
        };
        let result = Light {
            name: light.name().unwrap_or("").to_owned(),
            kind,
            color: Vec3::from(light.color()),
            intensity: light.intensity(),
            range: light.range(),
            position: transform.transform_point3(Vec3::ZERO),
            direction: transform.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
            size: 0.0,
        };
        result
            .validate()
            .map_err(|message| self.error(format!("{node}: light {} '{}'", light.index(), result.name), message))?;
        Ok(result)
    }

    /// A perspective or orthographic camera placed by the node (glTF's `aspectRatio` and
    /// `xmag` give way to the image's aspect, its `znear` and `zfar` to the scene's extent).
    fn camera(&self, camera: &gltf::Camera, transform: Mat4, node: &str) -> Result<Camera> {
        let (fov_y, orthographic) = match camera.projection() {
            gltf::camera::Projection::Perspective(perspective) => (perspective.yfov(), None),
            gltf::camera::Projection::Orthographic(orthographic) => {
                (crate::scene::DEFAULT_FOV_Y_DEGREES.to_radians(), Some(orthographic.ymag()))
            }
        };
        let result = Camera {
            name: camera.name().unwrap_or("").to_owned(),
            position: transform.transform_point3(Vec3::ZERO),
            forward: transform.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
            up: transform.transform_vector3(Vec3::Y).normalize_or_zero(),
            fov_y,
            orthographic,
        };
        result
            .validate()
            .map_err(|message| self.error(format!("{node}: camera {} '{}'", camera.index(), result.name), message))?;
        Ok(result)
    }
}

/// A node's own copy of its mesh: blended by the node's own morph weights, or skinned.
struct OwnMesh {
    mesh: usize,
    skinned: bool,
}

/// What the node hierarchy places in the world.
#[derive(Default)]
struct Placed {
    /// The nodes that instance a copy of their mesh of their own.
    own_meshes: HashMap<usize, OwnMesh>,
    instances: Vec<Instance>,
    lights: Vec<Light>,
    /// With the index of the glTF camera each uses, for ordering.
    cameras: Vec<(usize, Camera)>,
}

/// Undoes %XX escapes in a relative URI.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(value) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(value);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}
