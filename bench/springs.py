#!/usr/bin/env python3
"""What rest lengths, actuators and breaking springs cost on the 224 × 224 sheet (issue 14).

    python3 bench/springs.py [--base OLD_BINARY] [--rounds 7] [--nx 224] [--steps 10]

Generates the sheet (`springnet generate sheet --nx 224 --ny 224 --shear`: 50,176 nodes,
199,362 springs, the top row fixed) and runs `springnet run --no-plots` on it in
interleaved rounds, each case once per round, for implicit Euler (`--steps` steps of the
sheet's dt) and symplectic Euler (`--steps` × 20 steps of dt = 1e-4 s). Cases:

* `base`: OLD_BINARY on the sheet (the build before this work), when given;
* `absent`: this build on the same sheet (no 4th column, no actuator, no break_strain);
* `rest`: the springs file with a 4th column equal to the initial lengths;
* `break`: `break_strain = 10` (checked every step, never reached);
* `actuated`: 10 % of the springs actuated (amplitude 1e-3, 1 Hz).

Reports the median CPU time (user + system of the child, from `wait4`, less sensitive to
other processes than wall time on a shared machine) and the median wall time per case, and
each case's ratio to `absent` (and `absent`'s to `base`). `absent` and `base` must write
the same bytes: the script compares their trajectory, velocity and energy files.
"""

import argparse
import filecmp
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(binary, args):
    """Runs BINARY ARGS; returns (cpu seconds, wall seconds)."""
    start = time.perf_counter()
    child = subprocess.Popen([binary] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    stderr = child.stderr.read().decode()
    child.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"{binary} {' '.join(args)} failed:\n{stderr}")
    return usage.ru_utime + usage.ru_stime, wall


def variant(sheet, work, name, extra_toml="", rest_column=False):
    """A copy of the sheet's scenario with EXTRA_TOML at the top level (and, with
    REST_COLUMN, its springs file with a 4th column of initial lengths)."""
    folder = os.path.join(work, name)
    os.makedirs(folder, exist_ok=True)
    for f in ("nodes.txt", "springs.txt"):
        shutil.copy(os.path.join(sheet, f), folder)
    if rest_column:
        nodes = [tuple(map(float, l.split())) for l in open(os.path.join(sheet, "nodes.txt"))
                 if l.strip() and not l.startswith("#")]
        rows = []
        for line in open(os.path.join(sheet, "springs.txt")):
            if not line.strip() or line.startswith("#"):
                continue
            i, j, k = line.split()[:3]
            a, b = nodes[int(i)], nodes[int(j)]
            length = sum((p - q) ** 2 for p, q in zip(a, b)) ** 0.5
            rows.append(f"{i} {j} {k} {length!r}\n")
        open(os.path.join(folder, "springs.txt"), "w").write("".join(rows))
    text = open(os.path.join(sheet, "scenario.toml")).read()
    head, sep, tail = text.partition("\n[time]")
    open(os.path.join(folder, "scenario.toml"), "w").write(head + "\n" + extra_toml + sep + tail)
    return os.path.join(folder, "scenario.toml")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--base", help="the springnet binary to compare with")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--nx", type=int, default=224)
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args()
    binary = os.path.join(ROOT, "target", "release", "springnet")
    work = tempfile.mkdtemp(prefix="springnet-springs-bench-")
    sheet = os.path.join(work, "sheet")
    subprocess.run([binary, "generate", "sheet", "--nx", str(args.nx), "--ny", str(args.nx),
                    "--shear", "--out", sheet], check=True, stdout=subprocess.DEVNULL)
    springs = sum(1 for l in open(os.path.join(sheet, "springs.txt")) if l.strip())
    chosen = ", ".join(str(s) for s in range(0, springs, 10))
    scenarios = {
        "absent": os.path.join(sheet, "scenario.toml"),
        "rest": variant(sheet, work, "rest", rest_column=True),
        "break": variant(sheet, work, "break", "break_strain = 10.0\n"),
        "actuated": variant(sheet, work, "actuated", f"\n[[actuator]]\nsprings = [{chosen}]\n"
                            "amplitude = 1e-3\nfrequency = 1.0\n"),
    }
    # [[actuator]] is a table: it must come after the top-level keys, before [time].
    methods = {
        "implicit-euler": ["--t-end", str(args.steps * 0.01)],
        "symplectic-euler": ["--dt", "1e-4", "--t-end", str(args.steps * 20 * 1e-4)],
    }
    cases = [("base", args.base, "absent")] if args.base else []
    cases += [(name, binary, name) for name in scenarios]
    times = {}
    for round_ in range(args.rounds):
        for method, flags in methods.items():
            for name, exe, scenario in cases:
                out = os.path.join(work, f"out-{method}-{name}")
                cpu, wall = run(exe, ["run", scenarios[scenario], "--method", method, "--no-plots",
                                      "--quiet", "--force", "--out", out] + flags)
                times.setdefault((method, name), []).append((cpu, wall))
    load = os.getloadavg()
    print(f"{args.nx} × {args.nx} sheet, {springs} springs; {args.rounds} interleaved rounds; "
          f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores, shared)")
    for method in methods:
        absent = statistics.median(c for c, _ in times[(method, "absent")])
        for name, _, _ in cases:
            cpu = statistics.median(c for c, _ in times[(method, name)])
            wall = statistics.median(w for _, w in times[(method, name)])
            print(f"{method:17} {name:9} CPU {cpu:7.3f} s ({cpu / absent:5.3f} of absent)   "
                  f"wall {wall:7.3f} s")
        if args.base:
            for f in ("trajectory.csv", "velocity.csv", "energy.csv"):
                a = os.path.join(work, f"out-{method}-base", f)
                b = os.path.join(work, f"out-{method}-absent", f)
                same = filecmp.cmp(a, b, shallow=False)
                print(f"{method:17} base vs absent: {f} {'identical' if same else 'DIFFERENT'}")
    shutil.rmtree(work)


if __name__ == "__main__":
    main()
