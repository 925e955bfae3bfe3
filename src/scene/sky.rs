//! Light from outside the scene: radiance by direction, as an equirectangular map with a mip
//! chain that the GPU samples at a cone's aperture and the reference at full resolution.
//!
//! **Mapping.** Direction d (world space, +Y up) lies at u = 1/2 + atan2(d.x, −d.z) / 2π,
//! v = acos(d.y) / π: v = 0 is the zenith, the map's middle row the horizon, u = 1/2 the −Z
//! direction. Level 0 is `2h × h` texels (h a power of two, at most [`MAX_SKY_HEIGHT`]); each
//! further level halves both sides, a texel the solid-angle-weighted mean of the four beneath it
//! (rows near the poles cover less of the sphere), down to 2 × 1 and then 1 × 1.
//!
//! **Sources.** [`Sky::uniform`] (one radiance everywhere: the closed forms of the tests),
//! [`Sky::daylight`] (a clear sky whose glow follows the sun), [`Sky::from_equirect`] (an image the
//! caller decoded, resampled to the map's size; the tools read `.hdr` and `.exr` files). The map
//! is shared ([`Arc`]); [`Sky::intensity`] scales it without a new map, so a frame that only
//! changes the intensity uploads nothing.

use std::f32::consts::PI;
use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::error::{Error, Result};

/// The tallest level 0 a sky map keeps (its width is twice this): 512 × 256 texels resolve the
/// narrowest specular cone's footprint (0.5°, `MIN_CONE_HALF_ANGLE`) to within a texel of 0.7°,
/// in 1.4 MB of half floats with the mip chain.
pub const MAX_SKY_HEIGHT: u32 = 256;

/// The height of level 0 of the analytic daylight sky: its gradient and glow vary over tens of
/// degrees, which 32 rows of 5.6° resolve.
const DAYLIGHT_HEIGHT: u32 = 32;

/// One level of a sky map: `width` × `height` linear RGB radiances, rows from the zenith down.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyLevel {
    /// Texels across (u).
    pub width: u32,
    /// Texels down (v).
    pub height: u32,
    /// Row-major, row 0 at the zenith.
    pub texels: Vec<[f32; 3]>,
}

impl SkyLevel {
    fn texel(&self, x: u32, y: u32) -> Vec3 {
        Vec3::from(self.texels[(y * self.width + x) as usize])
    }

    /// Bilinear lookup at (u, v) in [0, 1]², wrapping in u and clamping in v, as the GPU's
    /// sampler does (texel centres at (i + 1/2) / size).
    pub fn bilinear(&self, uv: Vec2) -> Vec3 {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (uv.y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f32| (i as i64).rem_euclid(i64::from(self.width)) as u32;
        let (xa, xb) = (wrap(x0), wrap(x0 + 1.0));
        let (ya, yb) = (y0 as u32, (y0 as u32 + 1).min(self.height - 1));
        let top = self.texel(xa, ya).lerp(self.texel(xb, ya), fx);
        let bottom = self.texel(xa, yb).lerp(self.texel(xb, yb), fx);
        top.lerp(bottom, fy)
    }

    /// The next coarser level: each texel the solid-angle-weighted mean of the (up to) four
    /// beneath it.
    fn coarser(&self) -> SkyLevel {
        let (width, height) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let (step_x, step_y) = (self.width / width, self.height / height);
        let row_weight = |y: u32| ((y as f32 + 0.5) / self.height as f32 * PI).sin();
        let mut texels = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            for x in 0..width {
                let (mut sum, mut weights) = (Vec3::ZERO, 0.0);
                for dy in 0..step_y {
                    for dx in 0..step_x {
                        let w = row_weight(y * step_y + dy);
                        sum += w * self.texel(x * step_x + dx, y * step_y + dy);
                        weights += w;
                    }
                }
                texels.push((sum / weights).to_array());
            }
        }
        SkyLevel { width, height, texels }
    }
}

