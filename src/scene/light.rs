//! Punctual lights (`KHR_lights_punctual`).
//!
//! **Units.** The extension gives point and spot intensities in candela (lm/sr) and
//! directional ones in lux (lm/m²). voxgi uses the numbers as they are, in one consistent
//! photometric scale: a point light of I cd lights a surface facing it at distance d with
//! E = C·I / d² lux, a sun of I lux with E = C·I, and a diffuse surface of albedo ρ then has
//! the luminance ρE/π in nits (cd/m²) — the unit of every linear output, of the sky's
//! radiance, and of emissive materials (glTF leaves `emissiveFactor` × `KHR_materials_emissive_strength`
//! without a unit; voxgi reads it as nits). No conversion factor exists anywhere to drift: the
//! shaders, the injection and the reference renderer all compute E from C·I alone. Luminance
//! spans many orders between files — a 6,830-lux sun leaves a white wall near 2,000 nits, a
//! 1-cd lamp 3 m away 0.035 — which auto exposure absorbs
//! ([`crate::gi::RenderSettings::auto_exposure`]), and which voxgi stores relative to the
//! brightest light so that its half floats neither overflow nor underflow
//! ([`crate::gi::radiance_scale`]).

use glam::Vec3;

/// The three `KHR_lights_punctual` types.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// Radiates C·I per steradian in every direction.
    Point,
    /// A point light limited to a cone around `direction`, with the extension's smooth falloff
    /// between the inner and the outer cone angle (radians from the axis).
    Spot {
        /// Full intensity within this angle of the axis.
        inner_cone_angle: f32,
        /// No light beyond this angle.
        outer_cone_angle: f32,
    },
    /// Parallel light along `direction` with irradiance C·I on a surface facing it.
    Directional,
}

/// A light placed in the world.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// A name for messages.
    pub name: String,
    /// Point, spot or directional.
    pub kind: LightKind,
    /// Linear RGB colour C.
    pub color: Vec3,
    /// Intensity I: C·I is the radiant intensity (point, spot) per steradian or the irradiance
    /// (directional).
    pub intensity: f32,
    /// Distance at which a point or spot light's window falls to zero (glTF `range`); `None`:
    /// no cutoff.
    pub range: Option<f32>,
    /// World position (point and spot lights).
    pub position: Vec3,
    /// Unit direction the light shines along (glTF: the node's −Z axis).
    pub direction: Vec3,
    /// How large the light is, which softens its shadows and nothing else (a surface that sees
    /// all of it gets the punctual light's irradiance): the radius of a sphere, world units, for
    /// point and spot lights; the angular diameter, radians, for a directional light (the sun's
    /// is 0.0093). 0: a point or parallel light, whose shadows are hard. glTF has no such
    /// property: loaded lights are points.
    pub size: f32,
}

/// A directional light's angular diameter is at most this (π/2, radians): a light wider than
/// a quarter of the sky is a sky, and a cone-traced shadow that wide would sample coarse cells
/// along one axis.
pub const MAX_LIGHT_ANGULAR_DIAMETER: f32 = std::f32::consts::FRAC_PI_2;

impl Light {
    /// A point light without a range cutoff.
    pub fn point(name: &str, position: Vec3, color: Vec3, intensity: f32) -> Self {
        Self {
            name: name.into(),
            kind: LightKind::Point,
            color,
            intensity,
            range: None,
            position,
            direction: Vec3::NEG_Y,
            size: 0.0,
        }
    }

    /// A directional light shining along `direction` (normalised here).
    pub fn directional(name: &str, direction: Vec3, color: Vec3, intensity: f32) -> Self {
        Self {
            name: name.into(),
            kind: LightKind::Directional,
            color,
            intensity,
            range: None,
            position: Vec3::ZERO,
            direction: direction.normalize_or_zero(),
            size: 0.0,
        }
    }

    /// Why the light cannot be used, if it cannot.
    pub fn validate(&self) -> Result<(), String> {
        let finite = self.color.is_finite()
            && self.intensity.is_finite()
            && self.position.is_finite()
            && self.direction.is_finite()
            && self.size.is_finite()
            && self.range.is_none_or(f32::is_finite);
        if !finite {
            return Err("has a non-finite colour, intensity, range, position, direction or size".into());
        }
        if self.intensity < 0.0 || self.color.min_element() < 0.0 {
            return Err(format!("has a negative colour {} or intensity {}", self.color, self.intensity));
        }
        if self.range.is_some_and(|r| r <= 0.0) {
            return Err("has a range that is not positive".into());
        }
        if self.size < 0.0 {
            return Err(format!("has a negative size {}", self.size));
        }
        if self.kind == LightKind::Directional && self.size > MAX_LIGHT_ANGULAR_DIAMETER {
            return Err(format!(
                "angular diameter {:.1}° exceeds {:.0}° (MAX_LIGHT_ANGULAR_DIAMETER: a light that wide is a sky)",
                self.size.to_degrees(),
                MAX_LIGHT_ANGULAR_DIAMETER.to_degrees()
            ));
        }
        if (self.direction.length() - 1.0).abs() > 1e-3 {
            return Err(format!("direction {} is not a unit vector", self.direction));
        }
        if let LightKind::Spot { inner_cone_angle, outer_cone_angle } = self.kind {
            let valid = inner_cone_angle.is_finite()
                && outer_cone_angle.is_finite()
                && 0.0 <= inner_cone_angle
                && inner_cone_angle < outer_cone_angle
                && outer_cone_angle <= std::f32::consts::FRAC_PI_2;
            if !valid {
                return Err(format!(
                    "spot cone angles {inner_cone_angle} / {outer_cone_angle} must satisfy 0 <= inner < outer <= pi/2"
                ));
            }
        }
        Ok(())
    }

    /// The half-angle of the cone of directions from a point `distance` away towards the light
    /// (its centre, for a sphere): half the angular diameter of a directional light, asin(r / d)
    /// for a sphere of radius r (π/2 from inside it); 0 for a point or parallel light.
    pub fn subtended_half_angle(&self, distance: f32) -> f32 {
        match self.kind {
            LightKind::Directional => 0.5 * self.size,
            LightKind::Point | LightKind::Spot { .. } if self.size <= 0.0 => 0.0,
            LightKind::Point | LightKind::Spot { .. } => (self.size / distance).min(1.0).asin(),
        }
    }

    /// Radiant power reaching the scene is zero: the light can be left out.
    pub fn is_off(&self) -> bool {
        self.intensity == 0.0 || self.color.max_element() == 0.0
    }
}
