#!/usr/bin/env bash
# The cost of a warm start against a cold one on the 31-point frequency sweep 9–15 Hz (0.2 Hz
# steps) of the seed: every point is run cold, and warm from the point before (as a warm-start
# sweep chains them), the two interleaved so that the machine's drift falls on both alike. Prints
# the summed wall time and iterations of the 30 warm-started points against the same points cold,
# then the instructions of one pair (14 Hz cold, and warm from 13.8 Hz) counted by callgrind, which
# timing noise does not move. docs/performance.md quotes the figures. Needs valgrind.
# Usage: bash benches/warm_start.sh [path/to/flapsweep]   (default: target/release/flapsweep)
source "$(dirname "$0")/common.sh"
seed=configs/vehicles/seed.toml
run() { # frequency, extra args...; prints wall_s newton chord cycles
  local f=$1
  shift
  "$bin" simulate "$seed" --set "frequency_hz=$f" --json --quiet "$@" |
    python3 -c 'import json, sys; d = json.load(sys.stdin); g = d["diagnostics"]
print(d["wall_time_s"], g["newton_iterations"], g["chord_iterations"], g["cycles"], g["warm_started"])'
}
cold_s=0 warm_s=0 cold_it=0 warm_it=0
previous=""
for i in $(seq 0 30); do
  f=$(awk -v i="$i" 'BEGIN { printf "%.1f", 9.0 + 0.2 * i }')
  read -r cs cn cc ccy _ < <(run "$f")
  if [ -z "$previous" ]; then
    "$bin" simulate "$seed" --set "frequency_hz=$f" --quiet --save-state "$work/state" > /dev/null
  else
    read -r ws wn wc wcy started < <(run "$f" --warm-start "$work/state" --save-state "$work/next")
    mv "$work/next" "$work/state"
    [ "$started" = True ] || { echo "$f Hz did not start warm" >&2; exit 1; }
    cold_s=$(awk -v a="$cold_s" -v b="$cs" 'BEGIN { print a + b }')
    warm_s=$(awk -v a="$warm_s" -v b="$ws" 'BEGIN { print a + b }')
    cold_it=$((cold_it + cn + cc)) warm_it=$((warm_it + wn + wc))
    printf '%5s Hz: cold %.2f s %d cycles, warm %.2f s %d cycles\n' "$f" "$cs" "$ccy" "$ws" "$wcy"
  fi
  previous=$f
done
awk -v c="$cold_s" -v w="$warm_s" -v ci="$cold_it" -v wi="$warm_it" 'BEGIN {
  printf "30 warm-started points: wall %.1f s against %.1f s cold (%.3f); Newton + chord iterations %d against %d (%.3f)\n", w, c, w / c, wi, ci, wi / ci }'
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" simulate "$seed" --quiet "$@" 2>&1 | refs
}
"$bin" simulate "$seed" --set frequency_hz=13.8 --quiet --save-state "$work/13.8" > /dev/null
cold=$(count --set frequency_hz=14)
warm=$(count --set frequency_hz=14 --warm-start "$work/13.8")
awk -v c="$cold" -v w="$warm" 'BEGIN {
  printf "14 Hz instructions: warm from 13.8 Hz %.3g against %.3g cold (%.3f)\n", w, c, w / c }'
