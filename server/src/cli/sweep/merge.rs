//! `grasplab sweep merge DIR --out FILE`: the shards of one sweep read round-robin in index
//! order (run `i` is row `i / N` of shard `i % N`: no sort, one line per shard in memory),
//! written as the one file a single machine writes, byte for byte. Shards that are missing,
//! incomplete, duplicated, of another sweep or of another grasplab are refused, by name.

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::outputs::sweep_shards::{ShardId, ShardMeta, line_index};

/// A shard's files, found in the folder.
#[derive(Default)]
struct Found {
    csv: Option<PathBuf>,
    meta: Option<PathBuf>,
}

/// Why `--format parquet` is refused by a build without it.
pub const NO_PARQUET: &str = "--format parquet needs Parquet support, and this grasplab was \
     built without it: build with `cargo build --release -p grasplab --features parquet`";

/// Merges the shards in `dir` into the CSV `out`; returns the number of runs written.
///
/// # Errors
/// The shards do not make one complete sweep (the message names the files), or I/O.
pub fn merge(dir: &Path, out: &Path) -> Result<u64> {
    let metas = check(dir)?;
    written_whole(out, |file| {
        let mut writer = BufWriter::new(file);
        let runs = merge_lines(&metas, &mut |line| Ok(writer.write_all(line.as_bytes())?))?;
        writer.flush()?;
        Ok(runs)
    })
}

