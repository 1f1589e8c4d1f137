#!/usr/bin/env bash
# Whole `springnet run` processes with their default outputs (CSV, energy, plots), timed
# by hyperfine (`apt-get install hyperfine`): issue 12's targets.
#   bash bench/whole_runs.sh [BASELINE_BINARY]
# With a baseline binary (an older build) each command is timed for both, interleaved in
# one hyperfine call. Prints the median wall time and the mean user and system CPU time.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --locked --quiet
new="$root/target/release/springnet"
binaries=("$new")
if [ $# -ge 1 ]; then binaries=("$1" "$new"); fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$new" generate sheet --nx 40 --ny 40 --out "$work/sheet40" >/dev/null
b="$root/examples/homework-b/scenario.toml"
commands=()
for bin in "${binaries[@]}"; do
    tag=$(basename "$bin")
    commands+=("$bin run $b --dt 1e-3 --out $work/b-$tag --force")
    commands+=("$bin run $work/sheet40/scenario.toml --t-end 0.03 --out $work/s-$tag --force")
    commands+=("$bin run $work/sheet40/scenario.toml --t-end 0.03 --no-plots --no-energy --out $work/sn-$tag --force")
done
hyperfine -N --warmup 2 --runs "${RUNS:-15}" --export-json "$work/runs.json" "${commands[@]}" >/dev/null
python3 - "$work/runs.json" <<'PY'
import json, sys
for r in json.load(open(sys.argv[1]))["results"]:
    print(f"{1000 * r['median']:9.1f} ms wall   {1000 * r['user']:7.1f} ms user  {1000 * r['system']:6.1f} ms sys   {r['command']}")
PY
