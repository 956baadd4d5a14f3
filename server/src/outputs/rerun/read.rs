//! Reading a recording back (the SDK's own decoder): what each entity holds, the text events and
//! the blueprint's views; for checks, and for the tests.

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufRead;

use re_log_encoding::DecoderApp;
use rerun::external::re_log_types::TimelineName;
use rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint;
use rerun::log::{Chunk, LogMsg, RowId};
use rerun::{ComponentIdentifier, StoreKind, TextLog};

use super::{RerunError, TIMELINE};

/// The rows of `chunk` that have the string `component`: the row id, the time on [`TIMELINE`]
/// (`None` for static data or another timeline) and the strings.
pub(super) fn string_rows(
    chunk: &Chunk,
    component: ComponentIdentifier,
) -> Vec<(RowId, Option<i64>, Vec<String>)> {
    let sim_time = TimelineName::new(TIMELINE);
    let on_sim_time = !chunk.is_static() && chunk.timelines().contains_key(&sim_time);
    // Any timeline of the chunk gives every row (the time is ignored unless it is sim_time).
    let timeline = if on_sim_time || chunk.is_static() {
        sim_time
    } else {
        chunk.timelines().keys().next().copied().unwrap_or(sim_time)
    };
    chunk
        .iter_component_indices(timeline, component)
        .zip(chunk.iter_slices::<String>(component))
        .map(|((time, row), values)| {
            let values = values.iter().map(|v| v.as_str().to_owned()).collect();
            (row, on_sim_time.then(|| time.as_i64()), values)
        })
        .collect()
}

/// A row of a blueprint's `ViewBlueprint` (`view/<id>` entities): its class and origin.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct ViewRow {
    pub(super) row: RowId,
    pub(super) class: Option<String>,
    pub(super) origin: Option<String>,
}

/// The `ViewBlueprint` rows of a blueprint chunk (none for other entities).
pub(super) fn view_rows(chunk: &Chunk) -> Vec<ViewRow> {
    let by_row = |component: ComponentIdentifier| -> BTreeMap<RowId, String> {
        string_rows(chunk, component)
            .into_iter()
            .filter_map(|(row, _, values)| Some((row, values.into_iter().next()?)))
            .collect()
    };
    let classes = by_row(ViewBlueprint::descriptor_class_identifier().component);
    let mut origins = by_row(ViewBlueprint::descriptor_space_origin().component);
    let mut rows: Vec<ViewRow> = classes
        .into_iter()
        .map(|(row, class)| ViewRow {
            row,
            class: Some(class),
            origin: origins.remove(&row),
        })
        .collect();
    rows.extend(origins.into_iter().map(|(row, origin)| ViewRow {
        row,
        class: None,
        origin: Some(origin),
    }));
    rows
}
/// One entity of a recording, as read back.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct EntityContents {
    /// The distinct times on [`TIMELINE`] (ns) at which it has data.
    pub times: BTreeSet<i64>,
    /// Whether it has static data.
    pub has_static: bool,
    /// The components it has (e.g. `Scalars:scalars`).
    pub components: BTreeSet<String>,
    /// Timelines other than [`TIMELINE`] its data is on.
    pub other_timelines: BTreeSet<String>,
    /// Its `TextLog` rows (the [`EVENTS`]), in the order of the recording.
    pub texts: Vec<TextRow>,
}

/// One `TextLog` row, as read back.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TextRow {
    /// Its time on [`TIMELINE`] (ns); `None` for static data.
    pub time: Option<i64>,
    /// The text.
    pub text: String,
    /// The level (`WARN`, `ERROR`, …), if it has one.
    pub level: Option<String>,
}

/// What a recording holds, read back from `.rrd` bytes: for checks, and for the tests.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Contents {
    /// The application id of the recording.
    pub application_id: Option<String>,
    /// Its recording id (a job's id, for the service's recordings).
    pub recording_id: Option<String>,
    /// Each entity of the recording (not of the blueprint), by path (`/scene/world/contacts`).
    pub entities: BTreeMap<String, EntityContents>,
    /// Whether a blueprint came with it.
    pub has_blueprint: bool,
    /// The blueprint's views: the class (`TextLog`, `TimeSeries`, …) of the view at each origin
    /// (`/events`), as the viewer reads it (the newest row of each view).
    pub blueprint_views: BTreeMap<String, String>,
}

/// Reads a recording (the bytes of an `.rrd` file).
///
/// # Errors
/// Not an `.rrd` stream, or a chunk that cannot be decoded.
pub fn read_contents(reader: impl BufRead) -> Result<Contents, RerunError> {
    let mut out = Contents::default();
    let mut views: BTreeMap<String, Vec<ViewRow>> = BTreeMap::new();
    for msg in DecoderApp::decode_lazy(reader) {
        let msg = msg.map_err(|e| RerunError::Decode(e.to_string()))?;
        match msg {
            LogMsg::SetStoreInfo(info) => {
                let id = &info.info.store_id;
                match id.kind() {
                    StoreKind::Blueprint => out.has_blueprint = true,
                    StoreKind::Recording => {
                        out.application_id = Some(id.application_id().to_string());
                        out.recording_id = Some(id.recording_id().to_string());
                    }
                }
            }
            LogMsg::ArrowMsg(store, arrow) => {
                let chunk =
                    Chunk::from_arrow_msg(&arrow).map_err(|e| RerunError::Decode(e.to_string()))?;
                if store.kind() != StoreKind::Recording {
                    for row in view_rows(&chunk) {
                        let view = views.entry(chunk.entity_path().to_string()).or_default();
                        view.push(row);
                    }
                    continue;
                }
                let entity = out
                    .entities
                    .entry(chunk.entity_path().to_string())
                    .or_default();
                entity.has_static |= chunk.is_static();
                for d in chunk.component_descriptors() {
                    entity.components.insert(d.component.to_string());
                }
                for (name, column) in chunk.timelines() {
                    if name.as_str() == TIMELINE {
                        entity.times.extend(column.times_raw().iter().copied());
                    } else {
                        entity.other_timelines.insert(name.to_string());
                    }
                }
                let levels: BTreeMap<RowId, String> =
                    string_rows(&chunk, TextLog::descriptor_level().component)
                        .into_iter()
                        .filter_map(|(row, _, v)| Some((row, v.into_iter().next()?)))
                        .collect();
                for (row, time, texts) in string_rows(&chunk, TextLog::descriptor_text().component)
                {
                    entity.texts.extend(texts.into_iter().map(|text| TextRow {
                        time,
                        text,
                        level: levels.get(&row).cloned(),
                    }));
                }
            }
            LogMsg::BlueprintActivationCommand(_) => {}
        }
    }
    // Each view's class and origin as of its newest rows (a later row overrides).
    for mut rows in views.into_values() {
        rows.sort_by_key(|r| r.row);
        let class = rows.iter().rev().find_map(|r| r.class.clone());
        let origin = rows.iter().rev().find_map(|r| r.origin.clone());
        if let (Some(class), Some(origin)) = (class, origin) {
            out.blueprint_views.insert(origin, class);
        }
    }
    Ok(out)
}
