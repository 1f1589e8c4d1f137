#!/usr/bin/env bash
# Whole `springnet run` processes with their default outputs (CSV, energy, plots), timed
# by hyperfine (`apt-get install hyperfine`): issue 12's targets.
#   bash bench/whole_runs.sh [BASELINE_BINARY]
#   bash bench/whole_runs.sh --callgrind [BASELINE_BINARY]
# With a baseline binary (an older build) each command is timed for both, interleaved in
# one hyperfine call. Prints the median wall time and the mean user and system CPU time.
# With --callgrind (`apt-get install valgrind`), the 40 × 40 sheet's runs are counted in
# instructions per thread instead, which a loaded machine does not change: the main
# thread (reading, set-up, steps, writing), and the threads beside it (the reference
# equilibrium, the drawing; valgrind gives a thread that ended its number to the next
# one). Each run writes over the folder of an earlier one, as the timed runs do.
set -euo pipefail
callgrind=false
if [ "${1:-}" = "--callgrind" ]; then callgrind=true; shift; fi
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --locked --quiet
new="$root/target/release/springnet"
binaries=("$new")
if [ $# -ge 1 ]; then binaries=("$1" "$new"); fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$new" generate sheet --nx 40 --ny 40 --out "$work/sheet40" >/dev/null
sheet="$work/sheet40/scenario.toml --t-end 0.03"
if $callgrind; then
    for bin in "${binaries[@]}"; do
        for flags in "" "--no-plots --no-energy"; do
            out="$work/cg-$(basename "$bin")-${flags// /}"
            for _ in 1 2; do # the second run writes over the first's folder
                rm -f "$work"/cg.out*
                valgrind --tool=callgrind --separate-threads=yes \
                    --callgrind-out-file="$work/cg.out" \
                    "$bin" run $sheet --out "$out" --force --quiet $flags >/dev/null 2>&1
            done
            counts=$(grep -h '^totals:' "$work"/cg.out* | awk '{printf "%.1f ", $2 / 1e6}')
            total=$(grep -h '^totals:' "$work"/cg.out* | awk '{s += $2} END {printf "%.1f", s / 1e6}')
            echo "$total M instructions (threads in order of creation: $counts)   $bin run sheet40 $flags"
        done
    done
    exit 0
fi
b="$root/examples/homework-b/scenario.toml"
commands=()
for bin in "${binaries[@]}"; do
    tag=$(basename "$bin")
    commands+=("$bin run $b --dt 1e-3 --out $work/b-$tag --force")
    commands+=("$bin run $sheet --out $work/s-$tag --force")
    commands+=("$bin run $sheet --no-plots --no-energy --out $work/sn-$tag --force")
done
hyperfine -N --warmup 2 --runs "${RUNS:-15}" --export-json "$work/runs.json" "${commands[@]}" >/dev/null
python3 - "$work/runs.json" <<'PY'
import json, sys
for r in json.load(open(sys.argv[1]))["results"]:
    print(f"{1000 * r['median']:9.1f} ms wall   {1000 * r['user']:7.1f} ms user  {1000 * r['system']:6.1f} ms sys   {r['command']}")
PY
