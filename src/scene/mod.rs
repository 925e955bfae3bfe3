//! Scenes as voxgi sees them: triangle meshes placed by instances, materials, textures, lights,
//! cameras and the sky. [`load_gltf`] reads glTF 2.0; [`cornell`] and [`shapes`] build scenes in code.

mod animation;
mod camera;
pub mod cornell;
mod gltf_loader;
mod gpu;
mod light;
mod morph;
pub mod shapes;
mod skin;
mod sky;

use std::sync::Arc;

use glam::{Mat4, Vec3, Vec4};

use crate::error::{Error, Result};

pub use animation::{AnimatedProperty, Animation, Channel, Interpolation, SceneNode, WeightsChannel};
pub use camera::{Camera, DEFAULT_FOV_Y_DEGREES};
pub use gltf_loader::{load_gltf, load_gltf_slice};
pub use gpu::{DrawCommand, GpuMaterial, GpuScene, MaterialTextures, VertexInput};
pub use light::{Light, LightKind, MAX_LIGHT_ANGULAR_DIAMETER};
pub use morph::{Morph, MorphTarget};
pub use skin::Skin;
pub use sky::{MAX_SKY_HEIGHT, Sky, SkyLevel, SkyMap, sky_direction, sky_uv};

const _: () = assert!(
    size_of::<Vertex>() == crate::gpu_constants::VERTEX_FLOATS as usize * 4,
    "glsl/voxelize.comp reads vertices as VERTEX_FLOATS floats"
);

/// One vertex as the GPU reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Model-space position.
    pub position: [f32; 3],
    /// Zero when the source had no normal: the voxelizer then uses the geometric normal.
    pub normal: [f32; 3],
    /// Texture coordinates, (0, 0) at the image's top-left corner (glTF).
    pub uv: [f32; 2],
}

/// An indexed triangle list with one material.
#[derive(Clone, Debug, Default)]
pub struct Primitive {
    /// The vertices the indices refer to.
    pub vertices: Vec<Vertex>,
    /// Three per triangle.
    pub indices: Vec<u32>,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// Primitives that are placed together.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    /// A name for messages (the glTF name, or one made up).
    pub name: String,
    /// Its parts, one material each.
    pub primitives: Vec<Primitive>,
}

/// A mesh placed in the world.
#[derive(Clone, Copy, Debug)]
pub struct Instance {
    /// Index into [`Scene::meshes`].
    pub mesh: usize,
    /// Model to world.
    pub transform: Mat4,
    /// The glTF node that places it (index into [`Scene::nodes`]), for posing and animation.
    pub node: Option<usize>,
}

/// glTF's alpha modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlphaMode {
    /// Every texel is surface.
    Opaque,
    /// Texels with alpha below the cutoff are holes.
    Mask,
    /// Covered where alpha reaches [`BLEND_COVERAGE_CUTOFF`], a hole elsewhere, in the voxels,
    /// the G-buffer and the reference alike: a voxel is either there or not, and a deferred
    /// frame has one surface per pixel, so a blended surface counts where it is more opaque
    /// than not ([`Material::coverage_cutoff`]).
    Blend,
}

/// Alpha from which an [`AlphaMode::Blend`] surface counts as there (see [`AlphaMode::Blend`]).
pub const BLEND_COVERAGE_CUTOFF: f32 = 0.5;

/// A glTF metallic-roughness material, as far as voxgi uses it.
#[derive(Clone, Debug)]
pub struct Material {
    /// A name for messages (the glTF name, or one made up).
    pub name: String,
    /// Linear RGBA factor.
    pub base_color: Vec4,
    /// Index into [`Scene::textures`] (sRGB), multiplied with `base_color`.
    pub base_color_texture: Option<usize>,
    /// Linear RGB, already multiplied by KHR_materials_emissive_strength.
    pub emissive: Vec3,
    /// Index into [`Scene::textures`] (sRGB), multiplied with `emissive`.
    pub emissive_texture: Option<usize>,
    /// glTF metallic and roughness factors, multiplied by the texture's blue and green channels.
    pub metallic: f32,
    /// glTF roughness factor (the specular cone's width is roughness²).
    pub roughness: f32,
    /// Index into [`Scene::textures`] (linear): blue is metallic, green roughness.
    pub metallic_roughness_texture: Option<usize>,
    /// How the base colour's alpha cuts the surface.
    pub alpha_mode: AlphaMode,
    /// With [`AlphaMode::Mask`], texels below this alpha are holes.
    pub alpha_cutoff: f32,
    /// glTF's flag, kept for the record: voxgi treats every surface as two-sided.
    pub double_sided: bool,
}