/// A sky map's mip chain, level 0 first.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyMap {
    /// What the sky is, for messages and the pass list.
    pub name: String,
    /// Level 0 (`2h × h`) down to 1 × 1.
    pub levels: Vec<SkyLevel>,
    /// For [`Sky::daylight`], the direction of the sun it was made for (its glow faces it).
    pub daylight_sun: Option<Vec3>,
}

impl SkyMap {
    fn with_top(name: String, top: SkyLevel) -> SkyMap {
        let mut levels = vec![top];
        while levels.last().is_some_and(|level| level.width > 1) {
            let next = levels.last().map(SkyLevel::coarser).into_iter();
            levels.extend(next);
        }
        SkyMap { name, levels, daylight_sun: None }
    }

    /// The largest radiance component in the map (what the GPU's half floats are scaled by).
    pub fn brightest(&self) -> f32 {
        self.levels[0].texels.iter().flatten().copied().fold(0.0, f32::max)
    }
}

/// The radiance that comes from outside the scene: a map ([`SkyMap`]) times an intensity.
#[derive(Clone, Debug)]
pub struct Sky {
    /// The map, shared by every copy of the settings that name it.
    pub map: Arc<SkyMap>,
    /// Multiplies the map's radiance (1: as the map holds it).
    pub intensity: f32,
}

impl PartialEq for Sky {
    fn eq(&self, other: &Self) -> bool {
        self.intensity == other.intensity && (Arc::ptr_eq(&self.map, &other.map) || self.map == other.map)
    }
}

/// Where direction `d` (unit) lies in the sky map, in [0, 1]² (see the module documentation).
pub fn sky_uv(d: Vec3) -> Vec2 {
    Vec2::new(0.5 + d.x.atan2(-d.z) / (2.0 * PI), d.y.clamp(-1.0, 1.0).acos() / PI)
}

/// The unit direction at (u, v) of the sky map (the inverse of [`sky_uv`]).
pub fn sky_direction(uv: Vec2) -> Vec3 {
    let (polar, azimuth) = (uv.y * PI, (uv.x - 0.5) * 2.0 * PI);
    Vec3::new(polar.sin() * azimuth.sin(), polar.cos(), -polar.sin() * azimuth.cos())
}

impl Sky {
    /// The same `radiance` from every direction.
    pub fn uniform(radiance: Vec3) -> Result<Sky> {
        let top = SkyLevel { width: 2, height: 1, texels: vec![radiance.to_array(); 2] };
        Sky::checked(SkyMap::with_top(format!("uniform sky {radiance}"), top))
    }

    /// A clear daylight sky for a sun whose light travels along `sun_direction`: blue at the
    /// zenith, paler toward the horizon, brighter toward the sun (the sun's own disc is the
    /// directional light, not part of the sky), and a dim ground below the horizon. Its zenith
    /// luminance is about 0.1 and the irradiance it gives an open horizontal surface about 0.5 in
    /// luminance (bluish: 0.27, 0.48, 0.97) for a sun high up, a sixth of the default sun's 3: a
    /// clear day's share of diffuse light.
    pub fn daylight(sun_direction: Vec3) -> Result<Sky> {
        let to_sun = -sun_direction.normalize_or(Vec3::NEG_Y);
        let zenith = Vec3::new(0.05, 0.1, 0.22);
        let horizon = Vec3::new(0.2, 0.23, 0.27);
        let ground = Vec3::new(0.05, 0.045, 0.04);
        let radiance = |d: Vec3| {
            let glow = 1.0 + 2.0 * d.dot(to_sun).max(0.0).powi(8);
            if d.y >= 0.0 {
                zenith.lerp(horizon, (1.0 - d.y).powi(3)) * glow
            } else {
                // Over the first tenth below the horizon the haze fades into the ground.
                horizon.lerp(ground, (-d.y / 0.1).min(1.0)) * (1.0 + (glow - 1.0) * (1.0 + d.y / 0.1).max(0.0))
            }
        };
        let (width, height) = (2 * DAYLIGHT_HEIGHT, DAYLIGHT_HEIGHT);
        let texels = (0..width * height)
            .map(|i| {
                let uv =
                    Vec2::new(((i % width) as f32 + 0.5) / width as f32, ((i / width) as f32 + 0.5) / height as f32);
                radiance(sky_direction(uv)).to_array()
            })
            .collect();
        let map = SkyMap::with_top("daylight sky".into(), SkyLevel { width, height, texels });
        Sky::checked(SkyMap { daylight_sun: Some(sun_direction), ..map })
    }

