//! A sweep cut into shards: shard `K` of `N` holds the runs whose index is `K` modulo `N`, in
//! `shard-K-of-N.csv` (the sweep CSV's header and those rows, in index order), described by
//! `shard-K-of-N.json` ([`ShardMeta`]). Merging the `N` files round-robin gives the sweep's CSV
//! byte for byte. The content hash ([`sweep_hash`]) tells one sweep's shards from another's.

use serde::{Deserialize, Serialize};
use sim_core::hash::fnv1a64;
use sim_core::scenario::SweepPlan;

/// Which shard: `shard` of `shards`, `0 <= shard < shards`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ShardId {
    /// This shard's number, from 0.
    pub shard: usize,
    /// How many shards the sweep is cut into (>= 1).
    pub shards: usize,
}

impl ShardId {
    /// The shard, if `shard < shards`.
    pub fn new(shard: usize, shards: usize) -> Option<Self> {
        (shard < shards).then_some(Self { shard, shards })
    }

    /// Its rows' file name, `shard-K-of-N.csv`.
    pub fn csv_name(self) -> String {
        format!("shard-{}-of-{}.csv", self.shard, self.shards)
    }

    /// Its description's file name, `shard-K-of-N.json`.
    pub fn meta_name(self) -> String {
        format!("shard-{}-of-{}.json", self.shard, self.shards)
    }

    /// The shard a file name (`shard-K-of-N.csv` or `.json`) belongs to, and whether it is the
    /// description.
    pub fn of_file_name(name: &str) -> Option<(Self, bool)> {
        let (stem, meta) = match name.rsplit_once('.')? {
            (stem, "json") => (stem, true),
            (stem, "csv") => (stem, false),
            _ => return None,
        };
        let (k, n) = stem.strip_prefix("shard-")?.split_once("-of-")?;
        let id = Self::new(k.parse().ok()?, n.parse().ok()?)?;
        (id.csv_name().strip_suffix(".csv") == Some(stem)).then_some((id, meta))
    }

    /// The indices of its runs in a sweep of `runs`: `shard`, `shard + shards`, …
    pub fn indices(self, runs: usize) -> impl Iterator<Item = usize> {
        (self.shard..runs).step_by(self.shards)
    }
}

/// What `shard-K-of-N.json` says about its shard.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardMeta {
    /// The sweep's content hash ([`sweep_hash`]): shards of one sweep share it.
    pub sweep_hash: String,
    /// The grasplab version that ran the shard (part of the hash).
    pub grasplab_version: String,
    /// Which shard.
    #[serde(flatten)]
    pub id: ShardId,
    /// The runs of the whole sweep.
    pub runs: usize,
    /// The runs of this shard.
    pub shard_runs: usize,
    /// Whether every run of the shard is in its CSV.
    pub completed: bool,
}

impl ShardMeta {
    /// The description of shard `id` of `plan`, run by grasplab `version`, not yet complete.
    pub fn new(plan: &SweepPlan, id: ShardId, version: &str) -> Self {
        Self {
            sweep_hash: sweep_hash(plan, version),
            grasplab_version: version.to_owned(),
            id,
            runs: plan.len(),
            shard_runs: plan.shard_len(id.shard, id.shards),
            completed: false,
        }
    }
}

/// The content hash of a sweep as run by grasplab `version`: FNV-1a (64-bit, 16 hex digits) of
/// the version and the resolved sweep (presets expanded, so a preset that changes between
/// versions changes the hash, and a preset and its inline copy hash alike).
pub fn sweep_hash(plan: &SweepPlan, version: &str) -> String {
    let text = format!("grasplab {version}\n{}", plan.resolved_json());
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// The index in a sweep CSV line (its first cell), if it has one.
pub fn line_index(line: &str) -> Option<usize> {
    line.split_once(',')
        .map_or(line, |(first, _)| first)
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use sim_core::scenario::Sweep;

    use super::*;

    #[test]
    fn file_names_round_trip_and_others_are_not_shards() {
        let id = ShardId::new(3, 12).unwrap();
        assert_eq!(id.csv_name(), "shard-3-of-12.csv");
        assert_eq!(ShardId::of_file_name(&id.csv_name()), Some((id, false)));
        assert_eq!(ShardId::of_file_name(&id.meta_name()), Some((id, true)));
        for other in [
            "shard-3-of-3.csv",
            "shard-03-of-12.csv",
            "shard-3-of-12.txt",
            "rows.csv",
            "shard--of-2.json",
        ] {
            assert_eq!(ShardId::of_file_name(other), None, "{other}");
        }
        assert_eq!(ShardId::new(2, 2), None);
        assert_eq!(id.indices(40).collect::<Vec<_>>(), vec![3, 15, 27, 39]);
    }

    #[test]
    fn the_hash_changes_with_the_sweep_and_the_version() {
        let plan = |gamma: u32| {
            Sweep::from_json(&format!(
                r#"{{"preset": "fig7_shaping_90", "parameters": [{{"path": "controller.gamma_s_deg", "values": [0, {gamma}]}}]}}"#
            ))
            .unwrap()
            .plan()
            .unwrap()
        };
        let a = sweep_hash(&plan(90), "1.0.0");
        assert_eq!(a.len(), 16);
        assert_eq!(a, sweep_hash(&plan(90), "1.0.0"));
        assert_ne!(a, sweep_hash(&plan(45), "1.0.0"));
        assert_ne!(a, sweep_hash(&plan(90), "1.0.1"));
        let meta = ShardMeta::new(&plan(90), ShardId::new(1, 3).unwrap(), "1.0.0");
        assert_eq!((meta.runs, meta.shard_runs, meta.completed), (2, 1, false));
        let text = serde_json::to_string(&meta).unwrap();
        assert!(text.contains(r#""shard":1,"shards":3"#), "{text}");
        assert_eq!(serde_json::from_str::<ShardMeta>(&text).unwrap(), meta);
    }

    #[test]
    fn a_line_index_is_its_first_cell() {
        assert_eq!(line_index("12,0.5,ok"), Some(12));
        assert_eq!(line_index("7"), Some(7));
        assert_eq!(line_index("index,a"), None);
        assert_eq!(line_index(""), None);
    }
}
