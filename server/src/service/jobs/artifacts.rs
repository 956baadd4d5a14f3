//! A run job's artifacts: its figures (SVG) and (feature `rerun`) its Rerun recording, made on
//! first request by running the job's scenario again (runs are deterministic, so they show
//! exactly the stored run), then kept in the store ([`cached`]). Invariant: only succeeded run
//! jobs have artifacts.

use sim_core::columns::{FIGURES, figure_of};
use sim_core::scenario::Scenario;

use crate::outputs::plots;
use crate::outputs::record::record;
use crate::service::jobs::error::JobError;
use crate::service::store::{JobStore, StoredJob};

/// The pose figure's name; the time-response figures are named by their ids in sim-core's
/// figure table ([`FIGURES`]).
pub const POSES: &str = "poses";

/// The figures every run offers (the plots of `grasplab reproduce`): the poses, then each
/// figure of [`FIGURES`].
pub fn names() -> impl Iterator<Item = &'static str> {
    std::iter::once(POSES).chain(FIGURES.iter().map(|f| f.id))
}

/// The SVG of figure `name` of a succeeded run job (cached in the store).
///
/// # Errors
/// 404 for a name not in [`names`] (or a run without poses), 500 for storage or render failures.
pub fn figure(store: &dyn JobStore, job: &StoredJob, name: &str) -> Result<String, JobError> {
    let bytes = cached(store, job, &format!("figures/{name}.svg"), |scenario| {
        let built = scenario.build()?;
        let run = record(&scenario.name, built.start()?, &mut |_| ());
        let failed = |e: grasplab_figures::FigureError| JobError::Render {
            name: name.to_owned(),
            reason: e.to_string(),
        };
        let no_figure = || JobError::NoFigure {
            name: name.to_owned(),
        };
        let svg = if name == POSES {
            let title = format!("poses at start and end — {}", scenario.name);
            let fig = plots::pose_figure(&title, &run).ok_or_else(no_figure)?;
            grasplab_figures::pose_figure_svg(&fig).map_err(failed)?
        } else {
            let figure = figure_of(name).ok_or_else(no_figure)?;
            let title = format!("{} — {}", figure.title, scenario.name);
            grasplab_figures::time_figure_svg(&plots::time_figure(&run, figure, &title))
                .map_err(failed)?
        };
        Ok(svg.into_bytes())
    })?;
    String::from_utf8(bytes).map_err(|_| JobError::NotText {
        id: job.id.clone(),
        file: format!("figures/{name}.svg"),
    })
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
    make: impl FnOnce(&Scenario) -> Result<Vec<u8>, JobError>,
) -> Result<Vec<u8>, JobError> {
    if let Some(bytes) = store.artifact(&job.id, file)? {
        return Ok(bytes);
    }
    let bytes = make(&Scenario::from_json(&job.spec)?)?;
    store.put_artifact(&job.id, file, &bytes)?;
    Ok(bytes)
}

/// Most samples a job's recording holds (longer runs are thinned: `Decimation`).
#[cfg(feature = "rerun")]
pub const RECORDING_MAX_SAMPLES: usize = 20_000;

/// Most scenes a job's recording holds.
#[cfg(feature = "rerun")]
pub const RECORDING_MAX_SCENES: usize = 2_000;

/// The artifact name of a job's recording in the store.
#[cfg(feature = "rerun")]
const RECORDING: &str = "recording.rrd";

/// The Rerun recording of a succeeded run job (`GET /api/v1/jobs/{id}/recording.rrd`): made on
/// first request by re-running the job's scenario (the bits of the stored run), named by the
/// job id, thinned to [`RECORDING_MAX_SAMPLES`] samples and [`RECORDING_MAX_SCENES`] scenes,
/// then kept in the store like the job's figures.
///
/// # Errors
/// Storage failures, or a re-run the SDK refused.
#[cfg(feature = "rerun")]
pub fn recording(store: &dyn JobStore, job: &StoredJob) -> Result<Vec<u8>, JobError> {
    use crate::outputs::rerun::{Decimation, RerunError, recording_bytes};
    cached(store, job, RECORDING, |scenario| {
        let decimation = Decimation::at_most(scenario, RECORDING_MAX_SAMPLES, RECORDING_MAX_SCENES);
        match recording_bytes(scenario, &job.id, decimation) {
            Ok((bytes, _)) => Ok(bytes),
            Err(RerunError::Scenario(e)) => Err(JobError::Invalid(e)),
            Err(e) => Err(JobError::Recording(e)),
        }
    })
}
