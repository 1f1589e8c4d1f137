#!/usr/bin/env bash
# Contact's cost, in CPU seconds (perf stat's task-clock, so that a loaded machine's
# waiting does not count) and Newton iterations, medians of interleaved rounds:
#  * the drop of a 100 × 100 sheet (10⁴ nodes, 1 g each, thrown at (0.5, −1) m/s from
#    2 cm, implicit Euler, Δt = 5 ms, 60 steps: it lands) with and without the floor;
#  * "obstacles absent cost nothing": with a BASELINE binary (say, main's), the sheet
#    without the floor and examples/homework-b, each run by both binaries.
# Usage: bench/contact_drop.sh [springnet binary] [rounds] [baseline binary]
set -euo pipefail
bin=${1:-target/release/springnet}
rounds=${2:-3}
baseline=${3:-}
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$(mktemp -d /tmp/contact-drop-bench.XXXXXX)
python3 - "$dir" <<'PY'
import sys
d = sys.argv[1]; n, h, lift = 100, 0.01, 0.02
nodes, springs = [], []
for j in range(n):
    for i in range(n):
        nodes.append(f"{i*h:.6g} {lift + j*h:.6g}")
        k = j*n + i
        if i+1 < n: springs.append(f"{k} {k+1} 500")
        if j+1 < n: springs.append(f"{k} {k+n} 500")
        if i+1 < n and j+1 < n:
            springs.append(f"{k} {k+n+1} 250"); springs.append(f"{k+1} {k+n} 250")
open(f"{d}/nodes.txt", "w").write("\n".join(nodes) + "\n")
open(f"{d}/springs.txt", "w").write("\n".join(springs) + "\n")
base = '''nodes = "nodes.txt"
springs = "springs.txt"
mass = 0.001
velocity = [0.5, -1.0]
[time]
dt = 0.005
end = 0.3
[integrator]
method = "implicit-euler"
[output]
plots = false
every = 60
'''
open(f"{d}/free.toml", "w").write(base)
open(f"{d}/floor.toml", "w").write(base + '''
[[obstacle]]
kind = "plane"
point = [0.0, 0.0]
normal = [0.0, 1.0]
friction = 0.3
''')
PY
mkdir "$dir/homework-b"
cp "$root"/examples/homework-b/*.txt "$dir/homework-b/"
sed 's/^snapshots.*//' "$root/examples/homework-b/scenario.toml" > "$dir/homework-b/scenario.toml"

# One run: prints "label cpu_seconds steps newton_iterations_total newton_max status", the
# CPU time from `perf stat` (task-clock, all threads).
one() {
  local label=$1 binary=$2 scenario=$3 out=$4
  perf stat -x, -e task-clock -o "$out.perf" "$binary" run "$scenario" --out "$out" --force \
    --no-plots > /dev/null 2>&1
  python3 - "$out/summary.json" "$out.perf" "$label" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
ms = next(float(l.split(",")[0]) for l in open(sys.argv[2]) if "task-clock" in l)
n = s["newton_iterations"]
print(sys.argv[3], ms / 1e3, s["steps"], n["total"], n["max"], s["status"])
PY
}

for r in $(seq "$rounds"); do
  one free "$bin" "$dir/free.toml" "$dir/out-free-$r"
  one floor "$bin" "$dir/floor.toml" "$dir/out-floor-$r"
  if [ -n "$baseline" ]; then
    one free-baseline "$baseline" "$dir/free.toml" "$dir/out-free-base-$r"
    one homework-b "$bin" "$dir/homework-b/scenario.toml" "$dir/out-hb-$r"
    one homework-b-baseline "$baseline" "$dir/homework-b/scenario.toml" "$dir/out-hb-base-$r"
  fi
done | tee "$dir/results.txt"
echo "medians over $rounds rounds (CPU s per run, ms per step, Newton iterations per step):"
python3 - "$dir/results.txt" <<'PY'
import sys, statistics
rows = {}
for line in open(sys.argv[1]):
    label, cpu, steps, total, most, status = line.split()
    rows.setdefault(label, []).append((float(cpu), int(steps), int(total), int(most), status))
median = {}
for label, runs in rows.items():
    cpu = statistics.median(r[0] for r in runs)
    steps = runs[0][1]
    median[label] = cpu
    print(f"{label:20s} {cpu:8.3f} s  {cpu / steps * 1e3:9.3f} ms/step  "
          f"{runs[0][2] / steps:6.2f} it/step (max {runs[0][3]})  {runs[0][4]}")
for label in ("free", "homework-b"):
    if label + "-baseline" in median:
        print(f"{label}: this binary / baseline = {median[label] / median[label + '-baseline']:.3f}")
if "free" in median and "floor" in median:
    f, g = rows["free"][0], rows["floor"][0]
    print(f"per Newton iteration: floor / free = "
          f"{(median['floor'] / g[2]) / (median['free'] / f[2]):.2f}")
PY
uptime
if [ -n "$baseline" ] && command -v valgrind > /dev/null; then
  echo "instructions (valgrind --tool=callgrind, Ir), no obstacle, no plots:"
  for scenario in "$dir/homework-b/scenario.toml" "$dir/free.toml"; do
    for b in "$bin" "$baseline"; do
      valgrind --tool=callgrind --callgrind-out-file="$dir/callgrind.out" "$b" run \
        "$scenario" --out "$dir/out-callgrind" --force --no-plots 2>&1 >/dev/null \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p' | sed "s|^|$scenario $b |"
    done
  done
fi
uptime
