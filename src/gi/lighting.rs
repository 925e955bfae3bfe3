//! The lights of a frame on the GPU: the light table, one view per shadow / light-view map
//! layer (six cube faces for point lights and wide spots, one perspective view for a spot, one
//! orthographic view over the scene for a directional light), and the maps themselves.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::dcamera::rh::proj::vulkan;
use glam::dcamera::rh::view::look_to_mat4;
use glam::{DMat4, DVec2, DVec3, Vec3};

use crate::error::{Error, Result};
use crate::gpu_constants::{
    LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT, LIGHT_VIEW_BYTES, MAX_LIGHTS, MAX_VIEWS_PER_LIGHT,
};
use crate::grid::Grid;
use crate::passes::light_view::{LayerArea, LightMaps};
use crate::scene::{Aabb, Light, LightKind, Sky};
use crate::vk::Gpu;

/// A light as the shaders read it; twin of `GpuLight` in glsl/lights.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    /// World position (point and spot lights).
    pub position: [f32; 3],
    /// `LIGHT_POINT`, `LIGHT_SPOT` or `LIGHT_DIRECTIONAL`.
    pub kind: u32,
    /// The unit direction the light shines along.
    pub direction: [f32; 3],
    /// 0: no cutoff.
    pub range: f32,
    /// C * I.
    pub intensity: [f32; 3],
    /// Its first layer in the light-view arrays.
    pub first_view: u32,
    /// 1 / (cos inner − cos outer), for the spot falloff.
    pub spot_scale: f32,
    /// −cos outer × `spot_scale`.
    pub spot_offset: f32,
    /// 6 for a cube of views, else 1.
    pub view_count: u32,
    /// [`Light::size`]: a sphere's radius, world units, or a sun's angular diameter, radians.
    pub size: f32,
}

/// One light view (one map layer); twin of `GpuLightView` in glsl/lights.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLightView {
    /// World to clip, reverse depth.
    pub view_proj: [[f32; 4]; 4],
    /// Clip to world.
    pub inverse_view_proj: [[f32; 4]; 4],
    /// xyz: the view's origin (perspective views).
    pub eye: [f32; 4],
    /// xyz: the view axis.
    pub forward: [f32; 4],
    /// World size of a texel: times the view depth for perspective views, as is otherwise.
    pub texel_scale: f32,
    /// 1 for perspective views, 0 for orthographic ones.
    pub perspective: u32,
    /// The light the view belongs to.
    pub light: u32,
    /// Padding to the GLSL twin's size.
    pub pad0: u32,
}

const _: () = assert!(size_of::<GpuLightView>() == LIGHT_VIEW_BYTES as usize);

/// Texels added on each side of the rectangle a grid projects to in a light view, for the
/// rounding between a texel's centre and the surface point reconstructed from it.
const VIEW_RECT_MARGIN_TEXELS: f64 = 1.0;

impl GpuLightView {
    /// The texels of this view's `map_size`² maps that can see a point of `grid`'s volume, as
    /// `[first x, first y, end x, end y]`: the rectangle the volume's eight corners project to,
    /// a texel wider each side (for rounding); the whole map where the volume reaches behind
    /// a perspective view's eye (its projection is then unbounded); `None` where it falls outside
    /// the map or wholly behind the eye. Light injection covers only that rectangle.
    pub fn texels_seeing(&self, grid: &Grid, map_size: u32) -> Option<[u32; 4]> {
        let view_proj = glam::Mat4::from_cols_array_2d(&self.view_proj).as_dmat4();
        let extent = grid.voxel_size * f64::from(grid.resolution);
        let size = f64::from(map_size);
        let (mut low, mut high) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        let mut behind = 0;
        for corner in 0..8 {
            let offset = DVec3::new(f64::from(corner & 1), f64::from((corner >> 1) & 1), f64::from(corner >> 2));
            let clip = view_proj * (grid.origin + offset * extent).extend(1.0);
            if clip.w <= 0.0 {
                behind += 1;
                continue;
            }
            let texel = (clip.truncate().truncate() / clip.w + 1.0) * 0.5 * size;
            (low, high) = (low.min(texel), high.max(texel));
        }
        match behind {
            0 => {}
            8 => return None,
            _ => return Some([0, 0, map_size, map_size]),
        }
        let first = (low - VIEW_RECT_MARGIN_TEXELS).floor().clamp(DVec2::ZERO, DVec2::splat(size));
        let end = (high + VIEW_RECT_MARGIN_TEXELS).ceil().clamp(DVec2::ZERO, DVec2::splat(size));
        first.cmplt(end).all().then_some([first.x as u32, first.y as u32, end.x as u32, end.y as u32])
    }
}

