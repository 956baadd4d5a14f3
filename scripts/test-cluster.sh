#!/usr/bin/env bash
# The cluster examples for real (docs/cluster.md), each compared byte for byte with the
# single-machine `grasplab sweep examples/cluster/sweep.json --out single.csv`:
#
#   slurm       a one-node Slurm cluster of its own (scripts/slurm-local.sh: munged, slurmctld
#               and slurmd on free loopback ports in a temporary folder), the example submitted
#               with examples/cluster/slurm/submit.sh (array job, then the merge job after it);
#               every task and the merge must complete with exit code 0, and the merged CSV
#               must equal the single-machine one. The daemons are stopped on any exit.
#   kubernetes  the manifests of examples/cluster/kubernetes/ validated offline
#               (kubernetes-validate --strict, in target/cluster-venv), checked against each
#               other (scripts/k8s-pod.py check), then the Indexed Job's container command run
#               for every index with JOB_COMPLETION_INDEX set, as its pods would (k8s-pod.py
#               run), the merge Job's command after them, and a retried pod of a finished index.
#   resume      a shard killed with SIGKILL after some rows (its last row torn), refused by
#               merge while incomplete, restarted, and merged.
#
#   scripts/test-cluster.sh [slurm|kubernetes|resume]...     (default: all three)
#   scripts/test-cluster.sh venv      # only makes the venv (scripts/test.sh, before the tests)
#
# GRASPLAB_BIN names the binary (default target/release/grasplab: cargo build --release -p
# grasplab). tests/cluster.rs runs each part. Needs root and Debian's slurm-wlm and munge for
# the Slurm part, python3 (venv, and PyPI the first time) for the Kubernetes part.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${GRASPLAB_BIN:-$root/target/release/grasplab}
sweep=$root/examples/cluster/sweep.json
manifests=$root/examples/cluster/kubernetes
venv=$root/target/cluster-venv
# kubernetes-validate's pinned release (the Kubernetes 1.37 schemas) and PyYAML, which
# scripts/k8s-pod.py reads the manifests with.
validate_pins=(kubernetes-validate==1.37.0 PyYAML==6.0.5)
# Shards of the Slurm and Kubernetes runs.
shards=4

parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(slurm kubernetes resume)
if [ "${parts[*]}" != venv ] && [ ! -x "$bin" ]; then
  echo "no grasplab binary at $bin (cargo build --release -p grasplab, or set GRASPLAB_BIN)" >&2
  exit 1
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/grasplab-cluster.XXXXXX")
# munged wants every folder above its socket searchable by all.
chmod 755 "$work"
slurm_dir=
background=()
cleanup() {
  local status=$?
  set +e
  for pid in "${background[@]}"; do
    kill -KILL "$pid" 2>/dev/null
  done
  [ -z "$slurm_dir" ] || "$root/scripts/slurm-local.sh" stop "$slurm_dir"
  if [ "$status" = 0 ]; then
    rm -rf "$work"
  else
    echo "test-cluster: failed (status $status); its files are in $work" >&2
  fi
}
trap cleanup EXIT
trap 'exit 143' TERM
trap 'exit 130' INT

step() { printf '\n--> %s\n' "$*"; }
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
# Data rows of a CSV file (lines after the header).
rows() { echo $(($(wc -l <"$1") - 1)); }

# The single-machine CSV, once.
reference() {
  if [ ! -f "$work/single.csv" ]; then
    timeout 300 "$bin" sweep "$sweep" --out "$work/single.csv" 2>"$work/single.log" ||
      fail "the single-machine sweep failed: $(cat "$work/single.log")"
    [ "$(rows "$work/single.csv")" -gt 0 ] || fail "the single-machine sweep wrote no rows"
  fi
}

# The runs of shard K of N: the rows of the single-machine CSV whose index (first column)
# is K modulo N.
runs_of_shard() {
  awk -F, -v k="$1" -v n="$2" 'NR > 1 && $1 % n == k' "$work/single.csv" | wc -l
}