impl Material {
    /// The alpha below which the surface is a hole: the cutoff with [`AlphaMode::Mask`],
    /// [`BLEND_COVERAGE_CUTOFF`] with [`AlphaMode::Blend`]; `None` for an opaque material.
    pub fn coverage_cutoff(&self) -> Option<f32> {
        match self.alpha_mode {
            AlphaMode::Opaque => None,
            AlphaMode::Mask => Some(self.alpha_cutoff),
            AlphaMode::Blend => Some(BLEND_COVERAGE_CUTOFF),
        }
    }
}

impl Default for Material {
    fn default() -> Self {
        Self {
            name: "default".into(),
            base_color: Vec4::ONE,
            base_color_texture: None,
            emissive: Vec3::ZERO,
            emissive_texture: None,
            // A scene built in code is a rough dielectric unless it says otherwise (glTF's own
            // default of a rough metal is applied by the loader).
            metallic: 0.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            double_sided: false,
        }
    }
}

/// Texture addressing outside [0, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// Tile the texture.
    Repeat,
    /// Tile it, mirroring every other copy.
    MirroredRepeat,
    /// Repeat the edge texels.
    ClampToEdge,
}

/// How a texture's RGB bytes encode their values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// Colour (base colour, emission): sRGB-encoded, decoded by the sampler.
    Srgb,
    /// Data (metallic-roughness): the bytes are the values.
    Linear,
}

/// A decoded texture with its sampler settings.
#[derive(Clone, Debug)]
pub struct Texture {
    /// A name for messages (the glTF name, or one made up).
    pub name: String,
    /// Texels along x.
    pub width: u32,
    /// Texels along y.
    pub height: u32,
    /// Tightly packed RGBA8 in `color_space`, linear alpha.
    pub rgba8: Arc<Vec<u8>>,
    /// How `rgba8`'s colour channels are encoded.
    pub color_space: ColorSpace,
    /// Addressing along u and v.
    pub wrap: [Wrap; 2],
    /// Bilinear magnification (false: nearest), from the glTF sampler.
    pub linear_filter: bool,
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The smallest corner.
    pub min: Vec3,
    /// The largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// Contains nothing; growing it by a point gives that point.
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    /// The eight corners (bit 0 of the index picks max x, bit 1 max y, bit 2 max z).
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            Vec3::new(
                if i & 1 == 0 { self.min.x } else { self.max.x },
                if i & 2 == 0 { self.min.y } else { self.max.y },
                if i & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }

    /// Extends the box to contain `p`.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Extends the box to contain `other` (an empty `other` changes nothing).
    pub fn include(&mut self, other: &Aabb) {
        if !other.is_empty() {
            self.grow(other.min);
            self.grow(other.max);
        }
    }

    /// Whether the box contains no point.
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Edge lengths.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// The centre point.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

/// A loaded scene. Everything the loader skipped is listed in `warnings`.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// A name for messages (the glTF name, or one made up).
    pub name: String,
    /// Meshes, placed by `instances`.
    pub meshes: Vec<Mesh>,
    /// Every placement of a mesh in the world.
    pub instances: Vec<Instance>,
    /// Materials the primitives index.
    pub materials: Vec<Material>,
    /// Decoded textures the materials index.
    pub textures: Vec<Texture>,
    /// `KHR_lights_punctual` lights, placed in the world.
    pub lights: Vec<Light>,
    /// Cameras placed by nodes, in the order of the glTF camera they use.
    pub cameras: Vec<Camera>,
    /// The glTF nodes, by index (empty for scenes built in code).
    pub nodes: Vec<SceneNode>,
    /// The glTF node animations.
    pub animations: Vec<Animation>,
    /// Skinned meshes, posed at rest; [`Scene::posed`] poses them at a time of an animation.
    pub skins: Vec<Skin>,
    /// The morphed meshes of nodes whose weights an animation drives, blended by their default
    /// weights; [`Scene::posed`] blends them by the animation's at a time.
    pub morphs: Vec<Morph>,
    /// What the loader skipped or ignored, one line each.
    pub warnings: Vec<String>,
}

impl Scene {
    /// A scene of one mesh at the origin.
    pub fn from_primitives(name: &str, primitives: Vec<Primitive>, materials: Vec<Material>) -> Self {
        Self {
            name: name.into(),
            meshes: vec![Mesh { name: name.into(), primitives }],
            instances: vec![Instance { mesh: 0, transform: Mat4::IDENTITY, node: None }],
            materials,
            ..Default::default()
        }
    }