    /// An equirectangular image (`width` × `height` linear RGB radiances, row 0 at the zenith,
    /// mapped as the module documentation says), resampled bilinearly to a map of height
    /// min(`height` rounded up to a power of two, [`MAX_SKY_HEIGHT`]) and twice that width.
    pub fn from_equirect(name: &str, width: u32, height: u32, texels: &[[f32; 3]]) -> Result<Sky> {
        if width == 0 || height == 0 || texels.len() != (width as usize) * (height as usize) {
            return Err(Error::InvalidArgument(format!(
                "{name}: {} texels for a {width} x {height} sky image",
                texels.len()
            )));
        }
        if let Some(bad) = texels.iter().position(|t| !t.iter().all(|c| c.is_finite() && *c >= 0.0)) {
            return Err(Error::InvalidArgument(format!(
                "{name}: texel ({}, {}) is {:?}; sky radiance must be finite and not negative",
                bad as u32 % width,
                bad as u32 / width,
                texels[bad]
            )));
        }
        let source = SkyLevel { width, height, texels: texels.to_vec() };
        let map_height = height.next_power_of_two().min(MAX_SKY_HEIGHT);
        let map_width = 2 * map_height;
        let texels = (0..map_width * map_height)
            .map(|i| {
                let x = ((i % map_width) as f32 + 0.5) / map_width as f32;
                let y = ((i / map_width) as f32 + 0.5) / map_height as f32;
                source.bilinear(Vec2::new(x, y)).to_array()
            })
            .collect();
        Sky::checked(SkyMap::with_top(name.into(), SkyLevel { width: map_width, height: map_height, texels }))
    }

    /// The same map at `intensity`.
    pub fn with_intensity(self, intensity: f32) -> Sky {
        Sky { intensity, ..self }
    }

    fn checked(map: SkyMap) -> Result<Sky> {
        let top = &map.levels[0];
        if let Some(bad) = top.texels.iter().position(|t| !t.iter().all(|c| c.is_finite() && *c >= 0.0)) {
            return Err(Error::InvalidArgument(format!(
                "{}: texel ({}, {}) is {:?}; sky radiance must be finite and not negative",
                map.name,
                bad as u32 % top.width,
                bad as u32 / top.width,
                top.texels[bad]
            )));
        }
        Ok(Sky { map: Arc::new(map), intensity: 1.0 })
    }

