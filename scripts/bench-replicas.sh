#!/usr/bin/env bash
# Jobs per second through 1, 2 and 3 `grasplab serve` replicas behind nginx on one PostgreSQL
# database, against one SQLite node, in one run (docs/deploy.md has a measured table); then
# the store's cost per job, from the throughput of near-empty jobs. A benchmark, not a test.
#
#   scripts/bench-replicas.sh            # JOBS=40 runs of about 1 s, TINY=300 near-empty jobs
#
# The "1-second run": the Fig. 7 preset (scenarios/fig7_shaping_90.json), 5 simulated seconds
# with fixed-step RK4 at dt = 1e-5 s (500,000 steps), a sample every 0.01 s (501 samples):
# 0.76–0.90 s of one core here. The near-empty job: the same preset for 1 ms. Every replica
# has the default workers (one per core) and all share this machine's cores with PostgreSQL,
# nginx and the client (8 curl processes submitting, one polling). Needs PostgreSQL's
# binaries, nginx, curl and python3 (for the job bodies); a throw-away cluster and nginx of
# its own, stopped at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-40}
TINY=${TINY:-300}
bin=target/release/grasplab
[ -x "$bin" ] || cargo build --release --locked -p grasplab
pgbin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)
[ -n "$pgbin" ] || { echo "needs PostgreSQL (apt-get install postgresql)" >&2; exit 1; }
nginx=$(command -v nginx || echo /usr/sbin/nginx)
[ -x "$nginx" ] || { echo "needs nginx (apt-get install nginx)" >&2; exit 1; }

