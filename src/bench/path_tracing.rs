//! Path tracing at equal error: the CPU reference's own error against its run time, beside the
//! sweep's settings, and the speed-up of cone tracing read off at the default setting's error.
//!
//! The reference renders the view at 1 to 1,024 directions per pixel
//! ([`PATH_TRACING_SAMPLES`]), each timed (rendering alone: its ray-tracing structure is built
//! once beforehand, as voxgi's voxels are before its frames) and scored with the sweep's
//! measures against a [`PATH_TRACING_TRUTH_SAMPLES`]-direction render of another seed. Its
//! error is sampling noise, shrinking with the directions; voxgi's is bias. The speed-up at the
//! default's error is the time the reference needs for the default's FLIP, interpolated
//! log-log between the two renders that bracket it, over the default's steady frame (the
//! reference renders every frame whole, voxgi's steady frame keeps the voxels' light); beyond
//! the renders' range it is a bound.
//!
//! Both run on this machine's CPU cores with a software Vulkan device, so the ratio compares
//! the two on equal hardware; a GPU would change voxgi's side alone.

use std::time::Instant;

use serde_json::{Value, json};

use super::progress::bar;
use super::sweep::{ErrorSummary, SweepRow};
use crate::reference::{RayScene, ReferenceImage, ReferenceOutput, ReferenceSettings, compare, render};
use crate::scene::{Camera, Light};

/// Directions per pixel of the timed renders: powers of four, so that each point halves the
/// noise of the one before.
pub const PATH_TRACING_SAMPLES: [u32; 6] = [1, 4, 16, 64, 256, 1024];

/// Directions per pixel of the render the timed ones are scored against: four times the most
/// of theirs, so that its own noise adds at most an eighth to the error of the finest (errors
/// add in squares: √(1 + 1/4) ≈ 1.12).
pub const PATH_TRACING_TRUTH_SAMPLES: u32 = 4096;

/// The seed of the truth render; the timed renders take the ones after it, so that no two share
/// their directions.
const TRUTH_SEED: u64 = 1 << 20;

/// One timed render.
#[derive(Clone, Copy, Debug)]
pub struct PathTracingPoint {
    /// Directions per pixel.
    pub samples: u32,
    /// Wall clock of the render, s.
    pub seconds: f64,
    /// Its error against the truth render.
    pub error: ErrorSummary,
}

/// The speed-up of the default setting over the reference at equal FLIP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpeedUp {
    /// Read off between two renders.
    Equal(f64),
    /// The default is more accurate than the finest render: at least this.
    AtLeast(f64),
    /// The default is less accurate than one direction per pixel: at most this.
    AtMost(f64),
}

impl SpeedUp {
    fn json(self) -> Value {
        match self {
            SpeedUp::Equal(v) => json!({ "equal": v }),
            SpeedUp::AtLeast(v) => json!({ "at_least": v }),
            SpeedUp::AtMost(v) => json!({ "at_most": v }),
        }
    }
}

/// One output's renders, their truth and the speed-up read off them.
#[derive(Clone, Debug)]
pub struct PathTracingFront {
    /// AO, indirect or specular.
    pub output: ReferenceOutput,
    /// The timed renders, fewest directions first.
    pub points: Vec<PathTracingPoint>,
    /// Wall clock of the truth render, s.
    pub truth_seconds: f64,
    /// At the default setting's FLIP, over its steady frame.
    pub speed_up: Option<SpeedUp>,
}

impl PathTracingFront {
    /// The points as (ms, FLIP), the sweep plot's axes.
    pub fn flip_against_milliseconds(&self) -> Vec<(f64, f64)> {
        self.points.iter().map(|p| (1000.0 * p.seconds, p.error.flip)).collect()
    }

    /// As JSON, for bench.json.
    pub fn json(&self) -> Value {
        json!({
            "output": format!("{:?}", self.output).to_lowercase(),
            "truth_samples": PATH_TRACING_TRUTH_SAMPLES, "truth_seconds": self.truth_seconds,
            "points": self.points.iter().map(|p| json!({ "samples": p.samples, "seconds": p.seconds, "error": p.error.json() })).collect::<Vec<_>>(),
            "speed_up_at_default_flip": self.speed_up.map(SpeedUp::json),
        })
    }
}