    /// Refuses an intensity that is negative or not finite.
    pub fn validate(&self) -> Result<()> {
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(Error::InvalidArgument(format!(
                "{}: intensity {} must be finite and not negative",
                self.map.name, self.intensity
            )));
        }
        Ok(())
    }

    /// The radiance from unit direction `d` at full resolution (level 0, bilinear): what a ray
    /// that leaves the scene along `d` sees.
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        self.intensity * self.map.levels[0].bilinear(sky_uv(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_map_coordinates_invert_each_other() {
        for i in 0..200 {
            let uv = Vec2::new((i as f32 * 0.618_034).fract(), 0.01 + 0.98 * (i as f32 * 0.754_877).fract());
            let back = sky_uv(sky_direction(uv));
            let du = (back.x - uv.x).abs();
            assert!(du.min(1.0 - du) < 1e-4 && (back.y - uv.y).abs() < 1e-4, "{uv} -> {back}");
        }
        assert!((sky_uv(Vec3::Y).y).abs() < 1e-6 && (sky_uv(Vec3::NEG_Z) - Vec2::new(0.5, 0.5)).length() < 1e-6);
    }

    #[test]
    fn a_uniform_sky_is_uniform_at_every_level() {
        let sky = Sky::uniform(Vec3::new(0.5, 1.0, 2.0)).expect("sky").with_intensity(3.0);
        for d in [Vec3::X, Vec3::NEG_Y, Vec3::new(0.3, 0.4, -0.866).normalize()] {
            assert!((sky.radiance(d) - Vec3::new(1.5, 3.0, 6.0)).length() < 1e-6);
        }
        assert_eq!(sky.map.levels.len(), 2);
    }

    #[test]
    fn the_mip_chain_keeps_the_mean_over_the_sphere() {
        // The solid-angle-weighted mean of every level is the sky's mean radiance: a texel of a
        // coarser level is the weighted mean of those beneath it.
        let sky = Sky::daylight(Vec3::new(0.3, -1.0, 0.2)).expect("sky");
        let mean = |level: &SkyLevel| {
            let (mut sum, mut weights) = (Vec3::ZERO, 0.0);
            for y in 0..level.height {
                let w = ((y as f32 + 0.5) / level.height as f32 * PI).sin();
                for x in 0..level.width {
                    sum += w * level.texel(x, y);
                    weights += w;
                }
            }
            sum / weights
        };
        let top = mean(&sky.map.levels[0]);
        // The 2 x 1 level's rows sit at the equator: each is exactly its half's weighted mean.
        for level in &sky.map.levels[..sky.map.levels.len() - 1] {
            assert!(
                (mean(level) - top).abs().max_element() < 0.03 * top.max_element(),
                "{}x{}",
                level.width,
                level.height
            );
        }
    }

    #[test]
    fn daylight_is_blue_above_dim_below_and_brighter_toward_the_sun() {
        let sun = Vec3::new(0.0, -0.5, -0.866);
        let sky = Sky::daylight(sun).expect("sky");
        let zenith = sky.radiance(Vec3::Y);
        assert!(zenith.z > zenith.x && (0.05..0.3).contains(&zenith.max_element()), "{zenith}");
        assert!(sky.radiance(Vec3::NEG_Y).max_element() < 0.5 * zenith.max_element());
        let toward = Vec3::new(0.0, 0.5, 0.866);
        assert!(sky.radiance(toward).length() > 1.5 * sky.radiance(Vec3::new(0.0, 0.5, -0.866)).length());
        // It names its sun, which the demo follows when the sun moves; other skies name none.
        assert_eq!(sky.map.daylight_sun, Some(sun));
        assert_eq!(Sky::uniform(Vec3::ONE).expect("sky").map.daylight_sun, None);
    }

    #[test]
    fn bad_images_and_intensities_are_refused_with_their_name() {
        let error = Sky::from_equirect("night.hdr", 2, 1, &[[0.0; 3]]).expect_err("too few texels");
        assert!(error.to_string().contains("night.hdr"), "{error}");
        let error = Sky::from_equirect("nan.exr", 2, 1, &[[0.0; 3], [f32::NAN, 0.0, 0.0]]).expect_err("NaN");
        assert!(error.to_string().contains("nan.exr") && error.to_string().contains("(1, 0)"), "{error}");
        let sky = Sky::uniform(Vec3::ONE).expect("sky").with_intensity(-1.0);
        assert!(sky.validate().is_err() && sky.clone().with_intensity(1e6).validate().is_ok());
    }

    #[test]
    fn images_are_resampled_to_a_power_of_two_within_the_limit() {
        let texels = vec![[1.0, 0.5, 0.25]; 300 * 150];
        let sky = Sky::from_equirect("wide", 300, 150, &texels).expect("sky");
        let top = &sky.map.levels[0];
        assert_eq!((top.width, top.height), (512, 256));
        assert!((sky.radiance(Vec3::X) - Vec3::new(1.0, 0.5, 0.25)).length() < 1e-6);
        assert_eq!(sky.map.levels.last().map(|l| (l.width, l.height)), Some((1, 1)));
    }
}
