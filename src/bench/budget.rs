//! `--budget-ms`: from a sweep's JSON for a scene, the setting with the least error whose frame
//! time fits the budget.

use serde_json::Value;

use crate::error::{Error, Result};
use crate::gi::{Averaging, StructureKind};

use super::sweep::Setting;

/// The pick and why.
#[derive(Clone, Debug)]
pub struct BudgetChoice {
    /// The setting picked.
    pub setting: Setting,
    /// Its measured frame time (lights changed).
    pub frame_ms: f64,
    /// Its mean FLIP of AO and indirect light.
    pub score: f64,
    /// The measured device and scene the sweep ran on.
    pub device: String,
    /// The scene the sweep measured.
    pub scene: String,
    /// Settings in the file, and how many fit the budget.
    pub candidates: usize,
    /// How many of them fit the budget.
    pub fitting: usize,
}

fn field<'a>(value: &'a Value, key: &str, file: &str) -> Result<&'a Value> {
    value.get(key).ok_or_else(|| Error::InvalidArgument(format!("{file}: a sweep row has no '{key}'")))
}

/// A flag a sweep row may lack (written before the flag existed): off then; anything but a bool
/// is refused.
fn flag(value: &Value, key: &str, file: &str) -> Result<bool> {
    value.get(key).map_or(Ok(false), |v| {
        v.as_bool().ok_or_else(|| Error::InvalidArgument(format!("{file}: '{key}' is {v}, not true or false")))
    })
}

fn number(value: &Value, key: &str, file: &str) -> Result<f64> {
    field(value, key, file)?
        .as_f64()
        .filter(|v| v.is_finite())
        .ok_or_else(|| Error::InvalidArgument(format!("{file}: '{key}' is not a finite number")))
}

fn setting_of(value: &Value, file: &str) -> Result<Setting> {
    let structure = match field(value, "structure", file)?.as_str() {
        Some("octree") => StructureKind::Octree,
        Some("dense") => StructureKind::Dense,
        other => return Err(Error::InvalidArgument(format!("{file}: unknown structure {other:?}"))),
    };
    let averaging = match value.get("averaging").and_then(Value::as_str) {
        None | Some("exact") => Averaging::ExactSums,
        Some("running_mean") => Averaging::RunningMean,
        Some(other) => return Err(Error::InvalidArgument(format!("{file}: unknown averaging '{other}'"))),
    };
    Ok(Setting {
        averaging,
        label: field(value, "label", file)?.as_str().unwrap_or("").to_owned(),
        resolution: number(value, "resolution", file)? as u32,
        structure,
        cones: number(value, "cones", file)? as u32,
        step: number(value, "step", file)? as f32,
        offset: number(value, "offset", file)? as f32,
        anisotropic: field(value, "anisotropic", file)?.as_bool().unwrap_or(true),
        // Sweeps written before leaves had lit-side lobes radiated isotropically.
        lit_side_lobes: flag(value, "lit_side_lobes", file)?,
        // ... and before kernels were clipped sampled the cone's diameter throughout.
        clip_kernels: flag(value, "clip_kernels", file)?,
        // ... and traced one layout for every pixel before cones were interleaved.
        interleaved_cones: flag(value, "interleaved_cones", file)?,
        // ... and counted every occluder within the AO radius whole.
        ao_falloff: flag(value, "ao_falloff", file)?,
        // Sweeps written before the stride was a setting injected every texel.
        injection_stride: match value.get("injection_stride") {
            None => 1,
            Some(_) => number(value, "injection_stride", file)? as u32,
        },
        // ... and kept RGBA16F radiance bricks before packing them was.
        packed_radiance: flag(value, "packed_radiance", file)?,
        // ... and shadowed every light by its shadow maps before lights had a size.
        soft_shadows: flag(value, "soft_shadows", file)?,
        // ... and bounced the light once before bounces were a setting; null: the bench's own.
        bounces: match value.get("bounces") {
            None | Some(Value::Null) => None,
            Some(_) => Some(number(value, "bounces", file)? as u32),
        },
    })
}