    /// A scene of loose triangles with one material (corners given in world space).
    pub fn from_triangles(name: &str, triangles: &[[Vec3; 3]], material: Material) -> Self {
        let vertices =
            triangles.iter().flatten().map(|p| Vertex { position: p.to_array(), ..Default::default() }).collect();
        let indices = (0..triangles.len() as u32 * 3).collect();
        Self::from_primitives(name, vec![Primitive { vertices, indices, material: 0 }], vec![material])
    }

    /// Checks what the loader guarantees for glTF, for scenes built in code: every instance names
    /// a mesh, every primitive a material, every index a vertex, and every position is finite.
    pub fn validate(&self) -> Result<()> {
        let invalid = |element: String, message: String| Error::scene(&self.name, element, message);
        for (i, instance) in self.instances.iter().enumerate() {
            if instance.mesh >= self.meshes.len() {
                return Err(invalid(
                    format!("instance {i}"),
                    format!("names mesh {} of {}", instance.mesh, self.meshes.len()),
                ));
            }
            if !instance.transform.is_finite() {
                return Err(invalid(format!("instance {i}"), "has a non-finite transform".into()));
            }
        }
        for (m, mesh) in self.meshes.iter().enumerate() {
            for (p, primitive) in mesh.primitives.iter().enumerate() {
                let element = || format!("mesh {m} '{}' primitive {p}", mesh.name);
                if primitive.material >= self.materials.len() {
                    return Err(invalid(
                        element(),
                        format!("names material {} of {}", primitive.material, self.materials.len()),
                    ));
                }
                if let Some(&bad) = primitive.indices.iter().find(|&&i| i as usize >= primitive.vertices.len()) {
                    return Err(invalid(
                        element(),
                        format!("index {bad} is out of range for {} vertices", primitive.vertices.len()),
                    ));
                }
                if let Some(bad) = primitive.vertices.iter().position(|v| !v.position.iter().all(|c| c.is_finite())) {
                    return Err(invalid(element(), format!("vertex {bad} has a non-finite position")));
                }
            }
        }
        for (m, material) in self.materials.iter().enumerate() {
            let element = || format!("material {m} '{}'", material.name);
            for (what, texture) in [
                ("base colour", material.base_color_texture),
                ("emissive", material.emissive_texture),
                ("metallic-roughness", material.metallic_roughness_texture),
            ] {
                if let Some(t) = texture.filter(|&t| t >= self.textures.len()) {
                    return Err(invalid(element(), format!("{what} texture {t} of {}", self.textures.len())));
                }
            }
            let factors = [material.metallic, material.roughness, material.alpha_cutoff];
            if !material.base_color.is_finite()
                || !material.emissive.is_finite()
                || !factors.iter().all(|f| f.is_finite())
            {
                return Err(invalid(element(), "has a non-finite factor".into()));
            }
        }
        for (i, light) in self.lights.iter().enumerate() {
            light.validate().map_err(|message| invalid(format!("light {i} '{}'", light.name), message))?;
        }
        for (i, camera) in self.cameras.iter().enumerate() {
            camera.validate().map_err(|message| invalid(format!("camera {i} '{}'", camera.name), message))?;
        }
        Ok(())
    }

    /// Instances with the mesh they place (instances naming no mesh are skipped; see
    /// [`Scene::validate`]).
    fn placed_meshes(&self) -> impl Iterator<Item = (&Instance, &Mesh)> {
        self.instances.iter().filter_map(|instance| self.meshes.get(instance.mesh).map(|mesh| (instance, mesh)))
    }

    /// Triangles over every placed mesh.
    pub fn triangle_count(&self) -> usize {
        self.placed_meshes().map(|(_, mesh)| mesh.primitives.iter().map(|p| p.indices.len() / 3).sum::<usize>()).sum()
    }

    /// Every instanced triangle, its corners mapped through `matrix_for(instance transform)` in
    /// f32 as the GPU does; triangles with an index out of range are skipped.
    pub fn triangles_with(&self, matrix_for: impl Fn(Mat4) -> Mat4) -> Vec<[Vec3; 3]> {
        let mut triangles = Vec::with_capacity(self.triangle_count());
        for (instance, mesh) in self.placed_meshes() {
            let matrix = matrix_for(instance.transform);
            for primitive in &mesh.primitives {
                let placed: Vec<Vec3> =
                    primitive.vertices.iter().map(|v| matrix.transform_point3(Vec3::from(v.position))).collect();
                triangles.extend(primitive.indices.chunks_exact(3).filter_map(|t| {
                    Some([*placed.get(t[0] as usize)?, *placed.get(t[1] as usize)?, *placed.get(t[2] as usize)?])
                }));
            }
        }
        triangles
    }

