#!/bin/bash
# One task of a sharded grasplab sweep (docs/cluster.md). Each array task runs the runs whose
# index % SLURM_ARRAY_TASK_COUNT == (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN) / _STEP: grasplab
# reads those variables itself. Its rows go to SHARD_DIR/shard-K-of-N.csv as they finish, and
# SHARD_DIR/shard-K-of-N.json says whether it is complete; a requeued task continues after its
# last complete row.
#
#   sbatch [--array=0-(N-1)] sweep.sbatch SWEEP.json SHARD_DIR
#
# (submit.sh submits it with the merge job.) The array's size is the number of shards N; size it
# with `grasplab sweep SWEEP.json --count --shards N`. `--array=0-99%20` runs at most 20
# tasks at a time. GRASPLAB names the binary (default: grasplab on PATH); sbatch passes the
# submitting shell's environment on.
#SBATCH --job-name=grasplab-sweep
#SBATCH --array=0-99
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=256M
#SBATCH --time=00:30:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=grasplab-sweep-%A_%a.out
set -euo pipefail
sweep=${1:?usage: sbatch sweep.sbatch SWEEP.json SHARD_DIR}
shard_dir=${2:?usage: sbatch sweep.sbatch SWEEP.json SHARD_DIR}
# One worker thread per CPU Slurm gave the task, not one per CPU of the node.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
mkdir -p "$shard_dir"
exec "${GRASPLAB:-grasplab}" sweep "$sweep" --out "$shard_dir"