# `grasplab sweep --count [--shards N]` against the single-machine CSV: the total on the first
# line, then `shard-K-of-N: RUNS` for each shard.
check_counts() {
  local n=$1 total out k expected
  total=$(rows "$work/single.csv")
  out=$(timeout 60 "$bin" sweep "$sweep" --count) || fail "sweep --count failed"
  [ "$out" = "$total" ] || fail "sweep --count says '$out', the sweep has $total runs"
  out=$(timeout 60 "$bin" sweep "$sweep" --count --shards "$n") || fail "sweep --count --shards $n failed"
  expected=$total
  for ((k = 0; k < n; k++)); do
    expected+=$'\n'"shard-$k-of-$n: $(runs_of_shard "$k" "$n")"
  done
  [ "$out" = "$expected" ] ||
    fail "sweep --count --shards $n says"$'\n'"$out"$'\n'"but the sweep's rows give"$'\n'"$expected"
  echo "sweep --count --shards $n agrees with the sweep ($total runs)"
}

# Each of the N shards' files exists and its JSON says complete with its own K, N and count.
check_shard_files() {
  local dir=$1 n=$2 k json
  for ((k = 0; k < n; k++)); do
    json=$dir/shard-$k-of-$n.json
    [ -f "$dir/shard-$k-of-$n.csv" ] || fail "no $dir/shard-$k-of-$n.csv"
    [ -f "$json" ] || fail "no $json"
    grep -Eq '"completed": *true' "$json" || fail "$json does not say completed: $(cat "$json")"
  done
}

# --- Slurm ---------------------------------------------------------------------------------

# "JobId JobState ExitCode ArrayTaskId" for each line scontrol gives of job $1 (one per array
# task; ArrayTaskId "-" for a job that is not an array).
job_states() {
  timeout 20 scontrol --oneliner show job "$1" | awk '{
    delete f
    for (i = 1; i <= NF; i++) { split($i, kv, "="); f[kv[1]] = substr($i, length(kv[1]) + 2) }
    print f["JobId"], f["JobState"], f["ExitCode"], ("ArrayTaskId" in f ? f["ArrayTaskId"] : "-")
  }'
}

# Waits until every line of job $1 is in a final state, at most $2 seconds.
wait_job() {
  local id=$1 deadline=$((SECONDS + $2)) states
  while :; do
    states=$(job_states "$id") || fail "scontrol show job $id failed"
    if ! awk '{print $2}' <<<"$states" |
      grep -Eqv '^(COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE|PREEMPTED)$'; then
      return 0
    fi
    [ "$SECONDS" -lt "$deadline" ] || fail "job $id not finished after $2 s: $states"
    sleep 0.5
  done
}

test_slurm() {
  step "slurm: a one-node cluster of its own"
  reference
  check_counts "$shards"
  slurm_dir=$work/slurm
  "$root/scripts/slurm-local.sh" start "$slurm_dir"
  export SLURM_CONF=$slurm_dir/slurm.conf
  sinfo

  step "slurm: examples/cluster/slurm/submit.sh, $shards array tasks and the merge"
  mkdir -p "$work/submit"
  local started=$SECONDS ids array merge
  ids=$(cd "$work/submit" && GRASPLAB=$bin timeout 60 \
    "$root/examples/cluster/slurm/submit.sh" "$sweep" "$shards" shards result.csv) ||
    fail "submit.sh failed"
  read -r array merge <<<"$ids"
  echo "array job $array, merge job $merge"
  wait_job "$merge" 300
  wait_job "$array" 60
  local states
  states=$(job_states "$array")
  echo "$states"
  [ "$(awk '{print $4}' <<<"$states" | sort -n | tr '\n' ' ')" = "$(seq -s ' ' 0 $((shards - 1))) " ] ||
    fail "expected array tasks 0 to $((shards - 1)): $states"
  awk '$2 != "COMPLETED" || $3 != "0:0" {bad = 1} END {exit bad}' <<<"$states" ||
    fail "an array task did not complete with exit code 0 (logs: $work/submit/grasplab-sweep-*.out)"
  states=$(job_states "$merge")
  echo "$states"
  [ "$(awk '{print $2, $3, $4}' <<<"$states")" = "COMPLETED 0:0 -" ] ||
    fail "the merge job did not complete with exit code 0: $(cat "$work"/submit/grasplab-merge-*.out)"
  echo "all done in $((SECONDS - started)) s after submission"

  check_shard_files "$work/submit/shards" "$shards"
  cmp "$work/submit/result.csv" "$work/single.csv" ||
    fail "the merged CSV of the Slurm array differs from the single-machine CSV"
  echo "slurm: the merged CSV equals the single-machine CSV ($(rows "$work/single.csv") runs)"
  "$root/scripts/slurm-local.sh" stop "$slurm_dir"
  slurm_dir=
  unset SLURM_CONF
}

# --- Kubernetes ----------------------------------------------------------------------------

