//! One shard of a sweep, on any machine: which shard (a flag, or the engine that launched the
//! process: a Slurm array task, a Kubernetes Indexed Job's pod), its files, and a restart that
//! continues after the last complete row (a requeued task or a retried pod costs nothing).

use std::fs::{self, File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use sim_core::scenario::SweepPlan;

use super::stream::{Progress, run_rows};
use crate::outputs::sweep_rows::SweepColumns;
use crate::outputs::sweep_shards::{ShardId, ShardMeta, line_index};

/// The grasplab version shards record.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Parses `K/N` (the `--shard` flag).
///
/// # Errors
/// Not two numbers with `K < N`.
pub fn parse_shard(text: &str) -> Result<ShardId, String> {
    let (k, n) = text
        .split_once('/')
        .ok_or_else(|| format!("`{text}`: expected K/N, e.g. 0/8"))?;
    let number = |s: &str| {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{text}`: `{s}` is not a whole number"))
    };
    let (k, n) = (number(k)?, number(n)?);
    ShardId::new(k, n).ok_or_else(|| format!("`{text}`: K must be below N (0 <= K < N)"))
}

/// The shard this process runs: `--shard`; else, with `--shards N`, Kubernetes'
/// `JOB_COMPLETION_INDEX`; else a Slurm array task's `SLURM_ARRAY_TASK_*`; else none (the
/// whole sweep). `env` reads a variable.
///
/// # Errors
/// `--shards` without an index, or an index or Slurm array that does not make a shard.
pub fn select(
    shard: Option<ShardId>,
    shards: Option<usize>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Option<ShardId>> {
    if let Some(id) = shard {
        if shards.is_some_and(|n| n != id.shards) {
            bail!("--shard {}/{} and --shards disagree", id.shard, id.shards);
        }
        return Ok(Some(id));
    }
    let number = |name: &str| -> Result<Option<usize>> {
        env(name)
            .map(|v| {
                v.trim().parse::<usize>().with_context(|| {
                    format!("{name}={v:?} is not a whole number; pass --shard K/N")
                })
            })
            .transpose()
    };
    if let Some(n) = shards {
        let Some(k) = number("JOB_COMPLETION_INDEX")? else {
            bail!(
                "--shards {n} needs the shard's index: pass --shard K/{n}, or run as a \
                 Kubernetes Indexed Job (JOB_COMPLETION_INDEX)"
            );
        };
        return ShardId::new(k, n).map(Some).with_context(|| {
            format!("JOB_COMPLETION_INDEX={k} is not below --shards {n} (the Job's completions)")
        });
    }
    let Some(id) = number("SLURM_ARRAY_TASK_ID")? else {
        return Ok(None);
    };
    let min = number("SLURM_ARRAY_TASK_MIN")?;
    let step = number("SLURM_ARRAY_TASK_STEP")?;
    let count = number("SLURM_ARRAY_TASK_COUNT")?;
    let max = number("SLURM_ARRAY_TASK_MAX")?;
    let stepped = |min: usize, step: usize, count: usize| {
        let evenly = id >= min
            && step > 0
            && (id - min).is_multiple_of(step)
            && max.is_none_or(|max| Some(max) == min.checked_add(step * (count.max(1) - 1)));
        evenly
            .then(|| ShardId::new((id - min) / step, count))
            .flatten()
    };
    match (min, step, count) {
        (Some(min), Some(step), Some(count)) => stepped(min, step, count).map(Some).with_context(|| {
            format!(
                "this Slurm array (task {id}, min {min}, step {step}, count {count}{}) is not an \
                 evenly stepped range such as --array=0-99 or 0-99:3: pass --shard K/N",
                max.map_or_else(String::new, |m| format!(", max {m}"))
            )
        }),
        _ => bail!(
            "SLURM_ARRAY_TASK_ID={id} without SLURM_ARRAY_TASK_MIN, _STEP and _COUNT: pass \
             --shard K/N"
        ),
    }
}

/// What running a shard did.
#[derive(Debug)]
pub struct ShardRun {
    /// Its CSV.
    pub csv: PathBuf,
    /// Rows found from an earlier attempt.
    pub resumed: u64,
    /// Rows run now.
    pub ran: u64,
}

/// Runs shard `id` of `plan` into `dir`: `shard-K-of-N.csv` (the header, then each row as it
/// finishes, written whole) and `shard-K-of-N.json` (written before, and again, completed,
/// after). A shard already begun continues after its last complete row (a torn last line is
/// dropped); one of another sweep is refused.
///
/// # Errors
/// I/O, or files in `dir` that belong to another sweep or are damaged.
pub fn run_shard(
    plan: &SweepPlan,
    columns: &SweepColumns,
    id: ShardId,
    dir: &Path,
    tty: bool,
) -> Result<ShardRun> {
    fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let csv = dir.join(id.csv_name());
    let meta_path = dir.join(id.meta_name());
    let mut meta = ShardMeta::new(plan, id, VERSION);
    let header = columns.header();
    let resumed = if csv.exists() {
        check_same_sweep(&meta_path, &meta)?;
        resume(&csv, &header, id, meta.shard_runs)?
    } else {
        fs::write(&csv, format!("{header}\n"))
            .with_context(|| format!("cannot write {}", csv.display()))?;
        0
    };
    write_meta(&meta_path, &meta)?;
    let mut file = OpenOptions::new()
        .append(true)
        .open(&csv)
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let skip = usize::try_from(resumed).unwrap_or(usize::MAX);
    let mut progress = Progress::new(meta.shard_runs, tty, false);
    let ran = run_rows(
        plan,
        columns,
        id.indices(plan.len()).skip(skip),
        &mut progress,
        resumed,
        |row| file.write_all(format!("{}\n", columns.csv_line(row)).as_bytes()),
    )
    .with_context(|| format!("cannot write {}", csv.display()))?;
    file.sync_all()
        .with_context(|| format!("cannot write {}", csv.display()))?;
    meta.completed = true;
    write_meta(&meta_path, &meta)?;
    Ok(ShardRun { csv, resumed, ran })
}

/// Refuses to continue a shard whose description is not this sweep's shard.
fn check_same_sweep(meta_path: &Path, expected: &ShardMeta) -> Result<()> {
    let found: ShardMeta = fs::read_to_string(meta_path)
        .ok()
        .and_then(|text| serde_json::from_str(&text).ok())
        .with_context(|| {
            format!(
                "{} is missing or unreadable beside its CSV: remove the CSV to start the shard again",
                meta_path.display()
            )
        })?;
    let same = found.sweep_hash == expected.sweep_hash
        && found.id == expected.id
        && found.runs == expected.runs;
    if !same {
        bail!(
            "{} belongs to another sweep (hash {}, grasplab {}; this one is {}, grasplab {}): \
             write to another folder, or remove the shard's files",
            meta_path.display(),
            found.sweep_hash,
            found.grasplab_version,
            expected.sweep_hash,
            expected.grasplab_version
        );
    }
    Ok(())
}

/// Reads a begun shard's CSV: checks its header and that its rows are the shard's first runs in
/// order, cuts a torn last line, and returns how many complete rows it holds.
fn resume(csv: &Path, header: &str, id: ShardId, shard_runs: usize) -> Result<u64> {
    let damaged = |why: String| anyhow::anyhow!("{} is damaged: {why}", csv.display());
    let mut reader =
        BufReader::new(File::open(csv).with_context(|| format!("cannot read {}", csv.display()))?);
    let mut line = String::new();
    let mut complete_len = 0u64;
    let mut rows = 0u64;
    let mut first = true;
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .with_context(|| format!("cannot read {}", csv.display()))?;
        if n == 0 || !line.ends_with('\n') {
            break; // the end, or a torn line
        }
        let text = line.trim_end_matches('\n');
        if first {
            if text != header {
                return Err(damaged("its header is not this sweep's".into()));
            }
            first = false;
        } else {
            let expected = id.shard as u64 + rows * id.shards as u64;
            if line_index(text).map(|i| i as u64) != Some(expected) || rows >= shard_runs as u64 {
                return Err(damaged(format!(
                    "row {} is not run {expected}: remove it to start the shard again",
                    rows + 1
                )));
            }
            rows += 1;
        }
        complete_len += n as u64;
    }
    if first {
        // Not even the header was written whole.
        fs::write(csv, format!("{header}\n"))
            .with_context(|| format!("cannot write {}", csv.display()))?;
        return Ok(0);
    }
    let file = OpenOptions::new()
        .write(true)
        .open(csv)
        .with_context(|| format!("cannot write {}", csv.display()))?;
    file.set_len(complete_len)
        .with_context(|| format!("cannot cut the torn last line of {}", csv.display()))?;
    Ok(rows)
}

/// Writes a shard's description whole (to a temporary file, then renamed over it).
fn write_meta(path: &Path, meta: &ShardMeta) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(meta)?;
    fs::write(&tmp, format!("{text}\n"))
        .and_then(|()| fs::rename(&tmp, path))
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;

    fn env(vars: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> + use<> {
        let map: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect();
        move |name| map.get(name).cloned()
    }

    fn id(k: usize, n: usize) -> Option<ShardId> {
        ShardId::new(k, n)
    }

    #[test]
    fn the_shard_comes_from_the_flag_kubernetes_or_slurm() {
        let none = env(&[]);
        assert_eq!(select(id(2, 4), None, &none).unwrap(), id(2, 4));
        assert!(select(id(2, 4), Some(5), &none).is_err());
        assert_eq!(select(None, None, &none).unwrap(), None);
        // Kubernetes: the index, and N from --shards.
        let k8s = env(&[("JOB_COMPLETION_INDEX", "3")]);
        assert_eq!(select(None, Some(8), &k8s).unwrap(), id(3, 8));
        assert!(select(None, Some(3), &k8s).is_err());
        assert!(select(None, Some(8), &none).is_err());
        // Slurm: K = (ID - MIN) / STEP of COUNT; --array=0-9:3 is IDs 0, 3, 6, 9.
        let slurm = |task: &str, max: &str| {
            env(&[
                ("SLURM_ARRAY_TASK_ID", task),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", max),
                ("SLURM_ARRAY_TASK_STEP", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
            ])
        };
        assert_eq!(select(None, None, &slurm("6", "9")).unwrap(), id(2, 4));
        assert_eq!(select(None, None, &slurm("9", "9")).unwrap(), id(3, 4));
        // Not on the range's steps, or a list such as --array=0,3,6,10.
        let e = select(None, None, &slurm("7", "9"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--shard K/N"), "{e}");
        assert!(select(None, None, &slurm("6", "10")).is_err());
        let partial = env(&[("SLURM_ARRAY_TASK_ID", "1")]);
        assert!(select(None, None, &partial).is_err());
        // The flag wins over the environment.
        assert_eq!(select(id(0, 2), None, &slurm("6", "9")).unwrap(), id(0, 2));
    }

    #[test]
    fn shard_flags_parse_or_say_why_not() {
        assert_eq!(parse_shard("3/8"), Ok(ShardId::new(3, 8).unwrap()));
        for bad in ["8/8", "3", "a/8", "-1/8", "3/0"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}
