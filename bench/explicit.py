"""Driver of bench/explicit.sh: see there."""
import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

DT = 1e-3  # s; the sheets' Δt_crit is 7.7e-3 s
AGREE_STEPS = 20
AGREE = 1e-12  # m: round-off on coordinates up to 100 m
TARGET_SECONDS = 1.5  # of stepping per timed run


def springs_of(side):
    return 2 * side * (side - 1) + 2 * (side - 1) ** 2


def sheet(binary, work, side):
    case = work / f"sheet-{side}"
    if not (case / "scenario.toml").exists():
        subprocess.run([str(binary), "generate", "sheet", "--nx", str(side), "--ny", str(side),
                        "--shear", "--out", str(case)], check=True, stdout=subprocess.DEVNULL)
    return case / "scenario.toml"


def children_cpu():
    """User + system CPU seconds of the finished child processes so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def springnet(binary, scenario, steps, threads, out):
    """(seconds per step of the time loop, whole-process seconds, final positions,
    whole-process CPU seconds)."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    # An empty folder for every run, emptied before the clock starts: `--force` into the
    # previous run's folder reads its summary.json and deletes its files, 0.24 s of the
    # next run after a 1000² sheet's (and the first run of each size in a round follows
    # another size's).
    shutil.rmtree(out, ignore_errors=True)
    start, cpu = time.perf_counter(), children_cpu()
    subprocess.run([str(binary), "run", str(scenario), "--method", "symplectic-euler",
                    "--dt", str(DT), "--t-end", repr(steps * DT), "--every", str(10 ** 9),
                    "--no-energy", "--no-plots", "-q", "--force", "--out", str(out)],
                   check=True, stdout=subprocess.DEVNULL, env=env)
    whole, cpu = time.perf_counter() - start, children_cpu() - cpu
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] == steps, summary["steps"]
    positions = np.array(summary["final"]["positions"]).reshape(-1)
    return summary["wall_seconds"] / steps, whole, positions, cpu