/// Picks from `sweep` (the JSON `voxgi bench` writes, read from `file`) the least-score row
/// whose frame time is at most `budget_ms`.
pub fn choose(sweep: &Value, file: &str, budget_ms: f64) -> Result<BudgetChoice> {
    let rows = sweep
        .get("sweep")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::InvalidArgument(format!("{file}: no 'sweep' array (write one with voxgi bench)")))?;
    let mut best: Option<(Setting, f64, f64)> = None;
    let mut fitting = 0;
    for row in rows {
        let frame_ms = number(row, "frame_ms", file)?;
        let score = number(row, "score", file)?;
        // A budget trades speed for error within one AO definition: distance falloff is another.
        let falloff = row.get("setting").and_then(|s| s.get("ao_falloff")).and_then(Value::as_bool) == Some(true);
        if frame_ms > budget_ms || falloff {
            continue;
        }
        fitting += 1;
        if best.as_ref().is_none_or(|(_, _, s)| score < *s) {
            best = Some((setting_of(field(row, "setting", file)?, file)?, frame_ms, score));
        }
    }
    let text = |key: &str| sweep.get(key).and_then(Value::as_str).unwrap_or("unknown").to_owned();
    let Some((setting, frame_ms, score)) = best else {
        let fastest =
            rows.iter().filter_map(|r| r.get("frame_ms").and_then(Value::as_f64)).fold(f64::INFINITY, f64::min);
        return Err(Error::InvalidArgument(format!(
            "{file}: no setting fits {budget_ms} ms; the fastest measured takes {fastest:.1} ms on {}",
            text("device")
        )));
    };
    Ok(BudgetChoice {
        setting,
        frame_ms,
        score,
        device: text("device"),
        scene: text("scene"),
        candidates: rows.len(),
        fitting,
    })
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    fn row(label: &str, frame_ms: f64, score: f64) -> Value {
        json!({
            "setting": { "label": label, "resolution": 64, "structure": "octree", "averaging": "exact",
                         "cones": 6, "step": 0.5, "offset": 2.0, "anisotropic": true },
            "frame_ms": frame_ms, "score": score,
        })
    }

    #[test]
    fn the_least_error_that_fits_the_budget_is_chosen() {
        let sweep = json!({ "device": "test device", "scene": "box",
            "sweep": [row("fast", 10.0, 0.5), row("good", 40.0, 0.2), row("best", 90.0, 0.1)] });
        let choice = choose(&sweep, "bench.json", 50.0).expect("a setting fits");
        assert_eq!((choice.setting.label.as_str(), choice.fitting, choice.candidates), ("good", 2, 3));
        assert_eq!(choose(&sweep, "bench.json", 1000.0).expect("fits").setting.label, "best");
        let none = choose(&sweep, "bench.json", 5.0).expect_err("nothing fits 5 ms").to_string();
        assert!(none.contains("10.0 ms") && none.contains("test device"), "{none}");
        // A row without a stride (written before it was a setting) injected every texel; one
        // with it keeps it.
        assert_eq!(choice.setting.injection_stride, 1);
        let mut strided = row("strided", 20.0, 0.1);
        strided["setting"]["injection_stride"] = json!(4);
        let sweep = json!({ "sweep": [row("fast", 10.0, 0.5), strided] });
        assert_eq!(choose(&sweep, "bench.json", 50.0).expect("fits").setting.injection_stride, 4);
        // Likewise packed radiance: absent is false, present is kept, anything but a bool refused.
        assert!(!choice.setting.packed_radiance);
        let mut packed = row("packed", 20.0, 0.1);
        packed["setting"]["packed_radiance"] = json!(true);
        let sweep = json!({ "sweep": [row("fast", 10.0, 0.5), packed.clone()] });
        assert!(choose(&sweep, "bench.json", 50.0).expect("fits").setting.packed_radiance);
        packed["setting"]["packed_radiance"] = json!("yes");
        let message = choose(&json!({ "sweep": [packed] }), "bench.json", 50.0).expect_err("not a bool").to_string();
        assert!(message.contains("bench.json") && message.contains("packed_radiance"), "{message}");
    }

    #[test]
    fn a_setting_with_ao_falloff_is_never_chosen() {
        // Its AO was measured against another definition's reference: not comparable.
        let mut falloff = row("falloff", 10.0, 0.01);
        falloff["setting"]["ao_falloff"] = json!(true);
        let sweep = json!({ "sweep": [falloff, row("binary", 20.0, 0.2)] });
        let choice = choose(&sweep, "bench.json", 50.0).expect("the binary row fits");
        assert_eq!((choice.setting.label.as_str(), choice.fitting), ("binary", 1));
        assert!(!choice.setting.ao_falloff);
    }

    #[test]
    fn a_file_without_a_sweep_or_with_bad_rows_is_refused() {
        let message = choose(&json!({ "passes": [] }), "bench.json", 50.0).expect_err("no sweep").to_string();
        assert!(message.contains("bench.json") && message.contains("sweep"), "{message}");
        let bad = json!({ "sweep": [{ "frame_ms": "slow", "score": 0.1 }] });
        let message = choose(&bad, "bench.json", 50.0).expect_err("bad row").to_string();
        assert!(message.contains("frame_ms"), "{message}");
    }
}