# The venv with the pinned packages: made, or completed, when they are not all there.
ensure_venv() {
  local frozen pin missing=0
  frozen=$("$venv/bin/pip" freeze --disable-pip-version-check 2>/dev/null) || frozen=
  for pin in "${validate_pins[@]}"; do
    grep -qix -- "$pin" <<<"$frozen" || missing=1
  done
  [ "$missing" = 1 ] || return 0
  if [ -x "$venv/bin/pip" ]; then
    :
  elif ! python3 -m venv "$venv"; then
    rm -rf "$venv"
    "$root/scripts/apt-install.sh" "kubernetes-validate's venv" python3-venv
    python3 -m venv "$venv"
  fi
  "$venv/bin/pip" install --quiet --disable-pip-version-check "${validate_pins[@]}"
}

# Runs pod $2 (an index, or "" for a Job that is not indexed) of manifest $1 with the test's
# volumes; its output goes to $work/k8s/logs.
pod() {
  local manifest=$1 index=$2 log
  log=$work/k8s/logs/$(basename "$manifest" .yaml)${index:+-$index}.log
  local args=(run "$manifest" --path "$(dirname "$bin")"
    --volume "sweep=$work/k8s/volumes/sweep" --volume "results=$work/k8s/volumes/results")
  [ -z "$index" ] || args+=(--index "$index" --completions "$shards")
  timeout 300 "$venv/bin/python" "$root/scripts/k8s-pod.py" "${args[@]}" >"$log" 2>&1
}

