//! The array- and file-level operations every front end shares: the `meshlam` binary prints
//! what they return, the Python package hands it to NumPy. Each takes files or arrays, runs the
//! engine (meshcore, rig) and returns the result with its report; nothing here parses arguments
//! or prints.
//!
//! - meshes: [`inspect_file`] / [`inspect_arrays`], [`repair_file`] / [`repair_arrays`],
//!   [`correct_file`] / [`correct_arrays`], [`remesh_file`] / [`remesh_arrays`],
//!   [`continuous_step_arrays`], [`operator_matrix`], [`closest_file`];
//! - rigs: [`pose_file`], the refinement loop ([`rerig_files`], [`run_loop_cached`] with its
//!   regressor cache), [`transfer_files`], the avatar export ([`run_job`], [`demo_job`]);
//! - cameras: [`rasterize_file`], [`render_file`], [`unwrap_file`].
//!
//! Every error is an [`Error`] whose message names the file, the key or the element refused.

mod avatar;
mod closest;
mod correct;
mod error;
mod inspect;
mod mesh_input;
mod operator;
mod pose;
mod rasterize;
mod remesh;
mod render;
mod repair;
mod rerig;
mod scene;
mod transfer;
mod unwrap;

#[cfg(test)]
mod test_support;

pub use avatar::{
    demo_job, read_texture, run_job, AnimationSource, AvatarJob, AvatarSeconds, AvatarSummary,
    IterationSummary, PartClip,
};
pub use closest::{bench_points, closest_file, read_points, ClosestSummary};
pub use correct::{
    correct_arrays, correct_file, prepare_correction, CorrectReport, CorrectedArrays,
};
pub(crate) use error::within;
pub use error::{Error, FileError, MeshFailure, RigFailure};
pub use inspect::{
    inspect_arrays, inspect_file, inspect_json, nonfinite_texcoords, read_and_inspect,
    DefectDetails, DefectSummary,
};
pub use mesh_input::{import_repaired, load_triangles, Triangles};
pub use operator::{operator_matrix, Kind as OperatorKind, OperatorSummary};
pub use pose::pose_file;
pub use rasterize::{rasterize_file, RasterizeReport};
pub use remesh::{
    continuous_step_arrays, remesh_arrays, remesh_file, remesh_mesh, ContinuousArrays,
    ContinuousStepReport, Progress, RemeshOptions, RemeshReport,
};
pub use render::{render_file, RenderReport};
pub use repair::{
    repair_arrays, repair_file, DropCounts, RepairCounts, RepairDetails, RepairSummary,
};
pub use rerig::{
    check_limits_for, clip_warnings, loop_summary, read_limits, read_offsets, rerig_files,
    run_loop_cached, JointSummary, LoopSummary, RerigOptions, RerigSummary, StepCorrection,
    StepRegressor, StepSeconds, StepSummary, StepWeights, CLIP_WARNING_FRACTION,
};
pub use scene::{input_triangles, read_camera};
pub use transfer::{transfer_files, TransferSummary};
pub use unwrap::{prepare_unwrap, unwrap_file, UnwrapJob, UnwrapReport, UnwrapSeconds};
