//! The benchmark harness behind `voxgi bench` and `cargo bench --bench gi`: per-pass timings,
//! error-against-time sweeps with their Pareto front and the reference's own error against its
//! time, scaling curves, flicker against the
//! reference's frame-to-frame change, and the budget pick.

pub mod averaging;
pub mod budget;
pub mod dynamic;
pub mod flicker;
pub mod passes;
pub mod path_tracing;
pub mod peer;
pub mod plot;
mod progress;
pub mod provenance;
pub mod radiance_format;
pub mod report;
pub mod run;
pub mod scaling;
pub mod sweep;

pub use averaging::{AveragingComparison, compare_averaging};
pub use budget::{BudgetChoice, choose};
pub use dynamic::{DYNAMIC_STUDY_RESOLUTION, DynamicGridRow, DynamicGridStudy, compare_dynamic_grids};
pub use flicker::{CREEP_VOXELS, FlickerStudy, OutputFlicker, measure_flicker};
pub use passes::{PassRow, PassTable, Phase, Spread, pass_table};
pub use path_tracing::{PathTracingFront, PathTracingPoint, SpeedUp, measure_path_tracing};
pub use peer::{Agreement, PeerComparison, PeerRun, compare_with_peers};
pub use radiance_format::{RadianceFormatStudy, StorageFormat, compare_radiance_formats};
pub use report::{CommittedRun, committed_runs, results_block};
pub use run::{BenchOptions, reference_with_progress, run_bench};
pub use scaling::{BuildCost, Curve, ScalingSeries, against_resolution, against_triangles, power_law_exponent};
pub use sweep::{
    ErrorSummary, References, Setting, SweepRow, bounces_label, measure_setting, pareto_front, standard_sweep,
};
