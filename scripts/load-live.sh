#!/usr/bin/env bash
# The README's live load measurement: a `grasplab serve` process and the load generator
# (server/examples/load_live.rs) as a process of its own, on loopback. Builds both (release),
# starts the server on a free port with a fresh data folder, runs the generator against it
# (200 sessions of the Fig. 7 preset, 10 s at real time, 30 Hz, the playground's subscription:
# binary frames of every column), then prints the load average, both processes' CPU time and
# the server's live counters, and stops the server. Arguments go to the generator (e.g.
# --sessions 100, --secs 5, --format json, --ramp-secs 2).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked -p grasplab --bin grasplab --example load_live
data=$(mktemp -d)
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
target/release/grasplab serve --addr "127.0.0.1:$port" --data-dir "$data" --max-live-opening 256 >"$data/serve.log" 2>&1 &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true; rm -rf "$data"' EXIT
for _ in $(seq 100); do
  curl -sf "http://127.0.0.1:$port/healthz" >/dev/null && break
  sleep 0.1
done
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
TIMEFORMAT='generator CPU: user %U s, system %S s (wall %R s)'
time target/release/examples/load_live --url "ws://127.0.0.1:$port/api/v1/live" --server-pid "$server" "$@"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
ticks=$(getconf CLK_TCK)
awk -v hz="$ticks" '{ printf "server CPU: user %.2f s, system %.2f s\n", $14 / hz, $15 / hz }' "/proc/$server/stat"
curl -s "http://127.0.0.1:$port/metrics" | grep -E '^grasplab_live_(frames|samples)'
