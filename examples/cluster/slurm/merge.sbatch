#!/bin/bash
# Merges the shards of a grasplab sweep into one CSV, byte for byte the single-machine
# `grasplab sweep SWEEP.json --out RESULT.csv` (docs/cluster.md). grasplab refuses a missing,
# incomplete, duplicate or foreign shard (another sweep, another grasplab version), and then
# this job fails.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID merge.sbatch SHARD_DIR RESULT.csv
#
# afterok waits for every task of the array; if one fails the merge is cancelled rather than
# left pending forever (--kill-on-invalid-dep).
#SBATCH --job-name=grasplab-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=256M
#SBATCH --time=01:00:00
#SBATCH --kill-on-invalid-dep=yes
#SBATCH --output=grasplab-merge-%j.out
set -euo pipefail
shard_dir=${1:?usage: sbatch merge.sbatch SHARD_DIR RESULT.csv}
result=${2:?usage: sbatch merge.sbatch SHARD_DIR RESULT.csv}
exec "${GRASPLAB:-grasplab}" sweep merge "$shard_dir" --out "$result"
