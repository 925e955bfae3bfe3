//! What the benchmarks share: arguments, the benchmark scenes and the Vulkan environment.
#![allow(dead_code)] // each benchmark uses its own subset

use std::path::PathBuf;

use voxgi::passes::voxelize::VoxelPath;
use voxgi::scene::{Material, Scene, cornell, shapes};

/// The value after `name` on the command line, or `default`.
pub fn argument(name: &str, default: &str) -> String {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned()).unwrap_or_else(|| default.to_owned())
}

pub fn flag(name: &str) -> bool {
    std::env::args().any(|a| a == name)
}

/// "cornell" (built in), "sphere" (81,920 triangles) or "sponza" (from `VOXGI_ASSETS`, default
/// ../shared/assets); `None`, with the reason printed, when it cannot be had.
pub fn load_scene(name: &str) -> Option<Scene> {
    match name {
        "cornell" => Some(cornell::cornell_box()),
        "ball" => Some(cornell::cornell_box_with_ball()),
        "sphere" => Some(Scene::from_primitives("sphere", vec![shapes::icosphere(6, 0)], vec![Material::default()])),
        "sponza" => {
            let path = std::env::var_os("VOXGI_ASSETS")
                .map(PathBuf::from)
                .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/assets"))
                .join("sponza/Sponza.gltf");
            voxgi::scene::load_gltf(&path).map_err(|e| println!("skipping Sponza: {e}")).ok()
        }
        other => {
            println!("unknown scene '{other}'");
            None
        }
    }
}

/// The Vulkan loader wants a runtime directory.
pub fn prepare_environment() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // SAFETY: called first in main, before any other thread exists.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
}

/// Writes the benchmark's JSON report to target/voxgi-bench/NAME.json.
pub fn write_report(name: &str, report: &serde_json::Value) -> anyhow::Result<()> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/voxgi-bench");
    std::fs::create_dir_all(&dir)?;
    let out = dir.join(format!("{name}.json"));
    std::fs::write(&out, serde_json::to_string_pretty(report)?)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// The voxelizer paths `--voxelizers` names (default `default`): `gs`, `compute`, `hybrid` (its
/// default split), `hybrid:N` (split at N columns, the default shared side) or `hybrid:N:M`
/// (split at N, shared above M columns), each with its name.
pub fn voxel_paths(default: &str) -> anyhow::Result<Vec<(String, VoxelPath)>> {
    argument("--voxelizers", default)
        .split(',')
        .map(|name| match name {
            "gs" => Ok((name.to_owned(), VoxelPath::GeometryShader)),
            "compute" => Ok((name.to_owned(), VoxelPath::Compute)),
            "hybrid" => Ok((name.to_owned(), VoxelPath::default())),
            other => {
                let sides: Option<Vec<u32>> = other
                    .strip_prefix("hybrid:")
                    .and_then(|sides| sides.split(':').map(str::parse::<u32>).collect::<Result<_, _>>().ok());
                match sides.as_deref() {
                    Some(&[split_side]) if split_side > 0 => Ok((
                        other.to_owned(),
                        VoxelPath::Hybrid { split_side, shared_side: VoxelPath::DEFAULT_SHARED_SIDE },
                    )),
                    Some(&[split_side, shared_side]) if split_side > 0 => {
                        Ok((other.to_owned(), VoxelPath::Hybrid { split_side, shared_side }))
                    }
                    _ => Err(anyhow::anyhow!(
                        "--voxelizers {other}: expected gs, compute, hybrid, hybrid:N or hybrid:N:M (N >= 1)"
                    )),
                }
            }
        })
        .collect()
}
