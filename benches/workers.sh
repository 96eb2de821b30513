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
if [[ $kind == seed ]]; then
  # The machine's own ceiling: two bare solves at once against one alone, no store at all.
  t() { local s; s=$(date +%s.%N); "$@"; echo "$(date +%s.%N) - $s" | bc -l; }
  alone=$(t "$bin" simulate configs/vehicles/seed.toml 2>/dev/null | tail -1)
  pair=$(t bash -c "'$bin' simulate configs/vehicles/seed.toml >/dev/null 2>&1 & '$bin' simulate configs/vehicles/seed.toml >/dev/null 2>&1; wait" | tail -1)
  python3 -c "import sys; a,p=float(sys.argv[1]),float(sys.argv[2]); print(f'ceiling: one bare seed solve {a:.2f} s, two at once {p:.2f} s: {2*a/p:.2f} times the rate')" "$alone" "$pair"
fi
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
  # Polled slowly so that the polling takes no share of the cores; on SQLite the end is read
  # from the store (the last point's finish), on PostgreSQL it is the poll that saw it.
  until curl -sf http://127.0.0.1:$port/api/sweeps/$id | grep -q '"status":"completed"'; do sleep 0.5; done
  end=$(date +%s.%N)
  if [[ $db == sqlite://* ]]; then
    end=$(python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute('SELECT MAX(finished_at) FROM points WHERE sweep_id = ?', (int(sys.argv[2]),)).fetchone()[0])" "${db#sqlite://}" "$id")
  fi
  kill -TERM "${pids[@]}"
  wait "${pids[@]}" 2>/dev/null || true
  # The mean solve time shows whether the processes slowed each other (shared caches and memory)
  # or waited on the store: busy is the share of the workers' time spent solving.
  curl -sf "http://127.0.0.1:$port/api/sweeps/$id/results?limit=100000" > "$dir/results.json"
  python3 -c "
import json, sys
n, w, t, kind = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
solve = [r['outputs']['solve_s'] for r in json.load(open(sys.argv[5]))['rows']]
mean = sum(solve) / len(solve)
print(f'{kind}: {w} worker(s), {n} points in {t:.2f} s: {n/t:.2f} points/s; '
      f'mean solve {mean:.3f} s, busy {sum(solve) / (w * t):.0%}')
" "$points" "$w" "$(echo "$end - $start" | bc -l)" "$kind" "$dir/results.json"
done
