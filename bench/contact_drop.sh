#!/usr/bin/env bash
# The drop on a 100 × 100 sheet, with and without the floor: Newton iterations per step
# and wall time per step (medians of interleaved rounds), from each run's summary.json.
# Usage: bench/contact_drop.sh [springnet binary] [rounds]
set -euo pipefail
bin=${1:-target/release/springnet}
rounds=${2:-3}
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
for r in $(seq "$rounds"); do
  for case in free floor; do
    "$bin" run "$dir/$case.toml" --out "$dir/out-$case-$r" --force > /dev/null 2>&1
    python3 - "$dir/out-$case-$r/summary.json" "$case" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
steps = s.get("steps_taken") or s.get("steps_planned")
n = s["newton_iterations"]
print(f"{sys.argv[2]} {s['wall_seconds']/steps*1e3:.3f} ms/step {n['total']/steps:.2f} it/step (max {n['max']}) {steps} steps {s['status']}")
PY
  done
done | tee "$dir/results.txt"
echo "medians:"
for case in free floor; do
  grep "^$case " "$dir/results.txt" | awk '{print $2, $4}' | sort -n | awk -v c="$case" '{a[NR]=$1; b[NR]=$2} END {m=int((NR+1)/2); print c, a[m], "ms/step", b[m], "it/step (median of", NR, "rounds)"}'
done
uptime
