//! The layout of a recording: the scene, the documents and the events beside tabs of
//! time-series panels; sent with its events view made a text-log view.

use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Grid, Horizontal,
    SelectionPanel, Spatial2DView, Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::View as _;
use rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint;
use rerun::external::re_sdk_types::blueprint::views::TextLogView;
use rerun::log::{Chunk, LogMsg, RowId};
use rerun::{EntityPath, RecordingStream, RecordingStreamBuilder, StoreKind};

use super::read::view_rows;
use super::{APPLICATION_ID, EVENTS, EVENTS_VIEW, REPORT_DOC, RerunError, SCENARIO_DOC, TIMELINE};
use sim_core::columns::{PANELS, Panel};

/// Sends [`blueprint`] to `rec`, with its view of [`EVENTS`] made a text-log view. The SDK's
/// blueprint builder has no text-log view: the blueprint has a text-document view there, and
/// its `ViewBlueprint` gets a second row (same blueprint time, a newer row id, so the viewer
/// reads it) with the class `TextLog`.
pub(super) fn send_blueprint(rec: &RecordingStream) -> Result<(), RerunError> {
    let (capture, storage) = RecordingStreamBuilder::new(APPLICATION_ID)
        .memory()
        .map_err(RerunError::log)?;
    blueprint()
        .send(&capture, BlueprintActivation::default())
        .map_err(RerunError::log)?;
    let mut msgs = Vec::new();
    let mut activation = None;
    for msg in storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => activation = Some(cmd),
            msg if msg.store_id().kind() == StoreKind::Blueprint => msgs.push(msg),
            LogMsg::SetStoreInfo(_) | LogMsg::ArrowMsg(..) => {}
        }
    }
    drop(capture);
    let activation =
        activation.ok_or_else(|| RerunError::Log("the blueprint was not activated".into()))?;
    let origin = EntityPath::from(EVENTS).to_string();
    let mut placeholder = None;
    for msg in &msgs {
        if let LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = Chunk::from_arrow_msg(arrow).map_err(RerunError::log)?;
            let is_it = view_rows(&chunk)
                .iter()
                .any(|row| row.origin.as_deref() == Some(origin.as_str()));
            if is_it {
                let time = chunk.iter_timepoints().next().unwrap_or_default();
                placeholder = Some((chunk.entity_path().clone(), time));
            }
        }
    }
    let (path, time) = placeholder
        .ok_or_else(|| RerunError::Log(format!("the blueprint has no view of {EVENTS}")))?;
    let class =
        ViewBlueprint::update_fields().with_class_identifier(TextLogView::identifier().as_str());
    let chunk = Chunk::builder(path)
        .with_archetype(RowId::new(), time, &class)
        .build()
        .map_err(RerunError::log)?;
    let arrow = chunk.to_arrow_msg().map_err(RerunError::log)?;
    msgs.push(LogMsg::ArrowMsg(activation.blueprint_id.clone(), arrow));
    rec.send_blueprint(msgs, activation);
    Ok(())
}
/// The tabs of time-series panels, by panel id: every panel of sim-core's [`PANELS`] in one.
pub const TABS: [(&str, &[&str]); 4] = [
    (
        "Figs. 10–13",
        &[
            "grasping_force",
            "shaping",
            "force_angles",
            "force_angles_geometric",
            "angles",
            "normal_force_errors",
            "tangential_force_errors",
            "shaping_force_errors",
        ],
    ),
    (
        "motion (Figs. 8, 9, 15)",
        &[
            "joint_velocities",
            "object_velocity",
            "object_angular_velocity",
            "object_position",
            "object_orientation",
            "joint_angles",
        ],
    ),
    (
        "energy and forces",
        &["energy", "dissipation", "contact_forces", "s_n"],
    ),
    (
        "geometry and checks",
        &[
            "contact_angles",
            "lengths",
            "friction",
            "position_residual",
            "velocity_residual",
        ],
    ),
];

/// The layout: the 2-D scene (with the report, the health events and the scenario in tabs under
/// it) beside tabs of time-series panels, the paper's Figs. 10–13 first; the time panel on
/// [`TIMELINE`]. The view of [`EVENTS`] is a text-document view here, made a text-log view by
/// [`log_run`] when it sends the blueprint.
pub fn blueprint() -> Blueprint {
    let panel = |p: &Panel| -> ContainerLike {
        // The recording carries SI values (radians), so the title names the SI unit.
        let unit = p.unit().symbol();
        let title = if unit.is_empty() {
            p.title.to_owned()
        } else {
            format!("{} ({unit})", p.title)
        };
        TimeSeriesView::new(title)
            .with_origin(format!("plots/{}", p.id))
            .into()
    };
    let grid = |(name, ids): &(&str, &[&str])| -> ContainerLike {
        Grid::new(PANELS.iter().filter(|p| ids.contains(&p.id)).map(panel))
            .with_name(*name)
            .into()
    };
    let left = Vertical::new([
        Spatial2DView::new("scene").with_origin("scene").into(),
        Tabs::new([
            TextDocumentView::new("equilibrium report")
                .with_origin(REPORT_DOC)
                .into(),
            // Made a text-log view when sent (`send_blueprint`): the builder has none.
            TextDocumentView::new(EVENTS_VIEW)
                .with_origin(EVENTS)
                .into(),
            TextDocumentView::new("scenario")
                .with_origin(SCENARIO_DOC)
                .into(),
        ])
        .into(),
    ])
    .with_row_shares([0.7, 0.3]);
    let right = Tabs::new(TABS.iter().map(grid));
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([0.45, 0.55]))
        .with_blueprint_panel(
            BlueprintPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_selection_panel(
            SelectionPanel::new().with_state(rerun::blueprint::components::PanelState::Collapsed),
        )
        .with_time_panel(TimePanel::new().with_timeline(TIMELINE))
}