    /// Every instanced triangle in world space.
    pub fn world_triangles(&self) -> Vec<[Vec3; 3]> {
        self.triangles_with(|transform| transform)
    }

    /// World-space bounds of every instanced vertex.
    pub fn bounds(&self) -> Aabb {
        self.bounds_placed(self.instances.iter().map(|instance| instance.transform))
    }

    /// The view a scene opens on, as glTF viewers choose it: its first camera, else a raised
    /// three-quarter view of its bounds ([`Camera::overview`]) for an image of `aspect` =
    /// width / height; `fov_y` (radians) replaces the camera's field of view, or the 45° of
    /// the overview.
    pub fn default_camera(&self, aspect: f32, fov_y: Option<f32>) -> Camera {
        self.default_camera_over(&self.bounds(), aspect, fov_y)
    }

    /// [`Scene::default_camera`], framing `bounds` (where the scene reaches over an animation,
    /// say) where the scene has no camera of its own.
    pub fn default_camera_over(&self, bounds: &Aabb, aspect: f32, fov_y: Option<f32>) -> Camera {
        match self.cameras.first() {
            Some(camera) => Camera { fov_y: fov_y.unwrap_or(camera.fov_y), ..camera.clone() },
            None => Camera::overview(bounds, fov_y.unwrap_or(DEFAULT_FOV_Y_DEGREES.to_radians()), aspect),
        }
    }

    /// The scene's instances repeated on a `counts[0] × counts[1] × counts[2]` lattice of
    /// copies, each shifted by a whole multiple of the bounds' size along each axis (the copies
    /// abut): a large scene made from a real one, for limits and scaling runs. The copies share
    /// the meshes, materials and textures; they are not animated (no node), and the lights and
    /// cameras stay those of the original.
    pub fn repeated(mut self, counts: [u32; 3]) -> Result<Self> {
        if counts.contains(&0) {
            return Err(Error::InvalidArgument(format!("{}: repeat counts {counts:?} must be at least 1", self.name)));
        }
        let size = self.bounds().size();
        let originals = self.instances.clone();
        for (i, j, k) in (0..counts[0])
            .flat_map(|i| (0..counts[1]).flat_map(move |j| (0..counts[2]).map(move |k| (i, j, k))))
            .skip(1)
        {
            let shift = Mat4::from_translation(size * Vec3::new(i as f32, j as f32, k as f32));
            self.instances.extend(originals.iter().map(|instance| Instance {
                mesh: instance.mesh,
                transform: shift * instance.transform,
                node: None,
            }));
        }
        Ok(self)
    }

    /// The bounds with instance i placed by the i-th of `transforms` instead of its own.
    pub(crate) fn bounds_placed(&self, transforms: impl Iterator<Item = Mat4>) -> Aabb {
        let mut bounds = Aabb::EMPTY;
        self.for_each_placed_vertex(transforms, |p| bounds.grow(p));
        bounds
    }

    /// Calls `visit` with every vertex a triangle uses, each instance placed by its transform
    /// of `transforms`.
    pub(crate) fn for_each_placed_vertex(&self, transforms: impl Iterator<Item = Mat4>, mut visit: impl FnMut(Vec3)) {
        for (instance, transform) in self.instances.iter().zip(transforms) {
            let Some(mesh) = self.meshes.get(instance.mesh) else { continue };
            for primitive in &mesh.primitives {
                for vertex in primitive.indices.iter().filter_map(|&i| primitive.vertices.get(i as usize)) {
                    visit(transform.transform_point3(Vec3::from(vertex.position)));
                }
            }
        }
    }

    /// The largest emissive channel of any material used by the scene; 0 without emitters.
    pub fn max_emission(&self) -> f32 {
        self.materials.iter().map(|m| m.emissive.max_element()).fold(0.0, f32::max)
    }

    /// The smallest roughness any surface can have: each material's factor times the smallest
    /// green (roughness) value in its metallic-roughness texture. 1 for a scene without
    /// materials.
    pub fn min_roughness(&self) -> f32 {
        self.materials
            .iter()
            .map(|m| {
                let texel = m
                    .metallic_roughness_texture
                    .and_then(|t| self.textures.get(t))
                    .map_or(1.0, |t| t.rgba8.chunks_exact(4).map(|p| p[1]).min().map_or(1.0, |g| f32::from(g) / 255.0));
                m.roughness * texel
            })
            .fold(1.0, f32::min)
    }
}
