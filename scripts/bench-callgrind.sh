#!/usr/bin/env bash
# The step's guard (issue 16, item 4; docs/performance.md): `grasplab bench --callgrind` counts
# the instructions of `grasplab run PRESET --json` for every preset with valgrind's callgrind
# (load-independent, unlike wall times on a shared machine) and prints them per run and per
# right-hand-side evaluation beside the wall times; this script then fails if a preset's count
# exceeds its budget in scripts/callgrind-budget.txt by more than 2 % (compiler and libc updates
# move counts by a little; a slower step by more).
#
#   scripts/bench-callgrind.sh [GRASPLAB]   (default target/release/grasplab; build it first)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/grasplab}
budget=scripts/callgrind-budget.txt
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
[ -x "$bin" ] || { echo "$bin: no such binary (cargo build --release -p grasplab)" >&2; exit 2; }
report=$(mktemp)
trap 'rm -f "$report"' EXIT
"$bin" bench --callgrind --json --repeat 3 >"$report"
python3 - "$report" "$budget" <<'PY'
import json, sys
report = json.load(open(sys.argv[1]))
budget = {}
for line in open(sys.argv[2]):
    line = line.split("#", 1)[0].split()
    if line:
        budget[line[0]] = int(line[1])
print(f"{'preset':<26} {'instructions':>13} {'per eval':>9} {'evals':>7} {'run json ms':>11} {'budget':>13}")
over = []
for p in report["presets"]:
    c = p["callgrind"]
    b = budget.get(p["preset"])
    print(f"{p['preset']:<26} {c['instructions']:>13,} {c['per_evaluation']:>9.0f} {p['evaluations']:>7} "
          f"{p['run_json_ms']:>11.2f} {b if b is None else format(b, ','):>13}")
    if b is None:
        over.append(f"{p['preset']}: no budget in {sys.argv[2]}")
    elif c["instructions"] > 1.02 * b:
        over.append(f"{p['preset']}: {c['instructions']:,} instructions, over its budget {b:,} by more than 2 %")
if over:
    print("\n".join(over), file=sys.stderr)
    sys.exit(1)
print("every preset within 2 % of its budget")
PY