/// Spots up to this half-angle (radians) get one perspective view; wider ones the six faces of
/// a cube like a point light, since a single view's texels stretch by 1/cos^2 toward its edge
/// (4x at 60 degrees).
pub const MAX_SINGLE_VIEW_SPOT_ANGLE: f32 = std::f32::consts::FRAC_PI_3;

/// Every view reaches this many texels past what it must cover at each edge, so 2x2 filtering
/// at a cube face's seam reads texels of the same face.
pub const VIEW_EDGE_TEXELS: f64 = 2.0;

/// Perspective light views start at this fraction of the scene's diagonal: with reverse depth
/// the precision hardly depends on it, and surfaces nearer to a light than this are rare.
pub const LIGHT_NEAR_FRACTION: f64 = 1e-5;

/// The light of a scene without punctual lights: a sun of irradiance 3 on a surface facing it,
/// 58° high, from +Z turned 29° toward +X: from above and behind the view a scene without
/// cameras gets ([`crate::scene::Camera::overview`], from 30° round), and a little above and
/// to the right of one framed from +Z ([`crate::scene::Camera::framing`]), so that what either
/// sees is lit from the front and the top.
pub fn default_sun() -> Light {
    Light::directional("default sun", Vec3::new(-0.3, -1.0, -0.55), Vec3::new(1.0, 0.96, 0.9), 3.0)
}

/// The sky that comes with [`default_sun`]: a clear [`Sky::daylight`] for that sun. Made once
/// per process, so every frame that resolves it shares one map and the lighting recognises it by
/// identity rather than rebuilding and comparing it.
pub fn default_sky() -> Sky {
    static DEFAULT_SKY: std::sync::OnceLock<Sky> = std::sync::OnceLock::new();
    DEFAULT_SKY
        .get_or_init(|| Sky::daylight(default_sun().direction).expect("the daylight sky's radiance is finite"))
        .clone()
}

/// The light table and the views of `lights` (none of them off) over a scene within `bounds`,
/// for maps of `size` texels.
pub fn light_table(lights: &[Light], bounds: &Aabb, size: u32) -> (Vec<GpuLight>, Vec<GpuLightView>) {
    let mut table = Vec::with_capacity(lights.len());
    let mut views = Vec::new();
    let centre = bounds.center().as_dvec3();
    let radius = (0.5 * bounds.size().as_dvec3().length()).max(1e-30);
    // The fraction of a view's side that its required coverage spans.
    let inner = (f64::from(size) - 2.0 * VIEW_EDGE_TEXELS).max(1.0) / f64::from(size);
    for (index, light) in lights.iter().enumerate() {
        let position = light.position.as_dvec3();
        let direction = light.direction.as_dvec3().normalize_or(DVec3::NEG_Y);
        let first_view = views.len() as u32;
        let mut perspective = |forward: DVec3, half_tan: f64| {
            let half_tan = half_tan / inner;
            let fov = 2.0 * half_tan.atan();
            let near = (2.0 * radius * LIGHT_NEAR_FRACTION).max(1e-30);
            let view = look_to_mat4(position, forward, any_up(forward));
            let projection = reverse_perspective(fov, near);
            views.push(gpu_view(projection * view, position, forward, 2.0 * half_tan / f64::from(size), true, index));
        };
        let (kind, spot_scale, spot_offset) = match light.kind {
            LightKind::Directional => {
                let half = radius / inner;
                let eye = centre - direction * radius;
                let view = look_to_mat4(eye, direction, any_up(direction));
                let projection = reverse_orthographic(half, 2.0 * radius);
                views.push(gpu_view(projection * view, eye, direction, 2.0 * half / f64::from(size), false, index));
                (LIGHT_DIRECTIONAL, 0.0, 0.0)
            }
            LightKind::Point => {
                cube_faces().into_iter().for_each(|axis| perspective(axis, 1.0));
                (LIGHT_POINT, 0.0, 0.0)
            }
            LightKind::Spot { inner_cone_angle, outer_cone_angle } => {
                if outer_cone_angle <= MAX_SINGLE_VIEW_SPOT_ANGLE {
                    perspective(direction, f64::from(outer_cone_angle).tan());
                } else {
                    cube_faces().into_iter().for_each(|axis| perspective(axis, 1.0));
                }
                let scale = 1.0 / (inner_cone_angle.cos() - outer_cone_angle.cos()).max(1e-3);
                (LIGHT_SPOT, scale, -outer_cone_angle.cos() * scale)
            }
        };
        table.push(GpuLight {
            position: light.position.to_array(),
            kind,
            direction: direction.as_vec3().to_array(),
            range: light.range.unwrap_or(0.0),
            intensity: (light.color * light.intensity).to_array(),
            first_view,
            spot_scale,
            spot_offset,
            view_count: views.len() as u32 - first_view,
            size: light.size,
        });
    }
    (table, views)
}