test_kubernetes() {
  step "kubernetes: kubernetes-validate --strict (in $venv)"
  ensure_venv
  "$venv/bin/kubernetes-validate" --strict "$manifests"/*.yaml
  # --strict does reject what the schema does not know (so the pass above means something).
  sed 's/^  completionMode: Indexed$/  completionMode: Indexed\n  completionIndex: 0/' \
    "$manifests/sweep-job.yaml" >"$work/unknown-field.yaml"
  ! "$venv/bin/kubernetes-validate" --strict --quiet "$work/unknown-field.yaml" >/dev/null 2>&1 ||
    fail "kubernetes-validate --strict accepts an unknown field"
  "$venv/bin/python" "$root/scripts/k8s-pod.py" check \
    "$manifests/sweep-job.yaml" "$manifests/merge-job.yaml" "$manifests/pvc.yaml" ||
    fail "the manifests do not fit together"
  local described parallelism
  described=$("$venv/bin/python" "$root/scripts/k8s-pod.py" describe "$manifests/sweep-job.yaml")
  echo "sweep-job.yaml: completions and parallelism $described (run here with $shards and 2)"
  parallelism=2

  step "kubernetes: the Indexed Job's pods, JOB_COMPLETION_INDEX 0..$((shards - 1)), $parallelism at a time"
  reference
  mkdir -p "$work/k8s/volumes/sweep" "$work/k8s/volumes/results" "$work/k8s/logs"
  # The ConfigMap grasplab-sweep, key sweep.json, as its volume shows it.
  cp "$sweep" "$work/k8s/volumes/sweep/sweep.json"
  local k running=0 failed=0
  for ((k = 0; k < shards; k++)); do
    if [ "$running" -ge "$parallelism" ]; then
      wait -n || failed=$((failed + 1))
      running=$((running - 1))
    fi
    pod "$manifests/sweep-job.yaml" "$k" &
    running=$((running + 1))
  done
  while [ "$running" -gt 0 ]; do
    wait -n || failed=$((failed + 1))
    running=$((running - 1))
  done
  [ "$failed" = 0 ] || fail "$failed shard pods failed: $(tail -n 5 "$work"/k8s/logs/*)"
  check_shard_files "$work/k8s/volumes/results/shards" "$shards"

  step "kubernetes: the merge Job's pod"
  pod "$manifests/merge-job.yaml" "" || fail "the merge pod failed: $(cat "$work/k8s/logs/merge-job.log")"
  cmp "$work/k8s/volumes/results/result.csv" "$work/single.csv" ||
    fail "the merged CSV of the Indexed Job differs from the single-machine CSV"
  echo "kubernetes: the merged CSV equals the single-machine CSV"

  step "kubernetes: a retried pod of a finished index changes nothing"
  local shard=$work/k8s/volumes/results/shards/shard-1-of-$shards.csv
  cp "$shard" "$work/k8s/shard-before.csv"
  pod "$manifests/sweep-job.yaml" 1 || fail "the retried pod failed: $(cat "$work/k8s/logs/sweep-job-1.log")"
  cmp "$shard" "$work/k8s/shard-before.csv" || fail "the retried pod changed its finished shard"
  pod "$manifests/merge-job.yaml" "" || fail "the second merge failed"
  cmp "$work/k8s/volumes/results/result.csv" "$work/single.csv" || fail "the second merge differs"
  echo "kubernetes: the retry left the shard and the merge as they were"
}

# --- kill and resume -----------------------------------------------------------------------

test_resume() {
  step "resume: shard 0/2 killed with SIGKILL after a few rows"
  reference
  local dir=$work/resume n=2 csv json expected pid status=0
  csv=$dir/shard-0-of-$n.csv
  json=$dir/shard-0-of-$n.json
  expected=$(runs_of_shard 0 "$n")
  mkdir -p "$dir"
  # One worker thread: its 64 runs come in two chunks of 32 rows (grasplab writes a chunk of
  # 32 runs per thread at a time), so the kill lands in the second.
  RAYON_NUM_THREADS=1 "$bin" sweep "$sweep" --shard "0/$n" --out "$dir" 2>"$work/resume-1.log" &
  pid=$!
  background+=("$pid")
  local deadline=$((SECONDS + 60))
  until [ -f "$csv" ] && [ "$(wc -l <"$csv")" -ge 3 ]; do
    kill -0 "$pid" 2>/dev/null || break
    [ "$SECONDS" -lt "$deadline" ] || fail "shard 0/$n wrote fewer than 2 rows in 60 s"
    sleep 0.01
  done
  kill -KILL "$pid" 2>/dev/null || true
  wait "$pid" || status=$?
  [ "$status" = 137 ] ||
    fail "shard 0/$n ended with status $status before it was killed: $(cat "$work/resume-1.log")"
  local done_rows
  done_rows=$(rows "$csv")
  echo "killed after $done_rows of $expected rows"
  [ "$done_rows" -lt "$expected" ] || fail "the killed shard already has all $expected rows"
  if [ -f "$json" ]; then
    ! grep -Eq '"completed": *true' "$json" || fail "the killed shard says it is complete"
  fi
  # As if the kill had come in the middle of writing a row: its last 9 bytes are lost.
  truncate -s -9 "$csv"

  step "resume: merge refuses the missing shard 1/$n, then (once it ran) the incomplete 0/$n"
  refused() {
    ! timeout 60 "$bin" sweep merge "$dir" --out "$work/resume.csv" 2>"$work/merge-refused.log" ||
      fail "merge accepted $1"
    grep -q -- "$2" "$work/merge-refused.log" ||
      fail "merge refused, but not naming $2: $(cat "$work/merge-refused.log")"
    [ ! -e "$work/resume.csv" ] || fail "the refused merge left a result file"
    echo "merge refused: $(tail -n 1 "$work/merge-refused.log")"
  }
  refused "a missing shard" "shard-1-of-$n"
  timeout 300 "$bin" sweep "$sweep" --shard "1/$n" --out "$dir" 2>"$work/resume-2.log" ||
    fail "shard 1/$n failed: $(cat "$work/resume-2.log")"
  refused "an incomplete shard" "shard-0-of-$n"

  step "resume: shard 0/$n restarted and merged"
  timeout 300 "$bin" sweep "$sweep" --shard "0/$n" --out "$dir" 2>"$work/resume-3.log" ||
    fail "the restarted shard failed: $(cat "$work/resume-3.log")"
  cat "$work/resume-3.log"
  [ "$(rows "$csv")" = "$expected" ] || fail "the restarted shard has $(rows "$csv") rows, not $expected"
  check_shard_files "$dir" "$n"
  timeout 60 "$bin" sweep merge "$dir" --out "$work/resume.csv" || fail "the merge failed"
  cmp "$work/resume.csv" "$work/single.csv" ||
    fail "the merge after the kill and restart differs from the single-machine CSV"
  echo "resume: the merged CSV equals the single-machine CSV"
}

for part in "${parts[@]}"; do
  case $part in
    slurm) test_slurm ;;
    kubernetes) test_kubernetes ;;
    resume) test_resume ;;
    venv) ensure_venv ;;
    *)
      echo "unknown part '$part' (slurm, kubernetes, resume, venv)" >&2
      exit 2
      ;;
  esac
done
echo "test-cluster: ${parts[*]}: passed"
