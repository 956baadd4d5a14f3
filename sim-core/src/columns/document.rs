//! [`TableDocument`]: the column table of one hand as a self-describing JSON document (served as
//! `GET /api/v1/schema/columns.json` and read by the playground through wasm).

use serde::Serialize;

use super::{Column, ColumnTable, FIGURES, Indexing, PANELS, Scope, Unit};

/// One column, described.
#[derive(Clone, Debug, Serialize)]
pub struct ColumnDoc {
    /// Its key.
    pub key: String,
    /// Its place in a row (per-sample columns) or in the run-wide list.
    pub index: usize,
    /// The quantity's name (the key's stem).
    pub quantity: &'static str,
    /// A readable label, the paper's symbol with the finger and joint (`f_c1`, `q̇12`).
    pub label: String,
    /// The finger, from 1.
    pub finger: Option<usize>,
    /// The joint, from 1 at the base.
    pub joint: Option<usize>,
    /// The SI unit of the values.
    pub unit: Unit,
    /// The unit's symbol (`N·m`).
    pub unit_symbol: &'static str,
    /// The unit a person is shown (`deg` for angles).
    pub display_unit: &'static str,
    /// The factor from the value to the shown value.
    pub display_scale: f64,
    /// Per sample or per run.
    pub scope: Scope,
    /// One value, per finger or per joint.
    pub indexing: Indexing,
    /// What it is.
    pub description: &'static str,
    /// The panel it is drawn in.
    pub panel: Option<&'static str>,
}

/// One panel, with its columns' keys.
#[derive(Clone, Debug, Serialize)]
pub struct PanelDoc {
    /// Its id.
    pub id: &'static str,
    /// Its title.
    pub title: &'static str,
    /// The y axis' label without the unit.
    pub axis: &'static str,
    /// The SI unit of its values.
    pub unit: Unit,
    /// The unit a person is shown.
    pub display_unit: &'static str,
    /// The factor from the values to the shown values.
    pub display_scale: f64,
    /// Whether the playground shows it without being asked.
    pub playground: bool,
    /// The keys of its data series.
    pub series: Vec<String>,
    /// The keys of its reference lines.
    pub references: Vec<String>,
}

/// One figure, by panel ids.
#[derive(Clone, Debug, Serialize)]
pub struct FigureDoc {
    /// Its id.
    pub id: &'static str,
    /// Its title.
    pub title: &'static str,
    /// Its panels, by id.
    pub panels: &'static [&'static str],
}

/// The column table of one hand, described.
#[derive(Clone, Debug, Serialize)]
pub struct TableDocument {
    /// Joints per finger.
    pub n_joints: [usize; 2],
    /// How keys are made.
    pub key_scheme: &'static str,
    /// The per-sample columns, in row order.
    pub columns: Vec<ColumnDoc>,
    /// The run-wide quantities.
    pub run_wide: Vec<ColumnDoc>,
    /// The plots.
    pub panels: Vec<PanelDoc>,
    /// The paper's time-response figures.
    pub figures: Vec<FigureDoc>,
}

fn describe(index: usize, c: &Column) -> ColumnDoc {
    let q = c.quantity;
    let (display_unit, display_scale) = q.unit.display();
    ColumnDoc {
        key: c.key.clone(),
        index,
        quantity: q.name,
        label: c.label(),
        finger: c.finger,
        joint: c.joint,
        unit: q.unit,
        unit_symbol: q.unit.symbol(),
        display_unit,
        display_scale,
        scope: q.scope,
        indexing: q.indexing,
        description: q.description,
        panel: q.panel,
    }
}

impl ColumnTable {
    /// Keys of the columns of `quantity` (every finger and joint).
    pub fn keys_of(&self, quantity: &str) -> Vec<String> {
        self.samples()
            .iter()
            .filter(|c| c.quantity.name == quantity)
            .map(|c| c.key.clone())
            .collect()
    }

    /// The table as a document.
    pub fn document(&self) -> TableDocument {
        let panels = PANELS
            .iter()
            .map(|p| {
                let (display_unit, display_scale) = p.unit().display();
                PanelDoc {
                    id: p.id,
                    title: p.title,
                    axis: p.axis,
                    unit: p.unit(),
                    display_unit,
                    display_scale,
                    playground: p.playground,
                    series: p.series().flat_map(|q| self.keys_of(q.name)).collect(),
                    references: p
                        .reference_quantities()
                        .flat_map(|q| self.keys_of(q.name))
                        .collect(),
                }
            })
            .collect();
        TableDocument {
            n_joints: self.n_joints(),
            key_scheme: "<quantity>[_<finger>][_<joint>]_<unit>: snake_case, indices from 1, SI \
                         unit suffixes (s, m, rad, n, n_m, j, w, kg, m_per_s, rad_per_s), none \
                         for dimensionless quantities; values in SI units (radians)",
            columns: self
                .samples()
                .iter()
                .enumerate()
                .map(|(i, c)| describe(i, c))
                .collect(),
            run_wide: self
                .run_wide()
                .iter()
                .enumerate()
                .map(|(i, c)| describe(i, c))
                .collect(),
            panels,
            figures: FIGURES
                .iter()
                .map(|f| FigureDoc {
                    id: f.id,
                    title: f.title,
                    panels: f.panels,
                })
                .collect(),
        }
    }
}
