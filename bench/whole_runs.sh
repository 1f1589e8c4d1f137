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
# Then, since hyperfine times one command's runs one after another (a noisy minute falls
# on one command), the sheet's two runs are timed again in pairs, the bare run and the
# run with plots in turn, PAIRS times (default 40) for each binary: the ratio of their
# medians and the median of the pairs' ratios.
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
python3 - "$work" "${PAIRS:-40}" $sheet "${binaries[@]}" <<'PY'
import os, statistics, subprocess, sys
work, pairs, scenario, _, t_end, binaries = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6:]
import json, shlex
def walls(*commands):
    # hyperfine's own timing of one run of each, in the order given (no Python process
    # start in the figures).
    out = f"{work}/pair.json"
    subprocess.run(["hyperfine", "-N", "--runs", "1", "--export-json", out]
                   + [shlex.join(c) for c in commands], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return [r["times"][0] for r in json.load(open(out))["results"]]
for binary in binaries:
    tag = os.path.basename(binary)
    base = [binary, "run", scenario, "--t-end", t_end, "--force"]
    plots = base + ["--out", f"{work}/ps-{tag}"]
    bare = base + ["--no-plots", "--no-energy", "--out", f"{work}/pb-{tag}"]
    walls(plots, bare)  # a folder to write over, as in the timed runs
    with_plots, without = [], []
    for k in range(pairs):
        if k % 2 == 0:
            p, q = walls(plots, bare)
        else:
            q, p = walls(bare, plots)
        with_plots.append(p)
        without.append(q)
    ratios = sorted(p / q for p, q in zip(with_plots, without))
    mp, mq = statistics.median(with_plots), statistics.median(without)
    print(f"{tag}: sheet in {pairs} pairs: with plots {1000 * mp:.1f} ms, bare {1000 * mq:.1f} ms "
          f"(medians): {mp / mq:.2f}x; pairs' ratios: median {statistics.median(ratios):.2f}x, "
          f"middle half {ratios[len(ratios) // 4]:.2f}-{ratios[3 * len(ratios) // 4]:.2f}x")
PY
