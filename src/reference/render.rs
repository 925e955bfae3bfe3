//! The CPU reference renderer: AO, direct diffuse light (hard shadows, or soft ones of lights
//! with a size), indirect diffuse light of one bounce or more, and specular light, by rays
//! against the scene's triangles, for the same camera and conventions as the GPU frame
//! ([`crate::gi`]). It shares nothing with the GPU code but the
//! scene loader. The world triangles go into a compressed wide BVH (`obvhs`), rows render in
//! parallel (`rayon`), and every pixel's result depends only on the seed and the pixel, so a
//! render is deterministic whatever the thread count.
//!
//! - **Primary rays** through each pixel's centre; a pixel whose ray hits nothing is NaN, as in
//!   the GPU's linear output. Surfaces are two-sided (the interpolated normal is turned to the
//!   ray's side); alpha-masked texels are holes for every ray. Textures are sampled bilinearly at
//!   full resolution (the G-buffer uses mip maps, so on minified textures the albedos differ
//!   slightly).
//! - **AO**: N cosine-distributed directions; AO is the fraction that hits nothing within r (the
//!   cosine-weighted estimator of (1/π)∫V_r(n·ω)dω); with distance falloff, 1 − the mean of
//!   1 − d/r over the directions whose first hit lies at d < r.
//! - **Direct**: ρ/π · Σ E over the lights, each tested by one shadow ray (hard shadows; the GPU
//!   filters its shadow maps 2×2). A light with a size ([`Light::size`]: a sphere, a sun's
//!   disk) is an area light: E is the punctual light's irradiance times the fraction of the
//!   solid angle it subtends that the surface sees, by N directions uniform in that cone
//!   (stratified as below; those under the surface's plane hidden), each traced to the sphere's
//!   near side or without end for a sun. The hits of indirect and specular paths take one such
//!   direction each, from the path's stream.
//! - **Indirect**: N cosine directions; each hit contributes its emission plus its own shadowed
//!   direct diffuse radiance ρ_q/π · E(q), and the pixel's value is ρ_p times their mean. A
//!   direction that escapes brings the sky's radiance along it ([`Sky::radiance`], the map at
//!   full resolution), or nothing without a sky. With [`ReferenceBounces::Count`] B > 1 a hit
//!   also reflects the light it gathers itself: the path goes on from it along one more cosine
//!   direction (ρ_q times what that brings back, the hit's own B − 1 bounces), so B counts the
//!   diffuse reflections between a source and the pixel's surface, as the GPU's
//!   `RenderSettings::bounces` does. [`ReferenceBounces::All`] goes on without a count, ended
//!   by Russian roulette from the `ROULETTE_START`-th reflection on (survival probability the
//!   albedo's largest channel, its inverse as weight: unbiased), and at the latest after
//!   `MAX_PATH_REFLECTIONS`.
//! - **Specular**: the GPU's lobe convention, F(n·v) times the mean radiance (as for indirect:
//!   emission plus shadowed direct diffuse, and the bounces) over the cone about the mirror direction with
//!   half-angle α · 90°, α = roughness² clamped as the GPU clamps it (the sky where directions
//!   escape), F Schlick's with
//!   F0 = mix(0.04, base colour, metallic); N directions uniform in the cone's solid angle, those
//!   below the surface counting as dark (the surface hides them). Roughness 0 is a mirror cone
//!   of `MIN_CONE_HALF_ANGLE`.
//! - **Sampling**: Roberts' R2 low-discrepancy sequence under a per-pixel random rotation
//!   (Cranley–Patterson, from SplitMix64 of the seed and the pixel), mapped to the disk by Shirley
//!   and Chiu's concentric map and lifted to the hemisphere (Malley). Randomised, it is unbiased;
//!   two seeds give independent estimates, the reference is their mean, and the mean's per-value
//!   error has standard deviation |a − b| / 2.
//! - Secondary rays start `RAY_OFFSET_FRACTION` = 1e-5 of the scene's diagonal off the surface
//!   along its geometric normal.
//!
//! The reference itself is checked against closed forms in `tests/reference_renderer.rs`.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::metrics::Display;
use super::ray_scene::{RayScene, Surface};
use crate::gpu_constants::{MAX_CONE_HALF_ANGLE, MIN_CONE_HALF_ANGLE};
use crate::scene::{Camera, Light, LightKind, Sky};

