//! The figures of a run job, as SVG: rendered on first request by running the job's scenario
//! again (runs are deterministic, so the plot is of exactly the stored run), then kept in the
//! store ([`cached`], which Rerun recordings use too). Invariant: only succeeded run jobs have
//! figures.

use sim_core::control::Controller as _;
use sim_core::scenario::Scenario;

use crate::error::ApiError;
use crate::plots;
use crate::record::record;
use crate::store::{JobStore, StoredJob};

/// The figures every run offers (the plots of `grasplab reproduce`).
pub const NAMES: [&str; 8] = [
    "poses",
    "joint_velocities",
    "object_velocities",
    "force_errors",
    "grasping_force",
    "force_angles",
    "angles",
    "object_pose",
];

/// The SVG of figure `name` of a succeeded run job (cached in the store).
///
/// # Errors
/// 404 for a name not in [`NAMES`] (or a run without poses), 500 for storage or render failures.
pub fn figure(store: &dyn JobStore, job: &StoredJob, name: &str) -> Result<String, ApiError> {
    let bytes = cached(store, job, &format!("figures/{name}.svg"), |scenario| {
        let built = scenario.build()?;
        let f_d_n = built.law.desired_force_n();
        let run = record(&scenario.name, built.start()?, &mut |_| ());
        let title = |what: &str| format!("{what} — {}", scenario.name);
        let render = |fig| grasplab_figures::time_figure_svg(&fig).map_err(ApiError::internal);
        let svg = match name {
            "poses" => {
                let fig = plots::pose_figure(&title("poses at start and end"), &run)
                    .ok_or_else(|| ApiError::not_found(format!("figure {name}")))?;
                grasplab_figures::pose_figure_svg(&fig).map_err(ApiError::internal)?
            }
            "joint_velocities" => {
                render(plots::joint_velocities(&run, &title("joint velocities")))?
            }
            "object_velocities" => {
                render(plots::object_velocities(&run, &title("object velocities")))?
            }
            "force_errors" => render(plots::force_errors(&run, &title("force errors")))?,
            "grasping_force" => render(plots::grasping_force(
                &run,
                &title("grasping force"),
                (format!("f_d = {f_d_n} N"), f_d_n),
            ))?,
            "force_angles" => render(plots::force_angles(&run, &title("force angles")))?,
            "angles" => render(plots::angles(&run, &title("angles α, φ0 and φ")))?,
            "object_pose" => render(plots::object_pose(&run, &title("object pose")))?,
            _ => return Err(ApiError::not_found(format!("figure {name}"))),
        };
        Ok(svg.into_bytes())
    })?;
    String::from_utf8(bytes).map_err(ApiError::internal)
}

/// Artifact `file` of a succeeded run job: from the store, or made by `make` from the job's
/// scenario (a deterministic re-run: the same bits as the stored run) and then kept. Figures
/// and Rerun recordings are made this way.
///
/// # Errors
/// What `make` returns; 422 for a stored spec that no longer parses; 500 for storage failures.
pub fn cached(
    store: &dyn JobStore,
    job: &StoredJob,
    file: &str,
    make: impl FnOnce(&Scenario) -> Result<Vec<u8>, ApiError>,
) -> Result<Vec<u8>, ApiError> {
    if let Some(bytes) = store.artifact(&job.id, file).map_err(ApiError::internal)? {
        return Ok(bytes);
    }
    let bytes = make(&Scenario::from_json(&job.spec)?)?;
    store
        .put_artifact(&job.id, file, &bytes)
        .map_err(ApiError::internal)?;
    Ok(bytes)
}