def peer(command, threads, scenario, steps, out):
    """(median in-process seconds per step over ten batches, whole-process seconds,
    final positions, whole-process CPU seconds) of a peer, or of springnet's
    `explicit_steps` example timed the same way."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    start, cpu = time.perf_counter(), children_cpu()
    subprocess.run([*command, str(scenario), str(steps), repr(DT), str(out)], env=env,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    whole, cpu = time.perf_counter() - start, children_cpu() - cpu
    result = json.loads(Path(out).read_text())
    return result["median_seconds_per_step"], whole, np.array(result["positions"]), cpu


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("root")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--curve", default="50,71,100,158,224,354,355,500,708,1000")
    parser.add_argument("--peers", default="500")
    args = parser.parse_args()
    root = Path(args.root)
    binary = root / "target/release/springnet"
    python = sys.executable
    peers_dir = root / "bench/peers"
    example = root / "target/release/examples/explicit_steps"
    subprocess.run(["cargo", "build", "--release", "--locked", "--example", "explicit_steps",
                    "--manifest-path", str(root / "Cargo.toml")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    taichi = [python, str(peers_dir / "explicit_taichi.py")]
    peers = {
        "springnet in process, 1 thread": ([str(example)], 1),
        "springnet in process, 2 threads": ([str(example)], 2),
        "Warp CPU (atomics, 1 thread)": ([python, str(peers_dir / "explicit_warp.py")], 1),
        "Taichi CPU, serialised, 1 thread": ([*taichi, "--serialize"], 1),
        "Taichi CPU, atomics, 1 thread": ([*taichi, "--threads", "1"], 1),
        "Taichi CPU, atomics, 2 threads": ([*taichi, "--threads", "2"], 2),
    }
    work = Path(os.environ.get("EXPLICIT_BENCH_DIR", tempfile.gettempdir())) / "springnet-explicit"
    work.mkdir(parents=True, exist_ok=True)
    curve = [int(s) for s in args.curve.split(",") if s]
    with_peers = {int(s) for s in args.peers.split(",") if s}
    results = {}
    for side in sorted(set(curve) | with_peers):
        scenario = sheet(binary, work, side)
        springs = springs_of(side)
        steps = max(25, int(TARGET_SECONDS / (springs / 150e6)))
        programs = {f"springnet, {t} thread{'s' if t > 1 else ''}": ("springnet", t) for t in (1, 2)}
        if side in with_peers:
            programs.update({name: ("peer", spec) for name, spec in peers.items()})
        # Agreement before timing: AGREE_STEPS steps from rest, final positions.
        _, _, reference, _ = springnet(binary, scenario, AGREE_STEPS, 1, work / "agree")
        agreement = {}
        for name, (kind, spec) in programs.items():
            if kind == "springnet":
                _, _, p, _ = springnet(binary, scenario, AGREE_STEPS, spec, work / "agree-t")
            else:
                _, _, p, _ = peer(spec[0], spec[1], scenario, AGREE_STEPS, work / "agree.json")
            agreement[name] = float(np.abs(p - reference).max())
            if agreement[name] > AGREE:
                sys.exit(f"{name} disagrees with springnet by {agreement[name]} m on {side}²")
        # Per step from whole processes: (T(steps) − T(steps/5)) / (steps − steps/5), so
        # that loading, set-up and JIT compilation cancel; every program once per round.
        short = max(4, steps // 5)
        timings = {name: [] for name in programs}
        in_loop = {name: [] for name in programs}
        wholes = {name: [] for name in programs}
        cpus = {name: [] for name in programs}
        for _ in range(args.rounds):
            for name, (kind, spec) in programs.items():
                runs = []
                for count in (short, steps):
                    if kind == "springnet":
                        loop, whole, _, cpu = springnet(binary, scenario, count, spec,
                                                        work / "timed")
                    else:
                        loop, whole, _, cpu = peer(spec[0], spec[1], scenario, count,
                                                   work / "timed.json")
                    runs.append((loop, whole, cpu))
                timings[name].append((runs[1][1] - runs[0][1]) / (steps - short))
                # CPU time (all threads) per step: robust to a loaded machine for 1 thread.
                cpus[name].append((runs[1][2] - runs[0][2]) / (steps - short))
                in_loop[name].append(runs[1][0])
                wholes[name].append(runs[1][1])
        results[side] = {
            "springs": springs, "nodes": side * side, "steps": steps, "short_steps": short,
            "agreement_m": agreement,
            "seconds_per_step": {n: statistics.median(t) for n, t in timings.items()},
            "all_seconds_per_step": timings,
            "cpu_seconds_per_step": {n: statistics.median(t) for n, t in cpus.items()},
            "all_cpu_seconds_per_step": cpus,
            "in_loop_seconds_per_step": {n: statistics.median(t) for n, t in in_loop.items()},
            "whole_process_seconds": {n: statistics.median(t) for n, t in wholes.items()},
            "load_after": os.getloadavg()[0],
        }
        line = ", ".join(f"{n}: {springs / s / 1e6:.0f} M/s"
                         for n, s in results[side]["seconds_per_step"].items())
        print(f"{side}² ({springs} springs, {steps} steps): {line}", file=sys.stderr, flush=True)
        line = ", ".join(f"{n}: {springs / s / 1e6:.0f} M/s"
                         for n, s in results[side]["cpu_seconds_per_step"].items())
        print(f"  by CPU time: {line}", file=sys.stderr, flush=True)
    out = root / "bench/explicit-results.json"
    out.write_text(json.dumps({"load": os.getloadavg(), "results": results}, indent=1))
    table(results)
    plot(results, root / "docs/explicit-performance.png")


def table(results):
    names = list(next(r for r in results.values() if len(r["seconds_per_step"]) > 2)["seconds_per_step"]) \
        if any(len(r["seconds_per_step"]) > 2 for r in results.values()) else ["springnet, 1 thread", "springnet, 2 threads"]
    print("| sheet | springs | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for side, r in sorted(results.items()):
        cells = []
        for n in names:
            s = r["seconds_per_step"].get(n)
            cells.append("–" if s is None else f"{s * 1e3:.2f} ms, {r['springs'] / s / 1e6:.0f} M/s")
        print(f"| {side}² | {r['springs']:,} | " + " | ".join(cells) + " |")


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    names = sorted({n for r in results.values() for n in r["seconds_per_step"]})
    for n in names:
        pts = sorted((r["springs"], r["springs"] / r["seconds_per_step"][n] / 1e6)
                     for r in results.values() if n in r["seconds_per_step"])
        style = "-o" if n.startswith("springnet") else "--s"
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=n, markersize=4)
    ax.set_xscale("log")
    ax.set_xlabel("springs")
    ax.set_ylabel("M spring updates / s (symplectic Euler)")
    ax.set_ylim(bottom=0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Explicit step on shear sheets (median of interleaved runs)")
    fig.tight_layout()
    fig.savefig(path)


if __name__ == "__main__":
    main()
