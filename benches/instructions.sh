#!/usr/bin/env bash
# Instructions per step of the flapping wing (configs/decks/flapping-wing.toml) with its 125-station
# lifting surface and without it, counted by callgrind, which the timing noise of shared machines
# does not move. Per step = (run to t = 0.04 s − run to t = 0.02 s) / 85 steps, so start-up drops
# out. docs/performance.md quotes the figures. Needs valgrind (apt-get install valgrind).
# Usage: bash benches/instructions.sh [path/to/flapsweep]   (default: target/release/flapsweep)
source "$(dirname "$0")/common.sh"
# The structure alone: the deck without its [[aero]] and [[aero_probe]] blocks.
awk '/^\[\[aero(_probe)?\]\]/ {skip = 1; next} /^\[/ {skip = 0} !skip' \
  configs/decks/flapping-wing.toml > "$work/structure.toml"
cp configs/decks/flapping-wing.toml "$work/surface.toml"
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" solve "$1" --quiet \
    --out "$work/out.json" 2>&1 | refs
}
declare -A per_step
for deck in structure surface; do
  for t in 0.02 0.04; do
    sed "s/^t_end = .*/t_end = $t/" "$work/$deck.toml" > "$work/$deck-$t.toml"
  done
  a=$(count "$work/$deck-0.02.toml")
  b=$(count "$work/$deck-0.04.toml")
  per_step[$deck]=$(( (b - a) / 85 ))
  echo "$deck: ${per_step[$deck]} instructions per step"
done
awk -v s="${per_step[surface]}" -v t="${per_step[structure]}" \
  'BEGIN { printf "ratio with/without the surface: %.2f\n", s / t }'