work=$(mktemp -d /tmp/grasplab-bench-XXXXXX)
chmod 755 "$work"
pids=()
as_pg() { if [ "$(id -u)" = 0 ]; then su postgres -s /bin/sh -c "$*"; else sh -c "$*"; fi; }
stop_replicas() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
  [ -f "$work/nginx/nginx.pid" ] && kill "$(cat "$work/nginx/nginx.pid")" 2>/dev/null || true
  sleep 0.3
}
cleanup() {
  stop_replicas
  as_pg "$pgbin/pg_ctl -D $work/pg/data -m immediate stop" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

mkdir -p "$work/pg"
[ "$(id -u)" = 0 ] && chown postgres:postgres "$work/pg"
pgport=$(free_port)
as_pg "$pgbin/initdb -D $work/pg/data -A trust -U postgres --no-sync" >/dev/null
as_pg "$pgbin/pg_ctl -D $work/pg/data -l $work/pg/log -w start -o '-p $pgport -k $work/pg -c listen_addresses=127.0.0.1 -c max_connections=200'" >/dev/null

python3 - "$work" <<'PY'
import json, sys
work = sys.argv[1]
scenario = json.load(open("scenarios/fig7_shaping_90.json"))
run = dict(scenario, duration_secs=5, sample_interval_secs=0.01,
           integrator={"method": "rk4", "dt_secs": 1e-5})
tiny = dict(scenario, duration_secs=0.001)
json.dump({"scenario": run}, open(f"{work}/run.json", "w"))
json.dump({"scenario": tiny}, open(f"{work}/tiny.json", "w"))
PY

# start_replicas N DATABASE: N replicas on free ports (their ports in $ports).
start_replicas() {
  local n=$1 database=$2
  ports=()
  for k in $(seq 1 "$n"); do
    local port
    port=$(free_port)
    mkdir -p "$work/data-$k"
    RUST_LOG=warn "$bin" serve --addr "127.0.0.1:$port" --data-dir "$work/data-$k" \
      --database "$database" --replica-id "bench-$k" --max-duration-secs 600 >/dev/null &
    pids+=($!)
    ports+=("$port")
  done
  for port in "${ports[@]}"; do
    for _ in $(seq 200); do curl -fs "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.05; done
  done
}

# start_nginx: deploy/nginx.conf in front of $ports, on $nginx_port.
start_nginx() {
  mkdir -p "$work/nginx/tmp" && chmod -R a+rwx "$work/nginx/tmp"
  nginx_port=$(free_port)
  local servers=""
  for port in "${ports[@]}"; do servers+="        server 127.0.0.1:$port max_fails=1 fail_timeout=2s;\n"; done
  {
    echo "pid $work/nginx/nginx.pid; error_log $work/nginx/error.log warn;"
    awk -v servers="$servers" -v listen="        listen 127.0.0.1:$nginx_port;" -v tmp="$work/nginx/tmp" '
      /^        server grasplab-/ { if (!done) { printf "%s", servers; done = 1 } next }
      $0 == "        listen 8080;" { print listen; next }
      $0 == "http {" { print; print "    access_log off; client_body_temp_path " tmp "/b; proxy_temp_path " tmp "/p; fastcgi_temp_path " tmp "/f; uwsgi_temp_path " tmp "/u; scgi_temp_path " tmp "/s;"; next }
      { print }' deploy/nginx.conf
  } >"$work/nginx/nginx.conf"
  "$nginx" -p "$work/nginx" -e "$work/nginx/error.log" -c "$work/nginx/nginx.conf"
  for _ in $(seq 100); do curl -fs "http://127.0.0.1:$nginx_port/readyz" >/dev/null && break; sleep 0.05; done
}

# measure URL BODY COUNT: jobs per second from the first submission to the last success.
measure() {
  local url=$1 body=$2 count=$3 start end done
  start=$(date +%s.%N)
  seq "$count" | xargs -P 8 -I{} curl -fsS -o /dev/null -H 'content-type: application/json' \
    --data-binary "@$body" "$url/api/v1/jobs"
  while :; do
    done=$(curl -fs "${ports_metrics}/metrics" | awk -F'} ' '/^grasplab_jobs\{.*state="succeeded"\}/ { print $2 }')
    [ "${done:-0}" -ge "$count" ] && break
    sleep 0.05
  done
  end=$(date +%s.%N)
  python3 -c "import sys; j, t = int(sys.argv[1]), float(sys.argv[3]) - float(sys.argv[2]); print(f'{j / t:.2f} jobs/s ({j} jobs in {t:.2f} s)')" "$count" "$start" "$end"
}

n_db=0
fresh_database() { n_db=$((n_db + 1)); "$pgbin/createdb" -h 127.0.0.1 -p "$pgport" -U postgres "bench$n_db"; database="postgres://postgres@127.0.0.1:$pgport/bench$n_db"; }

echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) before; $JOBS runs of about 1 s each"
echo "setup | 1-second runs | near-empty jobs ($TINY)"
for n in 1 2 3; do
  fresh_database
  start_replicas "$n" "$database"
  start_nginx
  ports_metrics="http://127.0.0.1:${ports[0]}"
  long=$(measure "http://127.0.0.1:$nginx_port" "$work/run.json" "$JOBS")
  stop_replicas
  fresh_database
  start_replicas "$n" "$database"
  start_nginx
  ports_metrics="http://127.0.0.1:${ports[0]}"
  tiny=$(measure "http://127.0.0.1:$nginx_port" "$work/tiny.json" "$TINY")
  stop_replicas
  echo "$n replica(s), PostgreSQL, nginx | $long | $tiny"
done
rm -rf "$work"/data-*
start_replicas 1 "sqlite://$work/long.sqlite3"
ports_metrics="http://127.0.0.1:${ports[0]}"
long=$(measure "$ports_metrics" "$work/run.json" "$JOBS")
stop_replicas
start_replicas 1 "sqlite://$work/tiny.sqlite3"
ports_metrics="http://127.0.0.1:${ports[0]}"
tiny=$(measure "$ports_metrics" "$work/tiny.json" "$TINY")
stop_replicas
echo "1 node, SQLite, no nginx | $long | $tiny"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
