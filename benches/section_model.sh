#!/usr/bin/env bash
# What the finite-element sections cost a design point: the seed (configs/vehicles/seed.toml) to
# periodic steady state with `section_model = "thin"` and with `"fe"`, instructions counted by
# callgrind, with the fe run's section meshing and analysis (inclusive counts of `wing_mesh` and
# `section::analysis::analyse`) as a share of the thin run. Needs valgrind.
# Usage: bash benches/section_model.sh [path/to/flapsweep]   (default: target/release/flapsweep)
source "$(dirname "$0")/common.sh"
for model in thin fe; do
  valgrind --tool=callgrind --callgrind-out-file="$work/$model.out" "$bin" simulate \
    configs/vehicles/seed.toml --set section_model=$model --json --quiet \
    > "$work/$model.json" 2> "$work/$model.log"
  refs < "$work/$model.log" > "$work/$model.total"
done
# The largest inclusive line of each function is the one that counts it whole.
part() {
  callgrind_annotate --inclusive=yes "$work/fe.out" 2> /dev/null |
    awk -v pattern="$1" '$0 ~ pattern { v = $1; gsub(",", "", v); if (v + 0 > best + 0) best = v } END { print best + 0 }'
}
sections=$(( $(part "fe_section::wing_mesh") + $(part "section::analysis::analyse") ))
python3 - "$work" "$sections" <<'PY'
import json, sys
work, sections = sys.argv[1], int(sys.argv[2])
total = {m: int(open(f"{work}/{m}.total").read()) for m in ("thin", "fe")}
for m in ("thin", "fe"):
    g = json.load(open(f"{work}/{m}.json"))
    d, s = g["diagnostics"], g["summary"]
    print(f"{m:>4}: {total[m] / 1e9:.2f} G instructions, {d['newton_iterations']} Newton and "
          f"{d['chord_iterations']} chord iterations, {s['mean_thrust_gf']:.3f} gf")
print(f"fe / thin: {total['fe'] / total['thin']:.3f}")
print(f"the fe sections (12 elements' sections, meshed and analysed): {sections / 1e9:.3f} G, "
      f"{100 * sections / total['thin']:.1f} % of the thin point")
PY
