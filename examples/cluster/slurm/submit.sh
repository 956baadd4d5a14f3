#!/usr/bin/env bash
# Submits a sharded grasplab sweep to Slurm: the array job (sweep.sbatch, one task per shard)
# and the merge job (merge.sbatch) that runs once every task has succeeded. Prints the two job
# ids. Paths are as the jobs see them: relative ones from the folder you submit in.
#
#   submit.sh SWEEP.json SHARDS SHARD_DIR RESULT.csv [sbatch option...]
#
# The sbatch options (e.g. --partition=..., --account=...) go to both jobs.
set -euo pipefail
if [ $# -lt 4 ]; then
  echo "usage: $0 SWEEP.json SHARDS SHARD_DIR RESULT.csv [sbatch option...]" >&2
  exit 2
fi
sweep=$1 shards=$2 shard_dir=$3 result=$4
shift 4
here=$(cd "$(dirname "$0")" && pwd)
case $shards in '' | *[!0-9]* | 0) echo "SHARDS must be a positive number, got '$shards'" >&2; exit 2 ;; esac
array=$(sbatch --parsable --array="0-$((shards - 1))" "$@" "$here/sweep.sbatch" "$sweep" "$shard_dir")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" "$@" "$here/merge.sbatch" "$shard_dir" "$result")
merge=${merge%%;*}
echo "$array $merge"
