"""Driver of bench/startup.sh: see there."""
import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DT = 1e-3  # s; the shear sheets' Δt_crit is 7.7e-3 s
STEPS_OF_A_RUN = 1000  # the run whose share the start-up is measured as


def children_cpu():
    """User + system CPU seconds of the finished child processes so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(command, env):
    """(wall seconds, CPU seconds) of one child process."""
    start, cpu = time.perf_counter(), children_cpu()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start, children_cpu() - cpu


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("root")
    parser.add_argument("--binary", action="append",
                        help="springnet binary (repeatable: interleaved, compared; "
                             "default target/release/springnet)")
    parser.add_argument("--side", type=int, default=355)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=201,
                        help="steps of the long run (the short one takes 1)")
    parser.add_argument("--threads", default="1")
    parser.add_argument("--overwrite", action="store_true",
                        help="run into the previous run's folder with --force (reads and "
                             "replaces its results) instead of a fresh folder")
    args = parser.parse_args()
    root = Path(args.root)
    binaries = [Path(b).resolve() for b in (args.binary or [root / "target/release/springnet"])]
    work = Path(os.environ.get("STARTUP_BENCH_DIR", tempfile.gettempdir())) / "springnet-startup"
    work.mkdir(parents=True, exist_ok=True)
    sheet = work / f"sheet-{args.side}"
    if not (sheet / "scenario.toml").exists():
        subprocess.run([str(binaries[0]), "generate", "sheet", "--nx", str(args.side), "--ny",
                        str(args.side), "--shear", "--out", str(sheet)], check=True,
                       stdout=subprocess.DEVNULL)
    scenario = sheet / "scenario.toml"
    env = dict(os.environ, RAYON_NUM_THREADS=args.threads)

    def run(binary, index, steps):
        out = work / f"out-{index}-{steps}"
        if not args.overwrite:
            shutil.rmtree(out, ignore_errors=True)
        return timed([str(binary), "run", str(scenario), "--method", "symplectic-euler",
                      "--dt", repr(DT), "--t-end", repr(steps * DT), "--every", str(10 ** 9),
                      "--no-energy", "--no-plots", "-q", "--force", "--out", str(out)], env)

    if args.overwrite:  # a folder to overwrite from the first timed run on
        for index, binary in enumerate(binaries):
            for steps in (1, args.steps):
                run(binary, index, steps)
    kinds = ("wall", "cpu")
    figures = {(i, k): {"startup": [], "step": [], "share": [], "info": []}
               for i in range(len(binaries)) for k in kinds}
    loads = []
    for _ in range(args.rounds):
        for index, binary in enumerate(binaries):
            short = run(binary, index, 1)
            long = run(binary, index, args.steps)
            info = timed([str(binary), "info", str(scenario)], env)
            for k, kind in enumerate(kinds):
                step = (long[k] - short[k]) / (args.steps - 1)
                startup = short[k] - step
                f = figures[index, kind]
                f["step"].append(step)
                f["startup"].append(startup)
                f["share"].append(startup / (startup + STEPS_OF_A_RUN * step))
                f["info"].append(info[k])
        loads.append(os.getloadavg()[0])
        print(f"round {len(loads)}: load {loads[-1]:.1f}", file=sys.stderr, flush=True)

    print(f"{args.side}² shear sheet, symplectic Euler, Δt = {DT} s, RAYON_NUM_THREADS="
          f"{args.threads}, {'overwriting the last run' if args.overwrite else 'fresh folders'};"
          f" {len(loads)} interleaved rounds, medians; 1-minute load after each round: "
          + ", ".join(f"{l:.1f}" for l in loads) + f"; {os.cpu_count()} CPUs\n")
    print(f"| binary | clock | start-up (s) | step (ms) | start-up share of a "
          f"{STEPS_OF_A_RUN}-step run | `info` (s) |")
    print("|---|---|---|---|---|---|")
    for index, binary in enumerate(binaries):
        for kind in kinds:
            f = figures[index, kind]
            m = {key: statistics.median(values) for key, values in f.items()}
            print(f"| {binary} | {kind} | {m['startup']:.3f} | {m['step'] * 1e3:.2f} "
                  f"| {m['share'] * 100:.1f} % | {m['info']:.2f} |")
    if len(binaries) > 1:
        print()
        for kind in kinds:
            base = statistics.median(figures[0, kind]["startup"])
            for index in range(1, len(binaries)):
                ratios = [a / b for a, b in zip(figures[0, kind]["startup"],
                                                figures[index, kind]["startup"])]
                print(f"start-up, {kind}: {binaries[0].name} / {binaries[index].name} = "
                      f"{statistics.median(ratios):.2f} (median of per-round ratios; "
                      f"{base:.3f} s vs {statistics.median(figures[index, kind]['startup']):.3f} s)")


if __name__ == "__main__":
    main()
