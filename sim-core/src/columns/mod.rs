//! The column vocabulary: one table of every quantity grasplab reports ([`QUANTITIES`]), its
//! expansion into the named columns of one hand ([`ColumnTable`]), and the one grouping of
//! those quantities into the paper's plots ([`PANELS`], [`FIGURES`]).
//!
//! Keys are `snake_case` `<quantity>[_<finger>][_<joint>]_<unit>` with 1-based indices and SI
//! unit suffixes ([`Unit::suffix`]); dimensionless quantities have none: `t_s`, `q_1_2_rad`,
//! `qdot_2_3_rad_per_s`, `f_c_1_n`, `s_n_n_m`, `friction_needed_2`. Every data output — the
//! samples CSV, the sweep CSV, live frames, the wasm readers, Rerun — uses these keys and SI
//! values (radians); degrees appear only where a person reads ([`Unit::display`]).
//!
//! ```
//! use sim_core::columns::ColumnTable;
//! let table = ColumnTable::new([3, 3]);
//! assert_eq!(table.samples()[0].key, "t_s");
//! assert_eq!(table.key_of("q", Some(1), Some(2)), Some("q_1_2_rad"));
//! assert_eq!(table.key_of("max_position_residual", None, None), Some("max_position_residual_m"));
//! ```

mod document;
mod legacy;
mod panels;
mod quantities;
mod table;
mod unit;

pub use document::{ColumnDoc, FigureDoc, PanelDoc, TableDocument};
pub use legacy::{Renamed, current_sample_key, current_sweep_key};
pub use panels::{FIGURES, Figure, PANELS, Panel, figure_of, panel_of};
pub use quantities::{Indexing, QUANTITIES, Quantity, Scope, quantity};
pub use table::{Column, ColumnTable, column_names};
pub use unit::Unit;

#[cfg(test)]
mod tests;
