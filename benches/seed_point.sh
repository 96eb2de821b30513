#!/usr/bin/env bash
# The instructions of one cold seed design point (configs/vehicles/seed.toml to periodic steady
# state), counted by callgrind, which the timing noise of shared machines does not move, with the
# iteration counts of the run and the share of the parts the cost model in docs/performance.md
# ("Where the floor is") rests on: the lifting surfaces, the beam elements, the rest of the
# assembly, the sparse LU factorisation and its solves. Needs valgrind (apt-get install valgrind).
# Usage: bash benches/seed_point.sh [path/to/flapsweep]   (default: target/release/flapsweep)
source "$(dirname "$0")/common.sh"
valgrind --tool=callgrind --callgrind-out-file="$work/out" "$bin" simulate \
  configs/vehicles/seed.toml --json --quiet > "$work/result.json" 2> "$work/log"
total=$(refs < "$work/log")
python3 - "$work/result.json" "$total" <<'PY'
import json, sys
g = json.load(open(sys.argv[1]))["diagnostics"]
total = int(sys.argv[2])
steps = g["steps"]
print(f"seed design point: {total / 1e9:.2f} G instructions, {total / steps / 1e6:.2f} M per step")
print(f"  {steps} steps, {g['newton_iterations']} full Newton and {g['chord_iterations']} chord iterations"
      f" ({(g['newton_iterations'] + g['chord_iterations']) / steps:.2f} evaluations per step)")
PY
# Inclusive counts of the parts, by function: callgrind lists a function once per source file its
# inlined code came from, so each part takes its largest line, the one that counts it whole.
callgrind_annotate --inclusive=yes "$work/out" 2> /dev/null | awk -v total="$total" '
  function part(name, pattern) { if ($0 ~ pattern) { v = $1; gsub(",", "", v); if (v + 0 > best[name] + 0) best[name] = v } }
  { part("assembly (residuals and matrices)", "System::assemble");
    part("  lifting surfaces (both wings)", "LiftingSurface as .*LoadProvider>::evaluate");
    part("  beam elements", "solver::beam::evaluate");
    part("inflow-state recovery", "LoadProvider>::correct");
    part("sparse LU factorisation", "SparseLu::factor");
    part("sparse LU solves", "SparseLu::solve") }
  END { n = split("assembly (residuals and matrices)|  lifting surfaces (both wings)|  beam elements|inflow-state recovery|sparse LU factorisation|sparse LU solves", names, "|")
    for (i = 1; i <= n; i++) printf "  %-36s %6.2f G  %5.1f %%\n", names[i], best[names[i]] / 1e9, 100 * best[names[i]] / total }'