/// The six cube faces in the order glsl/lights.glsl selects them: +x, -x, +y, -y, +z, -z. They
/// are the most views a light takes, so MAX_LIGHTS lights fit the view table.
fn cube_faces() -> [DVec3; MAX_VIEWS_PER_LIGHT as usize] {
    [DVec3::X, DVec3::NEG_X, DVec3::Y, DVec3::NEG_Y, DVec3::Z, DVec3::NEG_Z]
}

fn any_up(forward: DVec3) -> DVec3 {
    if forward.y.abs() > 0.9 { DVec3::Z } else { DVec3::Y }
}

/// Reverse-depth (1 at `near`, 0 at infinity), square perspective with Vulkan's downward y.
fn reverse_perspective(fov: f64, near: f64) -> DMat4 {
    vulkan::perspective_infinite_reverse(fov, 1.0, near)
}

/// Reverse-depth orthographic projection of the box |x|, |y| <= half, depth 0..far along −z,
/// with Vulkan's downward y: depth 1 at the eye, 0 at `far` (glam's near and far swapped).
fn reverse_orthographic(half: f64, far: f64) -> DMat4 {
    vulkan::orthographic(-half, half, -half, half, far, 0.0)
}

fn gpu_view(view_proj: DMat4, eye: DVec3, forward: DVec3, texel: f64, perspective: bool, light: usize) -> GpuLightView {
    let matrix = |m: DMat4| m.as_mat4().to_cols_array_2d();
    GpuLightView {
        view_proj: matrix(view_proj),
        inverse_view_proj: matrix(view_proj.inverse()),
        eye: eye.as_vec3().extend(1.0).to_array(),
        forward: forward.as_vec3().extend(0.0).to_array(),
        texel_scale: texel as f32,
        perspective: u32::from(perspective),
        light: light as u32,
        pad0: 0,
    }
}

/// The lights of a frame on the GPU, kept until they change.
pub struct Lighting {
    /// The lights the table and the maps describe.
    pub lights: Vec<Light>,
    /// The lights as the shaders read them.
    pub table: Vec<GpuLight>,
    /// Every light's views (each frame writes its own copy of both tables for the GPU).
    pub views: Vec<GpuLightView>,
    /// The shadow and light-view maps, a layer per view.
    pub maps: LightMaps,
    /// The maps hold the current views (they are rendered once per change of the lights;
    /// dynamic objects that moved since are noted apart, and the views that see them drawn
    /// again).
    pub maps_rendered: bool,
    /// The dynamic objects' grid when the maps were last rendered.
    objects_seen_at: Option<Grid>,
    /// Where the dynamic objects were when the maps were rendered and where they are now, once
    /// they moved: the views that see either are rendered again.
    objects_moved: Option<[Grid; 2]>,
    /// Per view, the revision of its maps (0: never drawn).
    revisions: Vec<u64>,
}

