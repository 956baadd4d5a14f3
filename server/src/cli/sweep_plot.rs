//! `grasplab sweep plot FILE --x PARAM [--y PARAM] --value KEY`: a sweep's CSV (what
//! `grasplab sweep --out` writes) read with the `csv` crate (RFC 4180: parameter cells may be
//! quoted JSON text), drawn by [`crate::outputs::sweep_plot`] as a line or a heatmap, written as
//! SVG and PNG.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::outputs::sweep_plot::{PlotRequest, SweepTable, TableCell, render};

/// The flags of `grasplab sweep plot`.
#[derive(clap::Args, Debug, Clone)]
pub struct PlotArgs {
    /// The sweep's CSV file (`grasplab sweep SWEEP.json --out FILE`).
    pub file: PathBuf,
    /// The swept parameter on the x axis (its column, e.g. `controller.gamma_s_deg`).
    #[arg(long)]
    pub x: String,
    /// A second swept parameter, on the y axis: a heatmap instead of a line.
    #[arg(long)]
    pub y: Option<String>,
    /// The column whose final value is drawn (e.g. `phi0_rad`; angles are shown in degrees).
    #[arg(long)]
    pub value: String,
    /// Where to write, without the extension: `PATH.svg` and `PATH.png` (a `.svg` or `.png` given
    /// is dropped).
    #[arg(long, value_name = "PATH", conflicts_with = "out_dir")]
    pub out: Option<PathBuf>,
    /// The folder to write `<value>_over_<x>[_<y>].svg` and `.png` in (default: the CSV's).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
}

impl PlotArgs {
    fn request(&self) -> PlotRequest<'_> {
        PlotRequest {
            x: &self.x,
            y: self.y.as_deref(),
            value: &self.value,
        }
    }

    /// The output path without its extension.
    fn stem(&self) -> PathBuf {
        if let Some(out) = &self.out {
            // `--out plot.svg` means `plot`, not `plot.svg.svg`.
            let known = out
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("svg") || e.eq_ignore_ascii_case("png"));
            return if known {
                out.with_extension("")
            } else {
                out.clone()
            };
        }
        let mut name = format!("{}_over_{}", self.value, self.x);
        if let Some(y) = &self.y {
            name.push('_');
            name.push_str(y);
        }
        let name: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let dir = self.out_dir.clone().unwrap_or_else(|| {
            self.file
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        });
        dir.join(name)
    }
}

/// Reads a sweep's CSV.
///
/// # Errors
/// An unreadable file, a malformed CSV, or a table that is not a sweep's.
pub fn read_table(path: &Path) -> Result<SweepTable> {
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let columns: Vec<String> = reader
        .headers()
        .with_context(|| format!("{}: no CSV header", path.display()))?
        .iter()
        .map(str::to_owned)
        .collect();
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("{} is not valid CSV", path.display()))?;
        rows.push(record.iter().map(TableCell::from_text).collect());
    }
    SweepTable::new(columns, rows).with_context(|| format!("{}", path.display()))
}

/// Draws the plot of `args`; the SVG's and the PNG's paths.
///
/// # Errors
/// A table that cannot be read, a column it does not have (naming those it has), a folder that
/// cannot be written.
pub fn plot(args: &PlotArgs) -> Result<(PathBuf, PathBuf)> {
    let table = read_table(&args.file)?;
    let figure = render(&table, &args.request())
        .map_err(|e| match e.field() {
            Some(flag) => anyhow::anyhow!("--{flag}: {e}"),
            None => anyhow::Error::new(e),
        })
        .with_context(|| format!("cannot plot {}", args.file.display()))?;
    let stem = args.stem();
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let with = |ext: &str| {
        let mut name = stem.clone().into_os_string();
        name.push(format!(".{ext}"));
        PathBuf::from(name)
    };
    let (svg, png) = (with("svg"), with("png"));
    figure.write(&svg, &png)?;
    Ok((svg, png))
}