/// Writes `out` through `write` into a temporary file beside it, renamed to `out` once
/// whole: a refused or failed merge leaves no file behind.
fn written_whole(out: &Path, write: impl FnOnce(File) -> Result<u64>) -> Result<u64> {
    let mut tmp = out.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    let file = File::create(&tmp).with_context(|| format!("cannot write {}", tmp.display()))?;
    match write(file) {
        Ok(runs) => {
            fs::rename(&tmp, out).with_context(|| format!("cannot write {}", out.display()))?;
            Ok(runs)
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Merges the shards in `dir` into the Parquet file `out`.
///
/// # Errors
/// As [`merge`], and Parquet's.
#[cfg(feature = "parquet")]
pub fn merge_parquet(dir: &Path, out: &Path) -> Result<u64> {
    use crate::outputs::csv::cells;
    use crate::outputs::parquet::ParquetRows;
    use crate::outputs::sweep_rows::SweepRecord;
    let metas = check(dir)?;
    let numeric = metas[0].1.numeric_parameters.clone();
    written_whole(out, |file| {
        let mut table: Option<ParquetRows<File>> = None;
        let mut file = Some(file);
        let runs = merge_lines(&metas, &mut |line| {
            let line = line.trim_end_matches('\n');
            match &mut table {
                None => {
                    let keys = cells(line);
                    let f = file.take().context("the header comes once")?;
                    table = Some(ParquetRows::new(f, &keys, &numeric)?);
                }
                Some(t) => t.push(
                    SweepRecord::from_csv_line(line, numeric.len()).map_err(anyhow::Error::msg)?,
                )?,
            }
            Ok(())
        })?;
        table.context("no header")?.finish()?;
        Ok(runs)
    })
}

/// Without the `parquet` feature: refused.
///
/// # Errors
/// Always.
#[cfg(not(feature = "parquet"))]
pub fn merge_parquet(_: &Path, _: &Path) -> Result<u64> {
    bail!("{NO_PARQUET}")
}

/// Reads the shards `metas` (checked) round-robin and passes the header, then each run's line in index
/// order, to `sink`; returns the number of runs.
fn merge_lines(
    metas: &[(PathBuf, ShardMeta)],
    sink: &mut dyn FnMut(&str) -> Result<()>,
) -> Result<u64> {
    let shards = metas.len();
    let runs = metas[0].1.runs;
    let mut readers = metas
        .iter()
        .map(|(csv, _)| {
            File::open(csv)
                .map(BufReader::new)
                .with_context(|| format!("cannot read {}", csv.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut line = String::new();
    let mut header = None;
    for (k, reader) in readers.iter_mut().enumerate() {
        line.clear();
        reader.read_line(&mut line)?;
        match &header {
            None => {
                sink(&line)?;
                header = Some(line.clone());
            }
            Some(h) if *h == line => {}
            Some(_) => bail!(
                "{} has another header than {}",
                metas[k].0.display(),
                metas[0].0.display()
            ),
        }
    }
    for index in 0..runs {
        let (csv, _) = &metas[index % shards];
        line.clear();
        let n = readers[index % shards]
            .read_line(&mut line)
            .with_context(|| format!("cannot read {}", csv.display()))?;
        if n == 0 || !line.ends_with('\n') {
            bail!(
                "{} ends before run {index}: it is incomplete (run the shard again to finish it)",
                csv.display()
            );
        }
        if line_index(line.trim_end_matches('\n')) != Some(index) {
            bail!(
                "{}: the row where run {index} belongs is another run's; the file is damaged",
                csv.display()
            );
        }
        sink(&line)?;
    }
    for (k, reader) in readers.iter_mut().enumerate() {
        line.clear();
        if reader.read_line(&mut line)? != 0 {
            bail!(
                "{} has more rows than its shard's runs",
                metas[k].0.display()
            );
        }
    }
    Ok(runs as u64)
}

/// The shards of `dir`, in order, each CSV with its description; every shard present, complete
/// and of one sweep and one grasplab version.
fn check(dir: &Path) -> Result<Vec<(PathBuf, ShardMeta)>> {
    let mut found: BTreeMap<ShardId, Found> = BTreeMap::new();
    let entries = fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    for entry in entries {
        let path = entry?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        if let Some((id, is_meta)) = ShardId::of_file_name(name) {
            let slot = found.entry(id).or_default();
            if is_meta {
                slot.meta = Some(path);
            } else {
                slot.csv = Some(path);
            }
        }
    }
    let Some(first) = found.keys().next().copied() else {
        bail!(
            "{} holds no shards (shard-K-of-N.csv and .json)",
            dir.display()
        );
    };
    let counts: Vec<usize> = {
        let mut n: Vec<usize> = found.keys().map(|id| id.shards).collect();
        n.sort_unstable();
        n.dedup();
        n
    };
    if counts.len() > 1 {
        bail!(
            "{} mixes sweeps cut into {} shards: merge one cut at a time",
            dir.display(),
            counts
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let shards = first.shards;
    let missing: Vec<String> = (0..shards)
        .filter_map(|k| ShardId::new(k, shards))
        .flat_map(|id| {
            let f = found.get(&id);
            let mut names = Vec::new();
            if f.and_then(|f| f.csv.as_ref()).is_none() {
                names.push(id.csv_name());
            }
            if f.and_then(|f| f.meta.as_ref()).is_none() {
                names.push(id.meta_name());
            }
            names
        })
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} lacks {} of the {shards} shards' files: {}",
            dir.display(),
            missing.len(),
            missing.join(", ")
        );
    }
    let mut out: Vec<(PathBuf, ShardMeta)> = Vec::with_capacity(shards);
    for (id, files) in found {
        let (Some(csv), Some(meta_path)) = (files.csv, files.meta) else {
            continue; // checked above
        };
        let meta: ShardMeta = fs::read_to_string(&meta_path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .with_context(|| format!("{} is not a shard's description", meta_path.display()))?;
        if meta.id != id {
            bail!(
                "{} describes shard {} of {}: a copy of that shard's file, so it is there twice",
                meta_path.display(),
                meta.id.shard,
                meta.id.shards
            );
        }
        if !meta.completed {
            bail!(
                "{} is incomplete: run it again to finish it (it continues after its last row)",
                csv.display()
            );
        }
        if let Some((first_csv, first)) = out.first() {
            if meta.grasplab_version != first.grasplab_version {
                bail!(
                    "{} was run by grasplab {} and {} by grasplab {}: run every shard with one version",
                    csv.display(),
                    meta.grasplab_version,
                    first_csv.display(),
                    first.grasplab_version
                );
            }
            if meta.sweep_hash != first.sweep_hash || meta.runs != first.runs {
                bail!(
                    "{} belongs to another sweep (hash {}) than {} (hash {})",
                    csv.display(),
                    meta.sweep_hash,
                    first_csv.display(),
                    first.sweep_hash
                );
            }
        }
        out.push((csv, meta));
    }
    Ok(out)
}
