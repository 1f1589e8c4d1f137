#!/usr/bin/env bash
# Issue 14's performance and identity checks for loads and prescribed motion, on the
# 224 × 224 hanging sheet (`generate sheet --nx 224 --ny 224 --shear`, 3 implicit Euler
# steps, no plots, no energy figures):
#   bash bench/loads.sh [BASELINE_BINARY] [ROUNDS]
# * without `[[load]]`/`[[motion]]`: this build against BASELINE_BINARY (a build from
#   before loads existed), which must write byte-identical trajectory/velocity/energy
#   files, on the sheet and on examples/homework-b;
# * with them (the bottom row pulled down at 1 cm/s, a ramped load on a middle row):
#   the cost against the same build without them.
# Rounds are interleaved; each run's CPU time (user + system, of the child) is measured,
# and the medians and ratios printed. The machine is shared: read `uptime` alongside.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --quiet
new="$root/target/release/springnet"
base="${1:-}"
rounds="${2:-5}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$new" generate sheet --nx 224 --ny 224 --shear --t-end 0.03 --out "$work/sheet" >/dev/null
cp -r "$work/sheet" "$work/loaded"
python3 - "$work/loaded/scenario.toml" <<'PY'
import sys
path = sys.argv[1]
nx = ny = 224
bottom = ", ".join(str(nx * (ny - 1) + i) for i in range(nx))
middle = ", ".join(str(nx * (ny // 2) + i) for i in range(0, nx, 4))
with open(path, "a") as f:
    f.write(f"\n[[motion]]\nnodes = [{bottom}]\nvelocity = [0.0, -0.01]\n"
            f"[[load]]\nnodes = [{middle}]\nforce = [0.5, 0.0]\nramp = 0.02\n")
PY
if [ -n "$base" ]; then
    echo "identity without loads (this build vs $base):"
    for case in "$work/sheet/scenario.toml" "$root/examples/homework-b/scenario.toml"; do
        "$base" run "$case" --no-plots --out "$work/id-base" --force >/dev/null 2>&1
        "$new" run "$case" --no-plots --out "$work/id-new" --force >/dev/null 2>&1
        for f in trajectory.csv velocity.csv energy.csv; do
            if cmp -s "$work/id-base/$f" "$work/id-new/$f"; then echo "  same   $f  ($case)"; else echo "  DIFFER $f  ($case)"; fi
        done
    done
fi
uptime
python3 - "$new" "$base" "$work" "$rounds" <<'PY'
import os, resource, statistics, subprocess, sys
new, base, work, rounds = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
cases = []
if base:
    cases.append(("baseline build, no loads", base, f"{work}/sheet/scenario.toml"))
cases.append(("this build, no loads", new, f"{work}/sheet/scenario.toml"))
cases.append(("this build, loads + motion", new, f"{work}/loaded/scenario.toml"))
times = {name: [] for name, _, _ in cases}
for _ in range(rounds):
    for name, binary, scenario in cases:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([binary, "run", scenario, "--no-plots", "--no-energy", "--out",
                        f"{work}/out", "--force"], check=True, capture_output=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        times[name].append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
medians = {name: statistics.median(t) for name, t in times.items()}
for name, m in medians.items():
    print(f"{m:8.3f} s CPU (median of {rounds})  {name}   runs: {', '.join(f'{t:.2f}' for t in times[name])}")
plain = medians["this build, no loads"]
if base:
    print(f"no loads, this build / baseline: {plain / medians['baseline build, no loads']:.3f}")
print(f"loads + motion / no loads: {medians['this build, loads + motion'] / plain:.3f}")
PY