/// Renders `settings.output` at every [`PATH_TRACING_SAMPLES`] count and at the truth's, scored
/// with the display the sweep scores that output with, and reads the speed-up at the default
/// row's error (`None` without one).
pub fn measure_path_tracing(
    rays: &RayScene,
    camera: &Camera,
    lights: &[Light],
    settings: &ReferenceSettings,
    exposure: f32,
    default: Option<&SweepRow>,
) -> PathTracingFront {
    let output = settings.output;
    let renders = 1 + PATH_TRACING_SAMPLES.len() as u64;
    let progress = bar(renders * u64::from(settings.height), &format!("path tracing {output:?}"));
    let timed_render = |settings: &ReferenceSettings| -> (ReferenceImage, f64) {
        let started = Instant::now();
        let image = render(rays, camera, lights, settings, &|rows| progress.inc(rows));
        (image, started.elapsed().as_secs_f64())
    };
    let truth_settings =
        ReferenceSettings { samples: PATH_TRACING_TRUTH_SAMPLES, seed: TRUTH_SEED, ..settings.clone() };
    let (truth, truth_seconds) = timed_render(&truth_settings);
    let display = output.display(exposure);
    let points: Vec<PathTracingPoint> = PATH_TRACING_SAMPLES
        .iter()
        .zip(1u64..)
        .map(|(&samples, offset)| {
            let timed = ReferenceSettings { samples, seed: TRUTH_SEED + offset, ..settings.clone() };
            let (image, seconds) = timed_render(&timed);
            let error = compare(&image.values, &truth.values, image.channels, (image.width, image.height), display);
            PathTracingPoint { samples, seconds, error: ErrorSummary::from(&error) }
        })
        .collect();
    progress.finish_and_clear();
    let speed_up = default.and_then(|row| {
        let flip = match output {
            ReferenceOutput::Ao => row.ao.flip,
            ReferenceOutput::Indirect => row.indirect.flip,
            ReferenceOutput::Specular => row.specular?.flip,
            _ => return None,
        };
        let curve: Vec<(f64, f64)> = points.iter().map(|p| (p.seconds, p.error.flip)).collect();
        speed_up_at(&curve, flip, row.steady_ms / 1000.0)
    });
    PathTracingFront { output, points, truth_seconds, speed_up }
}

/// The speed-up over a frame of `frame_seconds` at `error`, from `curve` (seconds, error) in
/// order of rising time: the time at that error interpolated log-log between the two points
/// that bracket it (error falling with time), or a bound beyond them; `None` where the curve is
/// empty or its errors are not positive.
pub fn speed_up_at(curve: &[(f64, f64)], error: f64, frame_seconds: f64) -> Option<SpeedUp> {
    let (first, last) = (curve.first()?, curve.last()?);
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if !positive(frame_seconds) || curve.iter().any(|&(t, e)| !(positive(t) && positive(e))) {
        return None;
    }
    if error >= first.1 {
        return Some(SpeedUp::AtMost(first.0 / frame_seconds));
    }
    for pair in curve.windows(2) {
        let ((t0, e0), (t1, e1)) = (pair[0], pair[1]);
        if error <= e0 && error >= e1 {
            let t = if e0 == e1 {
                t0
            } else {
                let along = (error.ln() - e0.ln()) / (e1.ln() - e0.ln());
                (t0.ln() + along * (t1.ln() - t0.ln())).exp()
            };
            return Some(SpeedUp::Equal(t / frame_seconds));
        }
    }
    Some(SpeedUp::AtLeast(last.0 / frame_seconds))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_up_is_read_off_log_log_between_the_bracketing_renders() {
        // Error halving as time quadruples: e = 0.4 at 1 s, 0.2 at 4 s, 0.1 at 16 s.
        let curve = [(1.0, 0.4), (4.0, 0.2), (16.0, 0.1)];
        let Some(SpeedUp::Equal(at_4)) = speed_up_at(&curve, 0.2, 0.5) else { panic!("no speed-up") };
        assert!((at_4 - 8.0).abs() < 1e-9, "{at_4}");
        // e = 0.4 t^(-1/2) → t = (0.4 / e)², at e = 0.141: 8 s.
        let Some(SpeedUp::Equal(between)) = speed_up_at(&curve, 0.4 / 8f64.sqrt(), 1.0) else { panic!() };
        assert!((between - 8.0).abs() < 1e-9, "{between}");
        assert_eq!(speed_up_at(&curve, 0.5, 2.0), Some(SpeedUp::AtMost(0.5)));
        assert_eq!(speed_up_at(&curve, 0.05, 2.0), Some(SpeedUp::AtLeast(8.0)));
        assert_eq!(speed_up_at(&[], 0.1, 1.0), None);
        assert_eq!(speed_up_at(&curve, 0.1, 0.0), None);
    }
}