/// What the reference renders; each matches the GPU output of the same name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ReferenceOutput {
    /// (1/π) ∫ V_r(p, ω)(n·ω) dω, 1 = open.
    Ao,
    /// 1 − (1/π) ∫ f(r(ω))(n·ω) dω, r(ω) the distance to the first hit, f(r) = 1 − r/R within
    /// the AO radius R and 0 beyond (`RenderSettings::ao_falloff`).
    AoFalloff,
    /// ρ/π · E from every light, hard shadows.
    Direct,
    /// ρ/π · ∫ L(ω)(n·ω) dω with L the emission plus the shadowed direct diffuse radiance of the
    /// surface each direction hits (plus what it reflects of its own gathered light, with
    /// bounces), or the sky's radiance where it hits nothing.
    Indirect,
    /// F(n·v) × the mean of that L over the specular cone (see the module documentation).
    Specular,
}

impl ReferenceOutput {
    /// How this output is shown to FLIP: AO as it is, light tone-mapped like the GPU frame.
    pub fn display(self, exposure: f32) -> Display {
        match self {
            ReferenceOutput::Ao | ReferenceOutput::AoFalloff => Display::Unit,
            ReferenceOutput::Direct | ReferenceOutput::Indirect | ReferenceOutput::Specular => {
                Display::Tonemapped { exposure }
            }
        }
    }

    /// Whether the output is light (exposed and tone-mapped for display), not AO.
    pub fn is_light(self) -> bool {
        self.channels() == 3
    }

    /// Values per pixel: 1 for AO, 3 otherwise.
    pub fn channels(self) -> usize {
        match self {
            ReferenceOutput::Ao | ReferenceOutput::AoFalloff => 1,
            ReferenceOutput::Direct | ReferenceOutput::Indirect | ReferenceOutput::Specular => 3,
        }
    }
}

/// What the reference renders and how well.
#[derive(Clone, Debug)]
pub struct ReferenceSettings {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// AO, direct or indirect.
    pub output: ReferenceOutput,
    /// Directions per pixel (AO, indirect and specular).
    pub samples: u32,
    /// Seeds the per-pixel rotations; the same seed gives the same image.
    pub seed: u64,
    /// AO counts occluders within this distance, world units.
    pub ao_radius: f32,
    /// What a ray that leaves the scene sees (indirect and specular); `None`: nothing.
    pub sky: Option<Sky>,
    /// Diffuse reflections between a light and the pixel's surface (indirect and specular).
    pub bounces: ReferenceBounces,
}

/// How many diffuse reflections the reference follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceBounces {
    /// This many (at least 1: the light a hit reflects directly; 1 is the GPU's default).
    Count(u32),
    /// Every one, paths ended by Russian roulette (see the module documentation).
    All,
}

impl Default for ReferenceBounces {
    fn default() -> Self {
        ReferenceBounces::Count(1)
    }
}

impl std::str::FromStr for ReferenceBounces {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "all" => Ok(ReferenceBounces::All),
            count => match count.parse::<u32>() {
                Ok(0) | Err(_) => Err(format!("bounces: a count from 1 or `all`, not '{text}'")),
                Ok(count) => Ok(ReferenceBounces::Count(count)),
            },
        }
    }
}

/// [`ReferenceBounces::All`]'s paths meet Russian roulette from this reflection on: the first
/// ones, which carry most of the light, are followed whole (less noise).
pub const ROULETTE_START: u32 = 3;

/// No path goes past this many reflections, whatever the roulette says: with albedo 1 it would
/// never end. What it leaves out is at most ρ^64 of the light, 0.99^64 = 53 % for an albedo of
/// 0.99 and below 1e-3 for ρ ≤ 0.9 (every real scene's albedos).
pub const MAX_PATH_REFLECTIONS: u32 = 64;

