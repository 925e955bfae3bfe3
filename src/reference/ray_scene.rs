//! A scene's triangles in world space behind a BVH (`obvhs`), for the CPU reference renderer:
//! nearest hits, shadow rays and the surface seen at a hit (shading normal, base colour with its
//! texture, emission). Alpha-masked texels are holes, as in the GPU's G-buffer and voxelizer.

use std::sync::OnceLock;

use glam::{Mat3, Vec2, Vec3, Vec4};
use obvhs::BvhBuildParams;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;

use crate::scene::{ColorSpace, Scene, Texture, Wrap};

/// Secondary rays start this far (a fraction of the scene's bounding diagonal) off the surface
/// along its geometric normal: far above f32 rounding at the hit (≈ 1e-7 of the coordinates),
/// far below any feature a voxel grid of at most 1024³ resolves (≈ 6e-4 of the diagonal).
pub const RAY_OFFSET_FRACTION: f32 = 1e-5;

/// A triangle's shading data, in the BVH's primitive order.
struct TriangleData {
    normals: [Vec3; 3],
    uvs: [Vec2; 3],
    material: usize,
}

/// What a ray sees where it hits.
#[derive(Clone, Copy, Debug)]
pub struct Surface {
    /// The hit point.
    pub position: Vec3,
    /// The geometric normal, turned towards the ray's origin.
    pub geometric_normal: Vec3,
    /// The interpolated vertex normal (the geometric one where the mesh has none), turned to the
    /// same side as `geometric_normal`: surfaces are two-sided.
    pub normal: Vec3,
    /// Linear base colour: factor × texture.
    pub albedo: Vec3,
    /// Emitted radiance: factor × texture.
    pub emission: Vec3,
    /// Metallic: factor × the metallic-roughness texture's blue channel.
    pub metallic: f32,
    /// Roughness: factor × its green channel.
    pub roughness: f32,
}

/// A scene's world triangles behind a BVH, with what is needed to shade a hit.
pub struct RayScene<'a> {
    scene: &'a Scene,
    bvh: CwBvh,
    triangles: Vec<Triangle>,
    data: Vec<TriangleData>,
    /// Offset of secondary ray origins, world units.
    pub ray_offset: f32,
}

impl<'a> RayScene<'a> {
    /// Flattens the scene's placed meshes into world triangles and builds the BVH.
    pub fn new(scene: &'a Scene) -> Self {
        let mut triangles = Vec::with_capacity(scene.triangle_count());
        let mut data = Vec::with_capacity(scene.triangle_count());
        for instance in &scene.instances {
            let normal_matrix = Mat3::from_mat4(instance.transform).inverse().transpose();
            for primitive in &scene.meshes[instance.mesh].primitives {
                for corners in primitive.indices.chunks_exact(3) {
                    let vertex = |i: usize| &primitive.vertices[corners[i] as usize];
                    let position = |i: usize| instance.transform.transform_point3(Vec3::from(vertex(i).position));
                    triangles.push(Triangle { v0: position(0).into(), v1: position(1).into(), v2: position(2).into() });
                    data.push(TriangleData {
                        normals: [0, 1, 2].map(|i| (normal_matrix * Vec3::from(vertex(i).normal)).normalize_or_zero()),
                        uvs: [0, 1, 2].map(|i| Vec2::from(vertex(i).uv)),
                        material: primitive.material,
                    });
                }
            }
        }
        let bvh = build_cwbvh_from_tris(&triangles, BvhBuildParams::fast_build(), &mut Default::default());
        // Reorder the triangles as the BVH's leaves index them, so a hit needs no indirection.
        let triangles: Vec<Triangle> = bvh.primitive_indices.iter().map(|&i| triangles[i as usize]).collect();
        let mut slots: Vec<Option<TriangleData>> = data.into_iter().map(Some).collect();
        let data = bvh.primitive_indices.iter().filter_map(|&i| slots[i as usize].take()).collect();
        let ray_offset = scene.bounds().size().length() * RAY_OFFSET_FRACTION;
        Self { scene, bvh, triangles, data, ray_offset }
    }

    /// Whether a hit at `t` on triangle `index` falls on a hole of a masked or blended material.
    fn is_hole(&self, index: usize, ray: &Ray, t: f32) -> bool {
        let material = &self.scene.materials[self.data[index].material];
        let Some(cutoff) = material.coverage_cutoff() else { return false };
        let point = Vec3::from(ray.origin + ray.direction * t);
        let alpha = material.base_color.w
            * material
                .base_color_texture
                .map_or(1.0, |texture| sample(&self.scene.textures[texture], self.uv(index, point)).w);
        alpha < cutoff
    }

    fn barycentric(&self, index: usize, point: Vec3) -> Vec3 {
        let t = &self.triangles[index];
        let (a, b, c) = (Vec3::from(t.v0), Vec3::from(t.v1), Vec3::from(t.v2));
        let (e1, e2, p) = (b - a, c - a, point - a);
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (dp1, dp2) = (p.dot(e1), p.dot(e2));
        let denominator = d11 * d22 - d12 * d12;
        if denominator <= 0.0 {
            return Vec3::new(1.0, 0.0, 0.0);
        }
        let v = ((d22 * dp1 - d12 * dp2) / denominator).clamp(0.0, 1.0);
        let w = ((d11 * dp2 - d12 * dp1) / denominator).clamp(0.0, 1.0 - v);
        Vec3::new(1.0 - v - w, v, w)
    }

