//! `grasplab shape import FILE --out shape.json`: an SVG's first closed path or a CSV of points, fitted by the smoothed convex hull (grasplab-import, the importer the playground runs through wasm), written as a scenario's inline `object.shape`.

use std::fs;
use std::path::PathBuf;

use anyhow::{Context, Result};

/// `grasplab shape …`.
#[derive(clap::Args, Debug)]
pub struct ShapeArgs {
    /// What to do with a shape.
    #[command(subcommand)]
    pub action: ShapeAction,
}

/// The `shape` subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum ShapeAction {
    /// Import an SVG (its first closed path, in its own units via viewBox and width/height)
    /// or a CSV of points (header `x_m,y_m`) as a smooth convex shape: the contour's convex
    /// hull with fillets within the tolerance of its vertices, centred on its centroid.
    Import {
        /// The SVG or CSV file.
        file: PathBuf,
        /// Write the shape (a scenario's `object.shape`, JSON) here.
        #[arg(long)]
        out: PathBuf,
        /// The fit's tolerance (m): fillets stay this close to every hull vertex, and pockets
        /// this deep or shallower count as convex. Default: 1 % of the contour's extent.
        #[arg(long, value_name = "METRES")]
        tolerance_m: Option<f64>,
        /// Take the convex hull of a contour that is not convex (else it is refused, its
        /// pockets listed).
        #[arg(long)]
        hull: bool,
        /// Also write the whole report (contour, hull, pockets, tolerance) as JSON here.
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
    },
}

/// Runs a `shape` subcommand; returns the line to print.
///
/// # Errors
/// The file cannot be read or written, or the importer refuses it (its message names the file
/// and the part at fault).
pub fn main(args: ShapeArgs) -> Result<String> {
    match args.action {
        ShapeAction::Import {
            file,
            out,
            tolerance_m,
            hull,
            report,
        } => {
            let bytes =
                fs::read(&file).with_context(|| format!("cannot read {}", file.display()))?;
            let name = file.display().to_string();
            let fitted = grasplab_import::import(&name, &bytes, tolerance_m)?;
            if !hull {
                fitted.require_convex(&name)?;
            }
            fs::write(&out, fitted.shape_json() + "\n")
                .with_context(|| format!("cannot write {}", out.display()))?;
            if let Some(path) = report {
                fs::write(&path, fitted.to_json() + "\n")
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            Ok(format!(
                "{}: {} points, hull of {} vertices{}, tolerance {:.3} mm; wrote {}",
                name,
                fitted.contour_m.len(),
                fitted.hull.len(),
                if fitted.convex {
                    String::new()
                } else {
                    format!(" ({} pockets replaced by the hull)", fitted.pockets.len())
                },
                fitted.tolerance_m * 1e3,
                out.display()
            ))
        }
    }
}
