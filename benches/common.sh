# Shared set-up of the benchmark scripts, sourced by them: the repository root as the working
# directory, `bin` the flapsweep binary (the script's first argument, or target/release/flapsweep,
# built if missing), `work` a temporary directory removed on exit, and `refs`, a filter that
# prints the instruction count from valgrind's summary on its input.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=${1:-target/release/flapsweep}
[ -x "$bin" ] || cargo build --release --quiet
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
refs() { awk '/refs:/ {gsub(",", "", $4); print $4}'; }