/// The roulette's survival probability never falls below this, so that a dark albedo does not
/// make a few surviving paths carry huge weights (the probability is the albedo's largest
/// channel otherwise).
const MIN_SURVIVAL: f32 = 0.05;

/// The state of one path past its first hit: the reflections it may still take and its random
/// stream (SplitMix64 of the seed, the pixel and the sample).
struct Path {
    /// Reflections left; `None`: every one (Russian roulette).
    left: Option<u32>,
    /// Reflections taken so far.
    taken: u32,
    random: u64,
}

impl Path {
    fn new(settings: &ReferenceSettings, pixel: u64, sample: u32) -> Self {
        let left = match settings.bounces {
            ReferenceBounces::Count(count) => Some(count.saturating_sub(1)),
            ReferenceBounces::All => None,
        };
        // Hashed once more than the pixel's rotation (square_points), so the streams differ.
        let random = mix(settings.seed ^ mix(mix(pixel) ^ u64::from(sample).rotate_left(32)));
        Path { left, taken: 0, random }
    }

    /// Whether the path reflects once more off a surface of `albedo`, and the weight that
    /// reflection carries (the roulette's inverse survival probability).
    fn reflect(&mut self, albedo: Vec3) -> Option<f32> {
        let weight = match self.left {
            Some(0) => return None,
            Some(left) => {
                self.left = Some(left - 1);
                1.0
            }
            None if self.taken + 1 >= MAX_PATH_REFLECTIONS => return None,
            None if self.taken + 1 >= ROULETTE_START => {
                let survival = albedo.max_element().clamp(MIN_SURVIVAL, 1.0);
                if unit_float(&mut self.random) >= survival {
                    return None;
                }
                1.0 / survival
            }
            None => 1.0,
        };
        self.taken += 1;
        Some(weight)
    }

    /// A cosine-weighted direction about the unit normal `n`.
    fn direction(&mut self, n: Vec3) -> Vec3 {
        let u = Vec2::new(unit_float(&mut self.random), unit_float(&mut self.random));
        lift(n, u)
    }
}

/// A rendered image: `channels` values per pixel, row 0 at the top, NaN where the pixel sees no
/// geometry (as in the GPU frame's linear output).
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Values per pixel.
    pub channels: usize,
    /// `channels` values per pixel, rows top to bottom.
    pub values: Vec<f32>,
}

/// The estimated error of a reference image from its own sampling noise, measured from two
/// independent seeds: for the image that averages them, the per-value error has the standard
/// deviation |a − b| / 2 (each estimate's is |a − b| / √2, halved again by √2 for the mean).
#[derive(Clone, Copy, Debug, Default)]
pub struct ReferenceNoise {
    /// Estimated RMS error of the averaged image.
    pub rmse: f64,
    /// Estimated mean absolute error of the averaged image.
    pub mae: f64,
}

/// The ray through the centre of pixel (x, y) (column x + 0.5, row y + 0.5, row 0 at the top):
/// its origin and unit direction. A perspective camera's rays start at the camera; an
/// orthographic camera's are parallel to its view, each from its pixel on the camera's plane.
pub fn primary_ray(camera: &Camera, width: u32, height: u32, x: u32, y: u32) -> (Vec3, Vec3) {
    let right = camera.forward.cross(camera.up).normalize();
    let up = right.cross(camera.forward).normalize();
    let aspect = width as f32 / height as f32;
    let u = (x as f32 + 0.5) / width as f32 * 2.0 - 1.0;
    let v = 1.0 - (y as f32 + 0.5) / height as f32 * 2.0;
    match camera.orthographic {
        Some(half_height) => (camera.position + (right * u * aspect + up * v) * half_height, camera.forward),
        None => {
            let tan = (0.5 * camera.fov_y).tan();
            (camera.position, (camera.forward + (right * u * aspect + up * v) * tan).normalize())
        }
    }
}

