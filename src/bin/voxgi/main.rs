//! The voxgi command line: voxelize a glTF scene (or the built-in Cornell box) and report what it
//! took, or render a frame of global illumination from it.

mod bench;
mod demo;
mod reference;
mod render;
mod view;
mod voxelize;

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand, ValueEnum};
use voxgi::gi::StructureKind;
use voxgi::passes::voxelize::VoxelMode;
use voxgi::scene::{Scene, cornell, load_gltf};

#[derive(Parser)]
#[command(version, about = "Voxelization and voxel cone tracing on Vulkan")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Voxelize a scene on the GPU and report counts and per-pass timings.
    Voxelize(VoxelizeArgs),
    /// Render a frame of voxel cone-traced global illumination to a PNG or EXR.
    Render(render::RenderArgs),
    /// Run the GI frame live in a window: free-fly camera, movable light, view cycle and
    /// per-pass timings (the key map is printed at start).
    View(demo::DemoArgs),
    /// Ray-trace the CPU reference of an AO, direct or indirect frame (and compare a GPU frame
    /// with it).
    Reference(reference::ReferenceArgs),
    /// Per-pass timings, error against frame time over a sweep of settings (with its Pareto
    /// front), and build-cost scaling, as tables, JSON, CSV and plots.
    Bench(bench::BenchArgs),
}

/// How triangles reach the voxels (`--voxelizer`).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Voxelizer {
    /// The geometry-shader rasteriser path (the reference).
    Gs,
    /// One compute invocation per triangle and tile of columns.
    Compute,
    /// Large triangles rasterised, mid-sized and small ones computed (see --split-side and
    /// --shared-side).
    Hybrid,
}

impl Voxelizer {
    fn path(self, sides: SplitArgs) -> voxgi::passes::voxelize::VoxelPath {
        use voxgi::passes::voxelize::VoxelPath;
        match self {
            Voxelizer::Gs => VoxelPath::GeometryShader,
            Voxelizer::Compute => VoxelPath::Compute,
            Voxelizer::Hybrid => VoxelPath::Hybrid { split_side: sides.split_side, shared_side: sides.shared_side },
        }
    }
}

/// The hybrid voxelizer's split (`--split-side`, `--shared-side`).
#[derive(Clone, Copy, clap::Args)]
struct SplitArgs {
    /// With --voxelizer hybrid: triangles whose projected box is wider than this many voxel
    /// columns are rasterised, the others computed.
    #[arg(long, default_value_t = voxgi::passes::voxelize::VoxelPath::DEFAULT_SPLIT_SIDE)]
    split_side: u32,
    /// With --voxelizer hybrid: computed triangles wider than this many voxel columns are
    /// shared among several compute invocations, the others take one each.
    #[arg(long, default_value_t = voxgi::passes::voxelize::VoxelPath::DEFAULT_SHARED_SIDE)]
    shared_side: u32,
}

#[derive(clap::Args)]
struct VoxelizeArgs {
    /// glTF 2.0 scene (.gltf or .glb); without it, the built-in Cornell box.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Refuse a scene the loader warned about (a texture it could not read, points or lines it
    /// skipped) instead of going on without what it left out.
    #[arg(long)]
    strict: bool,
    /// Voxels along each axis of the cubic grid.
    #[arg(long, default_value_t = 128)]
    res: u32,
    /// Instance the scene on an NX,NY,NZ lattice of abutting copies (e.g. 2,2,2 for 8×).
    #[arg(long, value_delimiter = ',', value_name = "NX,NY,NZ")]
    repeat: Option<Vec<u32>>,
    #[arg(long, value_enum, default_value_t = VoxelMode::Conservative)]
    mode: VoxelMode,
    #[arg(long, value_enum, default_value_t = StructureKind::Dense)]
    structure: StructureKind,
    #[arg(long, value_enum, default_value_t = Voxelizer::Hybrid)]
    voxelizer: Voxelizer,
    #[command(flatten)]
    split: SplitArgs,
    /// With --structure octree: the level --picture shows, by primary-ray casting through the
    /// octree on the GPU (default: the leaves).
    #[arg(long)]
    level: Option<u32>,
    /// Write the occupancy grid as NumPy .npy (uint8, [x][y][z]) plus a .json with its placement.
    #[arg(long)]
    export: Option<PathBuf>,
    /// Write a picture of the voxels' albedo seen along the three axes.
    #[arg(long)]
    picture: Option<PathBuf>,
    /// Timed runs after the warm-up; the table shows each pass's median.
    #[arg(long, default_value_t = 3)]
    runs: u32,
    /// Occupancy only: skip the albedo, normal and emission averages.
    #[arg(long)]
    occupancy_only: bool,
    /// Enable the Khronos validation layer and fail on any error it reports.
    #[arg(long)]
    validate: bool,
}

fn main() -> std::process::ExitCode {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        // SAFETY: single-threaded at this point; the Vulkan loader reads it later.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
    }
    let ran = match Cli::parse().command {
        Command::Voxelize(args) => voxelize::run(args),
        Command::Render(args) => render::run(args),
        Command::View(args) => demo::run(args),
        Command::Reference(args) => reference::run(args),
        Command::Bench(args) => bench::run(args),
    };
    match ran {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", one_line(&error));
            // The backtrace only where asked for (RUST_BACKTRACE), after the message.
            if std::env::var_os("RUST_BACKTRACE").is_some_and(|value| value != "0") {
                eprintln!("{}", error.backtrace());
            }
            std::process::ExitCode::FAILURE
        }
    }
}

/// The error and each cause its message does not already say, on one line: voxgi's errors
/// name the file and quote their source, which a chain printed cause by cause would repeat.
fn one_line(error: &anyhow::Error) -> String {
    let mut text = error.to_string();
    for cause in error.chain().skip(1).map(ToString::to_string) {
        if !text.contains(&cause) {
            text = format!("{text}: {cause}");
        }
    }
    text
}

/// The scene at `path`, or the built-in Cornell box; prints the loader's warnings. Returns the
/// host seconds the load took.
fn load_scene(path: Option<&Path>, strict: bool) -> anyhow::Result<(Scene, f64)> {
    let started = std::time::Instant::now();
    let scene = match path {
        Some(path) => load_gltf(path)?,
        None => cornell::cornell_box(),
    };
    if let (true, Some(first)) = (strict, scene.warnings.first()) {
        let more = scene.warnings.len() - 1;
        let others = if more > 0 { format!(" (and {more} more)") } else { String::new() };
        anyhow::bail!("--strict: {first}{others}");
    }
    for warning in &scene.warnings {
        eprintln!("warning: {warning}");
    }
    Ok((scene, started.elapsed().as_secs_f64()))
}

#[cfg(test)]
mod tests {
    /// clap checks a command's definition (unique argument names, requirements that name real
    /// arguments) only in debug builds, as it parses: this checks every subcommand before any
    /// is run (under `cargo test`, the README's debug build; a release build skips the checks).
    #[test]
    fn every_command_is_well_formed() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
