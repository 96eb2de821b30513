#!/usr/bin/env bash
# Throughput of `flapsweep worker` processes sharing one store (docs/performance.md): an API that
# solves nothing, W workers of --concurrency 1 each, and a sweep of fresh points (never in the
# cache); points per second from the workers' start to the sweep's completion.
#
#   benches/workers.sh [cheap|seed] [POINTS] [WORKERS…]     e.g. benches/workers.sh cheap 40 1 2
#
# The store is an SQLite file, or FLAPSWEEP_BENCH_DATABASE (a PostgreSQL URL whose schema this
# script may fill). Needs target/release/flapsweep (cargo build --release).
set -euo pipefail
kind=${1:-cheap}
points=${2:-40}
shift $(( $# > 2 ? 2 : $# ))
counts=("${@:-1 2}")
bin=target/release/flapsweep
dir=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$dir"' EXIT
db=${FLAPSWEEP_BENCH_DATABASE:-sqlite://$dir/bench.db}
port=18190
case $kind in
  cheap) overrides='{"elements": 4, "aero_stations": 10, "steps_per_cycle": 300, "min_cycles": 2, "max_cycles": 2}' ;;
  seed) overrides='{}' ;;
  *) echo "kind: cheap or seed" >&2; exit 2 ;;
esac
"$bin" serve --bind 127.0.0.1:$port --database "$db" --workers 0 >/dev/null 2>"$dir/api.log" &
for _ in $(seq 1 100); do curl -sf http://127.0.0.1:$port/healthz >/dev/null && break; sleep 0.1; done
run=0
for w in ${counts[*]}; do
  run=$((run + 1))
  # Fresh designs each run: the frequencies shift by a millihertz per run.
  body=$(python3 -c "import json,sys; n,r,o=int(sys.argv[1]),int(sys.argv[2]),json.loads(sys.argv[3]); print(json.dumps({'name': f'bench {r}', 'overrides': o, 'vary': {'frequency_hz': [round(9.0 + 5.0*i/n + 1e-3*r, 6) for i in range(n)]}}))" "$points" "$run" "$overrides")
  id=$(curl -sf -X POST http://127.0.0.1:$port/api/sweeps -H 'content-type: application/json' -d "$body" | python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
  start=$(date +%s.%N)
  pids=()
  for _ in $(seq 1 "$w"); do
    "$bin" worker --database "$db" --concurrency 1 --poll-s 0.1 2>>"$dir/workers.log" &
    pids+=($!)
  done
  until curl -sf http://127.0.0.1:$port/api/sweeps/$id | grep -q '"status":"completed"'; do sleep 0.05; done
  end=$(date +%s.%N)
  kill -TERM "${pids[@]}"
  wait "${pids[@]}" 2>/dev/null || true
  python3 -c "import sys; n,w,t=int(sys.argv[1]),int(sys.argv[2]),float(sys.argv[3]); print(f'{sys.argv[4]}: {w} worker(s), {n} points in {t:.2f} s: {n/t:.2f} points/s')" "$points" "$w" "$(echo "$end - $start" | bc -l)" "$kind"
done
