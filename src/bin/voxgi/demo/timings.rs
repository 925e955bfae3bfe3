//! Live per-pass statistics of the demo: which passes each frame ran (the camera moving runs
//! the G-buffer, the cones and the composite; the light moving adds injection and filtering),
//! their GPU time by timestamps, and the frame time by the host clock between presents.

use std::time::{Duration, Instant};

use voxgi::vk::{PassRecord, PassTiming};

use crate::render::group_name;

#[derive(Clone, Debug, Default)]
struct PassRow {
    name: String,
    /// Frames of the interval that ran the pass.
    frames: u32,
    /// Frames of the interval that skipped it.
    skipped: u32,
    /// Sum over those frames of its GPU milliseconds.
    gpu_ms: f64,
    /// Why it was skipped the last time it was.
    last_skip: Option<String>,
}

/// Statistics since the last printed table.
pub struct FrameStats {
    rows: Vec<PassRow>,
    /// Frames whose passes completed in the interval.
    completed: u32,
    /// Presents in the interval after the first, and the host seconds between them.
    frames: u32,
    frame_seconds: f64,
    since: Instant,
    /// How often the table is printed.
    interval: Duration,
    last_present: Option<Instant>,
    /// The passes and GPU time of the latest completed frame, for the title.
    pub latest: Vec<PassTiming>,
}

impl FrameStats {
    pub fn new(interval: Duration) -> Self {
        Self {
            interval,
            rows: Vec::new(),
            completed: 0,
            frames: 0,
            frame_seconds: 0.0,
            since: Instant::now(),
            last_present: None,
            latest: Vec::new(),
        }
    }

    /// A frame was presented now.
    pub fn presented(&mut self) {
        let now = Instant::now();
        if let Some(last) = self.last_present.replace(now) {
            self.frame_seconds += (now - last).as_secs_f64();
            self.frames += 1;
        }
    }

    /// A frame's passes completed with `timings` (one per recorded pass, in order).
    pub fn completed(&mut self, passes: &[PassRecord], timings: &[PassTiming]) {
        self.completed += 1;
        let mut timed = timings.iter();
        let mut latest: Vec<PassTiming> = Vec::new();
        let mut seen: Vec<String> = Vec::new();
        for pass in passes {
            let name = group_name(&pass.name);
            // "light views (6 x 1024^2)" when it runs, "light views" when skipped: one row.
            let key = base_name(&name);
            let index = match self.rows.iter().position(|r| base_name(&r.name) == key) {
                Some(index) => index,
                None => {
                    self.rows.push(PassRow { name: name.clone(), ..Default::default() });
                    self.rows.len() - 1
                }
            };
            let row = &mut self.rows[index];
            match &pass.skipped {
                Some(reason) => {
                    row.last_skip = Some(reason.clone());
                    row.skipped += 1;
                }
                None => {
                    row.name = name.clone();
                    let ms = timed.next().map_or(0.0, |t| t.milliseconds);
                    row.gpu_ms += ms;
                    if !seen.contains(&name) {
                        row.frames += 1;
                        seen.push(name.clone());
                    }
                    match latest.iter_mut().find(|t| t.name == name) {
                        Some(t) => t.milliseconds += ms,
                        None => latest.push(PassTiming { name, milliseconds: ms }),
                    }
                }
            }
        }
        self.latest = latest;
    }

    /// Mean host milliseconds between presents, and frames per second, over the interval.
    pub fn frame_time(&self) -> Option<(f64, f64)> {
        (self.frames > 0).then(|| {
            let ms = self.frame_seconds * 1e3 / f64::from(self.frames);
            (ms, 1e3 / ms)
        })
    }

    /// Whether the table is due.
    pub fn due(&self) -> bool {
        self.since.elapsed() >= self.interval
    }

    /// The window title: the view, the frame rate and the latest frame's costliest passes.
    pub fn title(&self, view: &str) -> String {
        let mut passes = self.latest.clone();
        passes.sort_by(|a, b| b.milliseconds.total_cmp(&a.milliseconds));
        let top: Vec<String> = passes.iter().take(4).map(|p| format!("{} {:.1}", p.name, p.milliseconds)).collect();
        let rate = self.frame_time().map_or(String::new(), |(ms, fps)| format!(" — {fps:.1} FPS, {ms:.1} ms"));
        format!("voxgi — {view}{rate} — GPU ms: {}", top.join(" | "))
    }

    /// Prints the table of the interval and starts a new one.
    pub fn print_and_reset(&mut self, device: &str, software: bool) {
        let interval = self.since.elapsed().as_secs_f64();
        match self.frame_time() {
            Some((ms, fps)) => println!(
                "\n{} frames in {interval:.1} s on {device}: {ms:.1} ms per frame ({fps:.1} FPS, host clock between presents)",
                self.frames
            ),
            None => println!("\nno frame presented in the last {interval:.1} s on {device}"),
        }
        let note = if software { " (timestamps; this CPU driver's miss compute work)" } else { " (timestamps)" };
        println!("  {:<40} {:>14} {:>14}", "pass", "ran in frames", "GPU ms / run");
        println!("  (GPU ms{note})");
        let frames = self.completed;
        for row in &self.rows {
            let ran = if row.frames == 0 {
                format!("  {:<40} {:>5} of {:<5} {:>14}", row.name, 0, frames, "")
            } else {
                let mean = row.gpu_ms / f64::from(row.frames);
                format!("  {:<40} {:>5} of {:<5} {mean:>14.3}", row.name, row.frames, frames)
            };
            match (&row.last_skip, row.skipped) {
                (Some(reason), skipped) if skipped > 0 => println!("{ran}  skipped in {skipped}: {reason}"),
                _ => println!("{ran}"),
            }
        }
        *self = Self {
            last_present: self.last_present,
            latest: std::mem::take(&mut self.latest),
            ..Self::new(self.interval)
        };
    }
}

/// A pass's name without its parenthesised details.
fn base_name(name: &str) -> &str {
    name.split(" (").next().unwrap_or(name)
}