/// The next revision of a light view's maps: numbers no earlier drawing of any view, of any
/// `Lighting`, had, so that sums injected from a view's maps tell whether they are still its.
static NEXT_REVISION: AtomicU64 = AtomicU64::new(1);

impl Lighting {
    /// Lays out the views of `lights` over a scene within `bounds` and allocates shadow maps of
    /// `map_size`² texels (with the depth, normal and colour layers injection reads, of
    /// `injection_size`², when asked for).
    pub fn new(
        gpu: &Arc<Gpu>,
        lights: &[Light],
        bounds: &Aabb,
        map_size: u32,
        injection_size: Option<u32>,
    ) -> Result<Self> {
        if lights.len() > MAX_LIGHTS as usize {
            return Err(Error::Limit {
                what: "lights",
                requested: lights.len() as u64,
                limit: u64::from(MAX_LIGHTS),
                why: "MAX_LIGHTS lights per frame",
            });
        }
        let (table, views) = light_table(lights, bounds, map_size);
        let max_layers = gpu.properties.limits.max_image_array_layers;
        if views.len() as u32 > max_layers {
            return Err(Error::Limit {
                what: "light views",
                requested: views.len() as u64,
                limit: u64::from(max_layers),
                why: "maxImageArrayLayers of the device (one layer per view)",
            });
        }
        let maps = LightMaps::new(gpu, map_size, views.len() as u32, injection_size)?;
        let revisions = vec![0; views.len()];
        Ok(Self {
            lights: lights.to_vec(),
            table,
            views,
            maps,
            maps_rendered: false,
            objects_seen_at: None,
            objects_moved: None,
            revisions,
        })
    }

    /// Takes `lights` in place when they need as many views as the current ones and the maps
    /// fit (lights that moved or changed colour): the table and views are rewritten and the
    /// maps marked for re-rendering, so a moving light costs no allocation. False, changing
    /// nothing, when the lights need a new layout. Only host memory is written: each frame
    /// copies the tables into its own buffers.
    pub fn update(
        &mut self,
        lights: &[Light],
        bounds: &Aabb,
        map_size: u32,
        injection_size: Option<u32>,
    ) -> Result<bool> {
        if !self.maps_fit(map_size, injection_size) || lights.len() != self.lights.len() {
            return Ok(false);
        }
        let (table, views) = light_table(lights, bounds, map_size);
        if views.len() != self.views.len() {
            return Ok(false);
        }
        self.lights = lights.to_vec();
        self.table = table;
        self.views = views;
        self.maps_rendered = false;
        Ok(true)
    }

    /// Dynamic objects moved to the grid `is`: the views that see it or where the maps last saw
    /// them are rendered again (all of them where the maps never saw them). Where they went in
    /// between does not matter, so a later move replaces this one.
    pub(crate) fn mark_moved(&mut self, is: Grid) {
        match self.objects_seen_at {
            Some(was) if self.maps_rendered => self.objects_moved = Some([was, is]),
            _ => self.maps_rendered = false,
        }
    }

    /// Whether the maps must be rendered again: the lights changed, or dynamic objects moved.
    pub(crate) fn needs_render(&self) -> bool {
        !self.maps_rendered || self.objects_moved.is_some()
    }

    /// What the next render draws: every view whole when the maps do not hold the current
    /// lights, else the views that see a grid of [`Lighting::mark_moved`], each only over the
    /// texels that see either grid (no other texel's ray can meet the objects, then or now).
    pub(crate) fn areas_to_render(&self) -> Vec<LayerArea> {
        let all = 0..self.views.len() as u32;
        let Some(grids) = self.objects_moved.filter(|_| self.maps_rendered) else {
            return all.map(|layer| LayerArea { layer, texels: None }).collect();
        };
        all.filter_map(|layer| {
            let view = &self.views[layer as usize];
            let seeing = |size: u32| {
                grids
                    .iter()
                    .filter_map(|grid| view.texels_seeing(grid, size))
                    .reduce(|a, b| [a[0].min(b[0]), a[1].min(b[1]), a[2].max(b[2]), a[3].max(b[3])])
            };
            let shadow = seeing(self.maps.size)?;
            // Where the injection maps are smaller, their own texels (none, at worst, for a
            // sliver the smaller map rounds away).
            let injection = self.maps.injection_size().map_or(Some(shadow), seeing).unwrap_or([0; 4]);
            Some(LayerArea { layer, texels: Some([shadow, injection]) })
        })
        .collect()
    }