/// Renders `settings.output`; `progress` is called with 1 after each finished row.
pub fn render(
    scene: &RayScene,
    camera: &Camera,
    lights: &[Light],
    settings: &ReferenceSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> ReferenceImage {
    let channels = settings.output.channels();
    let row_values = settings.width as usize * channels;
    let mut values = vec![f32::NAN; row_values * settings.height as usize];
    values.par_chunks_mut(row_values).enumerate().for_each(|(y, row)| {
        for x in 0..settings.width {
            let (origin, direction) = primary_ray(camera, settings.width, settings.height, x, y as u32);
            if let Some((_, surface)) = scene.nearest(origin, direction, f32::INFINITY) {
                let pixel = u64::from(y as u32) * u64::from(settings.width) + u64::from(x);
                let value = shade(scene, lights, settings, &surface, -direction, pixel);
                let start = x as usize * channels;
                row[start..start + channels].copy_from_slice(&value.to_array()[..channels]);
            }
        }
        progress(1);
    });
    ReferenceImage { width: settings.width, height: settings.height, channels, values }
}

/// Renders with `settings.seed` and the next seed and returns their mean with its estimated
/// noise; `progress` counts 2 × height rows.
pub fn render_with_noise(
    scene: &RayScene,
    camera: &Camera,
    lights: &[Light],
    settings: &ReferenceSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> (ReferenceImage, ReferenceNoise) {
    let mut first = render(scene, camera, lights, settings, progress);
    if settings.output == ReferenceOutput::Direct && lights.iter().all(|light| light.size <= 0.0) {
        // Direct light from points and parallel lights has no sampling: both seeds give the
        // same image.
        progress(u64::from(settings.height));
        return (first, ReferenceNoise::default());
    }
    let second_settings = ReferenceSettings { seed: settings.seed.wrapping_add(1), ..settings.clone() };
    let second = render(scene, camera, lights, &second_settings, progress);
    let (mut squared, mut absolute, mut count) = (0.0f64, 0.0f64, 0usize);
    for (a, b) in first.values.iter_mut().zip(&second.values) {
        if a.is_finite() && b.is_finite() {
            let half_difference = f64::from(*a - *b) / 2.0;
            squared += half_difference * half_difference;
            absolute += half_difference.abs();
            count += 1;
            *a = 0.5 * (*a + *b);
        }
    }
    let n = count.max(1) as f64;
    (first, ReferenceNoise { rmse: (squared / n).sqrt(), mae: absolute / n })
}

/// The radiance a ray from `surface` along `direction` brings back: the emission and shadowed
/// direct diffuse light of the surface it hits, and what that surface reflects of the light it
/// gathers while `path` has reflections left; or the sky where it leaves the scene.
fn seen_radiance(
    scene: &RayScene,
    lights: &[Light],
    sky: Option<&Sky>,
    surface: &Surface,
    direction: Vec3,
    path: &mut Path,
) -> Vec3 {
    let mut from = *surface;
    let mut direction = direction;
    let mut throughput = Vec3::ONE;
    let mut radiance = Vec3::ZERO;
    loop {
        match scene.nearest(scene.offset_origin(&from, direction), direction, f32::INFINITY) {
            Some((_, seen)) => {
                let light = irradiance(scene, lights, &seen, &mut LightSampling::Path(path));
                radiance += throughput * (seen.emission + seen.albedo / PI * light);
                let Some(weight) = path.reflect(seen.albedo) else { return radiance };
                // Cosine-weighted: the reflected radiance's estimator is ρ times what the one
                // direction brings back.
                throughput *= seen.albedo * weight;
                direction = path.direction(seen.normal);
                from = seen;
            }
            None => return radiance + throughput * sky.map_or(Vec3::ZERO, |sky| sky.radiance(direction)),
        }
    }
}

fn shade(
    scene: &RayScene,
    lights: &[Light],
    settings: &ReferenceSettings,
    surface: &Surface,
    to_eye: Vec3,
    pixel: u64,
) -> Vec3 {
    match settings.output {
        ReferenceOutput::Direct => {
            surface.albedo / PI * irradiance(scene, lights, surface, &mut LightSampling::Pixel(settings, pixel))
        }
        ReferenceOutput::Ao => {
            let open = hemisphere(surface.normal, settings, pixel)
                .filter(|&direction| {
                    !scene.occluded(scene.offset_origin(surface, direction), direction, settings.ao_radius)
                })
                .count();
            Vec3::splat(open as f32 / settings.samples.max(1) as f32)
        }
        ReferenceOutput::AoFalloff => {
            let radius = settings.ao_radius;
            let occlusion: f32 = hemisphere(surface.normal, settings, pixel)
                .filter_map(|direction| scene.nearest(scene.offset_origin(surface, direction), direction, radius))
                .map(|(distance, _)| (1.0 - distance / radius).max(0.0))
                .sum();
            Vec3::splat(1.0 - occlusion / settings.samples.max(1) as f32)
        }
        ReferenceOutput::Indirect => {
            let gathered: Vec3 = hemisphere(surface.normal, settings, pixel)
                .zip(0..)
                .map(|(direction, sample)| {
                    let path = &mut Path::new(settings, pixel, sample);
                    seen_radiance(scene, lights, settings.sky.as_ref(), surface, direction, path)
                })
                .sum();
            // The cosine-weighted estimator of (1/π) ∫ L (n·ω) dω is the mean of L.
            surface.albedo * gathered / settings.samples.max(1) as f32
        }
        ReferenceOutput::Specular => {
            let n = surface.normal;
            let mirror = 2.0 * n.dot(to_eye) * n - to_eye;
            let alpha = surface.roughness * surface.roughness;
            let half_angle = (alpha * PI / 2.0).clamp(MIN_CONE_HALF_ANGLE, MAX_CONE_HALF_ANGLE);
            let gathered: Vec3 = cone(mirror, half_angle, settings, pixel)
                .zip(0..)
                .filter(|(direction, _)| direction.dot(surface.geometric_normal) > 0.0)
                .map(|(direction, sample)| {
                    let path = &mut Path::new(settings, pixel, sample);
                    seen_radiance(scene, lights, settings.sky.as_ref(), surface, direction, path)
                })
                .sum();
            let f0 = Vec3::splat(0.04).lerp(surface.albedo, surface.metallic);
            let fresnel = f0 + (Vec3::ONE - f0) * (1.0 - n.dot(to_eye).clamp(0.0, 1.0)).powi(5);
            fresnel * gathered / settings.samples.max(1) as f32
        }
    }
}

/// Which directions a light with a size is sampled along: the pixel's stratified set (the
/// direct output), or one from a path's random stream (the light at the hits of indirect and
/// specular paths: unbiased, its noise averaged over the paths).
enum LightSampling<'a> {
    Pixel(&'a ReferenceSettings, u64),
    Path(&'a mut Path),
}

/// The shadowed irradiance of every light at `surface`: C·I times the light's falloff and
/// n·l towards its centre, times the fraction of it the surface sees. For a point or parallel
/// light that is one shadow ray; for a light with a size ([`Light::size`]), the fraction of the
/// directions `sampling` draws uniformly in the solid angle the light subtends that reach it
/// (a direction below the surface's plane counts as hidden: the surface itself covers it).
fn irradiance(scene: &RayScene, lights: &[Light], surface: &Surface, sampling: &mut LightSampling<'_>) -> Vec3 {
    lights
        .iter()
        .map(|light| {
            let (to_light, distance, strength) = match light.kind {
                LightKind::Directional => (-light.direction, f32::INFINITY, 1.0),
                LightKind::Point | LightKind::Spot { .. } => {
                    let offset = light.position - surface.position;
                    let distance = offset.length();
                    if distance <= 0.0 {
                        return Vec3::ZERO;
                    }
                    let to_light = offset / distance;
                    let window = light.range.map_or(1.0, |range| (1.0 - (distance / range).powi(4)).clamp(0.0, 1.0));
                    (to_light, distance, window * spot_falloff(light, to_light) / (distance * distance))
                }
            };
            let cosine = surface.normal.dot(to_light);
            if cosine <= 0.0 || strength <= 0.0 {
                return Vec3::ZERO;
            }
            let visibility = if light.size > 0.0 {
                light_visibility(scene, light, surface, (to_light, distance), sampling)
            } else {
                let origin = scene.offset_origin(surface, to_light);
                if scene.occluded(origin, to_light, distance - scene.ray_offset) { 0.0 } else { 1.0 }
            };
            light.color * light.intensity * cosine * strength * visibility
        })
        .sum()
}

/// The fraction of `light` (of some size; its centre along the unit `to_light`, `distance`
/// away) that `surface` sees, over the directions `sampling` draws in the light's cone.
fn light_visibility(
    scene: &RayScene,
    light: &Light,
    surface: &Surface,
    (to_light, distance): (Vec3, f32),
    sampling: &mut LightSampling<'_>,
) -> f32 {
    if light.kind != LightKind::Directional && distance <= light.size {
        return 1.0; // inside the sphere: it is all around
    }
    let half_angle = light.subtended_half_angle(distance);
    let reaches = |direction: Vec3| {
        if direction.dot(surface.geometric_normal) <= 0.0 {
            return false;
        }
        // How far the direction travels to the sphere's near side (a sun: without end).
        let length = match light.kind {
            LightKind::Directional => f32::INFINITY,
            LightKind::Point | LightKind::Spot { .. } => {
                let along = direction.dot(to_light) * distance;
                let squared = (along * along - (distance * distance - light.size * light.size)).max(0.0);
                (along - squared.sqrt()).max(0.0) - scene.ray_offset
            }
        };
        !scene.occluded(scene.offset_origin(surface, direction), direction, length)
    };
    match sampling {
        LightSampling::Pixel(settings, pixel) => {
            let count = cone(to_light, half_angle, settings, *pixel).filter(|&direction| reaches(direction)).count();
            count as f32 / settings.samples.max(1) as f32
        }
        LightSampling::Path(path) => {
            let u = Vec2::new(unit_float(&mut path.random), unit_float(&mut path.random));
            if reaches(cone_direction(to_light, half_angle, u)) { 1.0 } else { 0.0 }
        }
    }
}

/// KHR_lights_punctual's smooth spot falloff (1 for other lights).
fn spot_falloff(light: &Light, to_light: Vec3) -> f32 {
    let LightKind::Spot { inner_cone_angle, outer_cone_angle } = light.kind else { return 1.0 };
    let (cos_inner, cos_outer) = (inner_cone_angle.cos(), outer_cone_angle.cos());
    // The extension's own floor on the falloff's width.
    let scale = 1.0 / (cos_inner - cos_outer).max(0.001);
    let t = (light.direction.dot(-to_light) * scale - cos_outer * scale).clamp(0.0, 1.0);
    t * t
}

/// `settings.samples` points of the unit square: Roberts' R2 sequence (the plastic number's powers
/// give the best-spread 2D Kronecker lattice) under the pixel's random rotation.
fn square_points(settings: &ReferenceSettings, pixel: u64) -> impl Iterator<Item = Vec2> {
    const PLASTIC: f64 = 1.324_717_957_244_746;
    let steps = Vec2::new((1.0 / PLASTIC) as f32, (1.0 / (PLASTIC * PLASTIC)) as f32);
    let mut state = mix(settings.seed ^ mix(pixel));
    let rotation = Vec2::new(unit_float(&mut state), unit_float(&mut state));
    (0..settings.samples).map(move |i| (rotation + steps * i as f32).fract())
}

/// `settings.samples` cosine-weighted directions about the unit normal `n`.
fn hemisphere(n: Vec3, settings: &ReferenceSettings, pixel: u64) -> impl Iterator<Item = Vec3> {
    square_points(settings, pixel).map(move |u| lift(n, u))
}

/// The point `u` of the unit square as a cosine-weighted direction about the unit normal `n`
/// (the concentric disk lifted onto the hemisphere).
fn lift(n: Vec3, u: Vec2) -> Vec3 {
    let (tangent, bitangent) = tangent_frame(n);
    let disk = concentric_disk(u);
    let z = (1.0 - disk.length_squared()).max(0.0).sqrt();
    (tangent * disk.x + bitangent * disk.y + n * z).normalize()
}

/// `settings.samples` directions uniform in the solid angle of the cone of `half_angle` about the
/// unit `axis`.
fn cone(axis: Vec3, half_angle: f32, settings: &ReferenceSettings, pixel: u64) -> impl Iterator<Item = Vec3> {
    square_points(settings, pixel).map(move |u| cone_direction(axis, half_angle, u))
}

/// The point `u` of the unit square as a direction in the cone of `half_angle` about the unit
/// `axis`, uniform in solid angle.
fn cone_direction(axis: Vec3, half_angle: f32, u: Vec2) -> Vec3 {
    let (tangent, bitangent) = tangent_frame(axis);
    let cosine = 1.0 - u.x * (1.0 - half_angle.cos());
    let sine = (1.0 - cosine * cosine).max(0.0).sqrt();
    let (s, c) = (2.0 * PI * u.y).sin_cos();
    (tangent * (sine * c) + bitangent * (sine * s) + axis * cosine).normalize()
}

/// Shirley and Chiu's area-preserving map of the unit square onto the unit disk.
fn concentric_disk(u: Vec2) -> Vec2 {
    let p = 2.0 * u - 1.0;
    if p == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (radius, angle) =
        if p.x.abs() > p.y.abs() { (p.x, PI / 4.0 * (p.y / p.x)) } else { (p.y, PI / 2.0 - PI / 4.0 * (p.x / p.y)) };
    radius * Vec2::new(angle.cos(), angle.sin())
}

/// Two unit vectors completing the unit `n` to an orthonormal basis (Duff et al. 2017).
fn tangent_frame(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn unit_float(state: &mut u64) -> f32 {
    *state = mix(*state);
    (*state >> 40) as f32 / (1u64 << 24) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_directions_integrate_the_cosine() {
        // E[n·ω] under p(ω) = (n·ω)/π is 2/3.
        let settings = ReferenceSettings {
            width: 1,
            height: 1,
            output: ReferenceOutput::Ao,
            samples: 4096,
            seed: 7,
            ao_radius: 1.0,
            sky: None,
            bounces: ReferenceBounces::Count(1),
        };
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let mean: f32 = hemisphere(n, &settings, 3).map(|w| w.dot(n)).sum::<f32>() / 4096.0;
        assert!((mean - 2.0 / 3.0).abs() < 1e-3, "{mean}");
        assert!(hemisphere(n, &settings, 3).all(|w| w.dot(n) >= -1e-6 && (w.length() - 1.0).abs() < 1e-5));
    }

    #[test]
    fn cone_directions_are_uniform_in_the_cones_solid_angle() {
        // Uniform in solid angle within half-angle θ: E[cos] = (1 + cos θ) / 2, and every
        // direction inside.
        let settings = ReferenceSettings {
            width: 1,
            height: 1,
            output: ReferenceOutput::Specular,
            samples: 4096,
            seed: 2,
            ao_radius: 1.0,
            sky: None,
            bounces: ReferenceBounces::Count(1),
        };
        let axis = Vec3::new(-0.2, 0.9, 0.4).normalize();
        let half_angle = 0.6f32;
        let directions: Vec<Vec3> = cone(axis, half_angle, &settings, 5).collect();
        let mean = directions.iter().map(|w| w.dot(axis)).sum::<f32>() / 4096.0;
        assert!((mean - (1.0 + half_angle.cos()) / 2.0).abs() < 1e-3, "{mean}");
        assert!(directions.iter().all(|w| w.dot(axis) >= half_angle.cos() - 1e-5 && (w.length() - 1.0).abs() < 1e-5));
    }
}
