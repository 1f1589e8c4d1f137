#!/usr/bin/env bash
# Issue 14's performance and identity checks for loads and prescribed motion, on the
# 224 × 224 hanging sheet (`generate sheet --nx 224 --ny 224 --shear`; 3 implicit Euler
# steps of its dt = 0.01 s, and 60 symplectic Euler steps of dt = 1e-4 s; no plots, no
# energy figures):
#   bash bench/loads.sh [BASELINE_BINARY] [ROUNDS]
# * without `[[load]]`/`[[motion]]`: this build against BASELINE_BINARY (a build from
#   before loads existed), which must write byte-identical trajectory/velocity/energy
#   files, on the sheet and on examples/homework-b;
# * with them (the bottom row pulled down at 1 cm/s, a ramped load on a middle row):
#   the cost against the same build without them.
# * per step: the same three cases with only the first and last frames written, the
#   difference of two run lengths (set-up and frame writing cancel), and for implicit
#   Euler the cost per Newton iteration.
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
methods = {
    "implicit-euler": [],
    "symplectic-euler": ["--dt", "1e-4", "--t-end", "0.006"],
}
cases = []
if base:
    cases.append(("baseline build, no loads", base, f"{work}/sheet/scenario.toml"))
cases.append(("this build, no loads", new, f"{work}/sheet/scenario.toml"))
cases.append(("this build, loads + motion", new, f"{work}/loaded/scenario.toml"))
times = {}
for _ in range(rounds):
    for method, flags in methods.items():
        for name, binary, scenario in cases:
            child = subprocess.Popen([binary, "run", scenario, "--method", method, "--no-plots",
                                      "--no-energy", "--quiet", "--out", f"{work}/out",
                                      "--force"] + flags,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            _, status, usage = os.wait4(child.pid, 0)
            err = child.stderr.read().decode()
            child.stderr.close()
            if os.waitstatus_to_exitcode(status) != 0:
                sys.exit(f"{name} {method} failed:\n{err}")
            times.setdefault((method, name), []).append(usage.ru_utime + usage.ru_stime)
load = os.getloadavg()
print(f"{rounds} interleaved rounds; load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
for method in methods:
    medians = {name: statistics.median(times[(method, name)]) for name, _, _ in cases}
    for name, m in medians.items():
        runs = ", ".join(f"{t:.2f}" for t in times[(method, name)])
        print(f"{method:17} {m:8.3f} s CPU (median)  {name}   runs: {runs}")
    plain = medians["this build, no loads"]
    if base:
        print(f"{method:17} no loads, this build / baseline: "
              f"{plain / medians['baseline build, no loads']:.3f}")
    print(f"{method:17} loads + motion / no loads: "
          f"{medians['this build, loads + motion'] / plain:.3f}")
PY
# Per step: the difference of two run lengths with only the first and last frames written
# (`--every 100000`), so that neither the set-up nor the frame writing counts; and the
# Newton iterations (implicit Euler: the loaded sheet is another problem, which may take
# more of them; the cost per iteration is what loads add).
python3 - "$new" "$base" "$work" "$rounds" <<'PY'
import json, os, statistics, subprocess, sys
new, base, work, rounds = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
methods = {  # method: (dt, short end, long end)
    "implicit-euler": ("0.01", "0.02", "0.1"),
    "symplectic-euler": ("1e-4", "0.006", "0.046"),
}
cases = [("baseline, no loads", base, "sheet")] if base else []
cases += [("this build, no loads", new, "sheet"), ("this build, loads + motion", new, "loaded")]
times, iterations = {}, {}
for _ in range(rounds):
    for method, (dt, short, long_) in methods.items():
        for end in (short, long_):
            for name, binary, folder in cases:
                out = f"{work}/step-out"
                child = subprocess.Popen([binary, "run", f"{work}/{folder}/scenario.toml",
                                          "--method", method, "--dt", dt, "--t-end", end,
                                          "--every", "100000", "--no-plots", "--no-energy",
                                          "--quiet", "--out", out, "--force"],
                                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                _, status, usage = os.wait4(child.pid, 0)
                if os.waitstatus_to_exitcode(status) != 0:
                    sys.exit(f"{name} {method} to {end} s failed")
                times.setdefault((method, name, end), []).append(usage.ru_utime + usage.ru_stime)
                summary = json.load(open(f"{out}/summary.json"))
                iterations[(method, name, end)] = summary["newton_iterations"]["total"]
load = os.getloadavg()
print(f"per step, {rounds} interleaved rounds; load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}")
for method, (dt, short, long_) in methods.items():
    steps = round((float(long_) - float(short)) / float(dt))
    per = {}
    for name, _, _ in cases:
        a = statistics.median(times[(method, name, short)])
        b = statistics.median(times[(method, name, long_)])
        per[name] = (b - a) / steps
        its = iterations[(method, name, long_)] - iterations[(method, name, short)]
        per_iteration = f", {(b - a) / its * 1e3:.2f} ms per Newton iteration ({its})" if its else ""
        print(f"{method:17} {name:27} {per[name] * 1e3:8.3f} ms per step{per_iteration}")
    plain = per["this build, no loads"]
    if base:
        print(f"{method:17} no loads, this build / baseline: {plain / per['baseline, no loads']:.3f}")
    print(f"{method:17} loads + motion / no loads: {per['this build, loads + motion'] / plain:.3f}")
PY