    /// The maps hold the current lights, and the dynamic objects where their grid `objects` is;
    /// `drawn` is what the render drew ([`Lighting::areas_to_render`]).
    pub(crate) fn mark_rendered(&mut self, objects: Option<Grid>, drawn: &[LayerArea]) {
        for area in drawn {
            self.revisions[area.layer as usize] = NEXT_REVISION.fetch_add(1, Ordering::Relaxed);
        }
        self.maps_rendered = true;
        self.objects_seen_at = objects;
        self.objects_moved = None;
    }

    /// Per view, the revision of its maps: a number no earlier drawing of any view had, new
    /// each time the view is drawn (0: never drawn).
    pub(crate) fn revisions(&self) -> &[u64] {
        &self.revisions
    }

    /// Whether these are the lights, map size and maps a frame asks for.
    pub fn matches(&self, lights: &[Light], map_size: u32, injection_size: Option<u32>) -> bool {
        self.lights == lights && self.maps_fit(map_size, injection_size)
    }

    /// Whether the maps serve a frame that asks for these: injection maps kept for a frame that
    /// needs only shadows do no harm.
    fn maps_fit(&self, map_size: u32, injection_size: Option<u32>) -> bool {
        self.maps.size == map_size && (injection_size.is_none() || self.maps.injection_size() == injection_size)
    }
}

/// `items` followed by defaults up to `entries`: the shaders declare the tables as uniform
/// blocks of that many entries, and a uniform binding covers its whole block.
pub(crate) fn full_table<T: bytemuck::Pod + Default>(items: &[T], entries: u32) -> Vec<T> {
    let mut table = items.to_vec();
    table.resize(entries as usize, T::default());
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(view_proj: glam::Mat4) -> GpuLightView {
        GpuLightView { view_proj: view_proj.to_cols_array_2d(), ..Default::default() }
    }

    #[test]
    fn injection_covers_the_texels_a_grid_projects_to() {
        // Clip = world: x, y in [-1, 1] span the 64-texel map.
        let identity = view(glam::Mat4::IDENTITY);
        let grid = Grid::new(DVec3::new(0.0, -0.5, 0.0), 0.125, 4).expect("grid");
        // x 0..0.5 → texels 32..48, y -0.5..0 → 16..32, a texel more each side.
        assert_eq!(identity.texels_seeing(&grid, 64), Some([31, 15, 49, 33]));
        // Past the map's side: clamped; wholly beyond it: nothing to inject.
        let edge = Grid::new(DVec3::new(0.9, 0.9, 0.0), 0.125, 4).expect("grid");
        assert_eq!(identity.texels_seeing(&edge, 64), Some([59, 59, 64, 64]));
        let beyond = Grid::new(DVec3::new(2.0, 0.0, 0.0), 0.125, 4).expect("grid");
        assert_eq!(identity.texels_seeing(&beyond, 64), None);
        // A 90° perspective view down -z (w = -z) with the grid around its eye: every texel may
        // see it.
        let perspective = view(glam::Mat4::from_cols(
            glam::Vec4::X,
            glam::Vec4::Y,
            glam::Vec4::new(0.0, 0.0, 0.0, -1.0),
            glam::Vec4::new(0.0, 0.0, 1.0, 0.0),
        ));
        let around = Grid::new(DVec3::splat(-1.0), 0.5, 4).expect("grid");
        assert_eq!(perspective.texels_seeing(&around, 64), Some([0, 0, 64, 64]));
        // x, y 0..0.5 at z -2..-2.5: ndc 0..0.25, texels 32..40, a texel more each side.
        let ahead = Grid::new(DVec3::new(0.0, 0.0, -2.5), 0.125, 4).expect("grid");
        assert_eq!(perspective.texels_seeing(&ahead, 64), Some([31, 31, 41, 41]));
        let behind = Grid::new(DVec3::new(0.0, 0.0, 2.0), 0.125, 4).expect("grid");
        assert_eq!(perspective.texels_seeing(&behind, 64), None);
    }
}