    fn uv(&self, index: usize, point: Vec3) -> Vec2 {
        let weights = self.barycentric(index, point);
        let uvs = &self.data[index].uvs;
        uvs[0] * weights.x + uvs[1] * weights.y + uvs[2] * weights.z
    }

    /// The nearest surface along the unit `direction` within `t_max`, and its distance.
    pub fn nearest(&self, origin: Vec3, direction: Vec3, t_max: f32) -> Option<(f32, Surface)> {
        let ray = Ray::new(origin.into(), direction.into(), 0.0, t_max);
        let mut hit = RayHit::none();
        let found = self.bvh.ray_traverse(ray, &mut hit, |ray, index| {
            let t = self.triangles[index].intersect(ray);
            if t.is_finite() && self.is_hole(index, ray, t) { f32::INFINITY } else { t }
        });
        found.then(|| (hit.t, self.surface(hit.primitive_id as usize, origin + direction * hit.t, direction)))
    }

    /// Whether anything lies along the unit `direction` within `t_max`.
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        let ray = Ray::new(origin.into(), direction.into(), 0.0, t_max);
        !self.bvh.ray_traverse_miss(ray, |ray, index| {
            let t = self.triangles[index].intersect(ray);
            if t.is_finite() && self.is_hole(index, ray, t) { f32::INFINITY } else { t }
        })
    }

    fn surface(&self, index: usize, position: Vec3, direction: Vec3) -> Surface {
        let triangle = &self.triangles[index];
        let data = &self.data[index];
        let mut geometric_normal =
            Vec3::from((triangle.v1 - triangle.v0).cross(triangle.v2 - triangle.v0)).normalize_or(Vec3::Y);
        if geometric_normal.dot(direction) > 0.0 {
            geometric_normal = -geometric_normal;
        }
        let weights = self.barycentric(index, position);
        let interpolated = data.normals[0] * weights.x + data.normals[1] * weights.y + data.normals[2] * weights.z;
        let mut normal = interpolated.normalize_or(geometric_normal);
        if normal.dot(geometric_normal) < 0.0 {
            normal = -normal;
        }
        let material = &self.scene.materials[data.material];
        let uv = data.uvs[0] * weights.x + data.uvs[1] * weights.y + data.uvs[2] * weights.z;
        let texel = |texture: Option<usize>| texture.map_or(Vec4::ONE, |t| sample(&self.scene.textures[t], uv));
        let metallic_roughness = texel(material.metallic_roughness_texture);
        Surface {
            position,
            geometric_normal,
            normal,
            albedo: material.base_color.truncate() * texel(material.base_color_texture).truncate(),
            emission: material.emissive * texel(material.emissive_texture).truncate(),
            metallic: material.metallic * metallic_roughness.z,
            roughness: material.roughness * metallic_roughness.y,
        }
    }

    /// A ray origin just off `surface` on the side `direction` leaves towards.
    pub fn offset_origin(&self, surface: &Surface, direction: Vec3) -> Vec3 {
        let side = if direction.dot(surface.geometric_normal) >= 0.0 { 1.0 } else { -1.0 };
        surface.position + surface.geometric_normal * (side * self.ray_offset)
    }
}

/// The texture's bilinearly filtered value at `uv` (glTF: (0, 0) is the image's top-left
/// corner), colour decoded to linear; no mip levels.
fn sample(texture: &Texture, uv: Vec2) -> Vec4 {
    let size = Vec2::new(texture.width as f32, texture.height as f32);
    let position = uv * size - 0.5;
    let base = position.floor();
    let fraction = position - base;
    let texel = |x: i64, y: i64| {
        let x = wrap(x, texture.width, texture.wrap[0]);
        let y = wrap(y, texture.height, texture.wrap[1]);
        let offset = 4 * (y as usize * texture.width as usize + x as usize);
        let bytes = &texture.rgba8[offset..offset + 4];
        let decode = |b: u8| match texture.color_space {
            ColorSpace::Srgb => srgb_to_linear(b),
            ColorSpace::Linear => f32::from(b) / 255.0,
        };
        Vec4::new(decode(bytes[0]), decode(bytes[1]), decode(bytes[2]), f32::from(bytes[3]) / 255.0)
    };
    let (x, y) = (base.x as i64, base.y as i64);
    let top = texel(x, y).lerp(texel(x + 1, y), fraction.x);
    let bottom = texel(x, y + 1).lerp(texel(x + 1, y + 1), fraction.x);
    top.lerp(bottom, fraction.y)
}

fn wrap(i: i64, size: u32, mode: Wrap) -> u32 {
    let n = i64::from(size.max(1));
    let wrapped = match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let period = i.rem_euclid(2 * n);
            if period < n { period } else { 2 * n - 1 - period }
        }
    };
    wrapped as u32
}

fn srgb_to_linear(byte: u8) -> f32 {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    let table = TABLE.get_or_init(|| {
        std::array::from_fn(|b| {
            let v = b as f32 / 255.0;
            if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
        })
    });
    table[usize::from(byte)]
}
