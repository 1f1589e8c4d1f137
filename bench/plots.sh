#!/usr/bin/env bash
# Plots and animation of a 10⁵-DOF network over 200 frames.
#
#   bash bench/plots.sh [NX]      (default 224: a 224 × 224 sheet, 50,176 nodes, 100,352 DOFs)
#
# Generates a sheet (shear springs, top row fixed), runs it with symplectic Euler for 200
# kept frames (no plots), then times `springnet plot` (5 shape snapshots, y_free_nodes,
# energy; PNG and SVG) and `springnet animate` (200 GIF frames: 20 frames/s × 10 s) with
# hyperfine (median of 5), or /usr/bin/time when hyperfine is missing.
set -euo pipefail
nx=${1:-224}
root=$(cd "$(dirname "$0")/.." && pwd)
work=${TMPDIR:-/tmp}/springnet-plot-bench
bin="$root/target/release/springnet"
rm -rf "$work"
mkdir -p "$work"
cargo build --release --locked --manifest-path "$root/Cargo.toml" >/dev/null
"$bin" generate sheet --nx "$nx" --ny "$nx" --shear --fix top --stiffness 1000 \
  --dt 1e-4 --t-end 0.2 --out "$work/sheet" >/dev/null
"$bin" run "$work/sheet/scenario.toml" --method symplectic-euler --every 10 --no-plots \
  --no-energy --quiet --out "$work/out" >/dev/null
frames=$(($(wc -l < "$work/out/trajectory.csv") - 1))
echo "network: $nx × $nx sheet, $(head -c 300 "$work/out/summary.json" | tr -d '\n' | grep -o '"nodes": [0-9]*' | head -1), $frames frames, trajectory.csv $(du -h "$work/out/trajectory.csv" | cut -f1)"
if command -v hyperfine >/dev/null; then
  hyperfine -N --warmup 1 --runs 5 --export-json "$work/times.json" \
    "$bin plot $work/out" \
    "$bin animate $work/out --fps 20 --seconds 10" >/dev/null
  python3 - "$work/times.json" <<'PY'
import json, sys
for r in json.load(open(sys.argv[1]))["results"]:
    name = r["command"].split()[1]
    print("%8s: median %.2f s (min %.2f, max %.2f, %d runs)"
          % (name, r["median"], r["min"], r["max"], len(r["times"])))
PY
else
  for command in "plot $work/out" "animate $work/out --fps 20 --seconds 10"; do
    /usr/bin/time -f "springnet $command: %e s, %M KiB" "$bin" $command >/dev/null
  done
fi
"$bin" plot "$work/out" | sed 's/^/  /'
ls -la "$work/out/plots" "$work/out/animation.gif" | awk '{print "  " $5 "\t" $9}'
