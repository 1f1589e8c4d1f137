"""Driver of bench/explicit_scaling.sh: see there."""
import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from explicit import children_cpu, sheet, springnet, springs_of

# Sheet sides: 9,702 to 3,994,002 springs.
SIDES = "50,71,100,158,224,355,500,708,1000"
THREADS = (1, 2)
# Stepping per timed run at 150 M spring updates/s (1 thread; about 1.3 s at the 230 M/s
# of a quiet machine). The start-up of a large sheet (reading it, the stability check)
# takes 0.4–2 s and varies by ±50 ms from one process to the next; with 0.8 s here the
# difference T(N) − T(N/5) counted only 0.35 s of stepping at 10⁶ springs, and that
# variation moved the per-step figure by ±15 % (the swings of the large sizes).
TARGET_SECONDS = 2.0


def machine_cpu():
    """(busy, total) CPU seconds of the whole machine so far, all cores (Linux's
    /proc/stat); None elsewhere."""
    try:
        fields = [int(f) for f in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except (OSError, ValueError):
        return None
    tick = os.sysconf("SC_CLK_TCK")
    return (sum(fields) - fields[3] - fields[4]) / tick, sum(fields) / tick


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("root")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--sides", default=SIDES)
    parser.add_argument("--budget", type=float, default=600.0,
                        help="seconds: no round starts that would end after this")
    parser.add_argument("--target", type=float, default=TARGET_SECONDS,
                        help="seconds of stepping per timed run at 150 M springs/s")
    parser.add_argument("--binary", help="springnet binary (default: target/release)")
    args = parser.parse_args()
    root = Path(args.root)
    binary = Path(args.binary) if args.binary else root / "target/release/springnet"
    work = Path(os.environ.get("EXPLICIT_BENCH_DIR", tempfile.gettempdir())) / "springnet-explicit"
    work.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    sides = [int(s) for s in args.sides.split(",") if s]
    cases = {}
    for side in sides:
        springs = springs_of(side)
        steps = max(25, int(args.target / (springs / 150e6)))
        cases[side] = {"scenario": sheet(binary, work, side), "springs": springs,
                       "steps": steps, "short": max(5, steps // 5)}
    # Per step from whole processes, (T(steps) − T(short)) / (steps − short): reading the
    # files, set-up and the output cancel. Every case once per round (interleaved).
    wall = {(s, t): [] for s in sides for t in THREADS}
    cpu = {(s, t): [] for s in sides for t in THREADS}
    # The same difference of the time loop's own wall time (summary.json `wall_seconds`):
    # no reading, set-up or summary, so none of their variation.
    loop = {(s, t): [] for s in sides for t in THREADS}
    # The share of the machine's CPU that other processes took while a size was timed (its
    # four processes in a round): above a few percent, the 2-thread figure is spoiled.
    others = {s: [] for s in sides}
    loads, rounds_done, round_seconds = [], 0, 0.0
    same_bits = {s: True for s in sides}
    for _ in range(args.rounds):
        elapsed = time.perf_counter() - started
        if rounds_done and elapsed + 1.1 * round_seconds > args.budget:
            print(f"stopping after {rounds_done} rounds: the next would pass the "
                  f"{args.budget:.0f} s budget", file=sys.stderr)
            break
        round_start = time.perf_counter()
        for side in sides:
            c = cases[side]
            finals = {}
            before, ours = machine_cpu(), children_cpu()
            for threads in THREADS:
                short_loop, short_wall, _, short_cpu = springnet(
                    binary, c["scenario"], c["short"], threads, work / "scaling")
                long_loop, long_wall, final, long_cpu = springnet(
                    binary, c["scenario"], c["steps"], threads, work / "scaling")
                counted = c["steps"] - c["short"]
                wall[side, threads].append((long_wall - short_wall) / counted)
                cpu[side, threads].append((long_cpu - short_cpu) / counted)
                loop[side, threads].append(
                    (long_loop * c["steps"] - short_loop * c["short"]) / counted)
                finals[threads] = final
            after = machine_cpu()
            if before and after and after[1] > before[1]:
                others[side].append(max(0.0, (after[0] - before[0] - (children_cpu() - ours))
                                        / (after[1] - before[1])))
            same_bits[side] &= bool((finals[1] == finals[2]).all())
        loads.append(os.getloadavg()[0])
        rounds_done += 1
        round_seconds = time.perf_counter() - round_start
        print(f"round {rounds_done}: {round_seconds:.0f} s, load {loads[-1]:.1f}",
              file=sys.stderr, flush=True)
    results = []
    for side in sides:
        row = {"side": side, "springs": cases[side]["springs"], "steps": cases[side]["steps"],
               "short_steps": cases[side]["short"],
               "threads_give_the_same_positions": same_bits[side]}
        for t in THREADS:
            row[f"wall_{t}"] = statistics.median(wall[side, t])
            row[f"cpu_{t}"] = statistics.median(cpu[side, t])
            row[f"loop_{t}"] = statistics.median(loop[side, t])
            row[f"all_wall_{t}"] = wall[side, t]
            row[f"all_cpu_{t}"] = cpu[side, t]
            row[f"all_loop_{t}"] = loop[side, t]
        row["others_cpu_share"] = others[side]
        results.append(row)
    summary = {"rounds": rounds_done, "load_after_each_round": loads,
               "seconds": time.perf_counter() - started, "cpu": os.cpu_count(),
               "results": results}
    (root / "bench/explicit-scaling.json").write_text(json.dumps(summary, indent=1))
    table(summary)
    plot(summary, root / "docs/explicit-scaling.png")


def ns_per_spring(row, key):
    return row[key] / row["springs"] * 1e9


def spread(row, key):
    """The rounds' range of a per-step figure, in ns per spring."""
    values = [v / row["springs"] * 1e9 for v in row[key]]
    return f"{min(values):.2f}–{max(values):.2f}"


def busiest(row):
    """The largest share of the machine that other processes took in a round of this size."""
    shares = row.get("others_cpu_share") or []
    return f"{max(shares) * 100:.0f} %" if shares else "—"


def table(summary):
    results = summary["results"]
    print(f"{summary['rounds']} interleaved rounds, medians; 1-minute load after each round: "
          + ", ".join(f"{l:.1f}" for l in summary["load_after_each_round"])
          + f"; {summary['seconds']:.0f} s in all\n")
    print("| sheet | springs | steps | 1 thread: ms/step, M/s | ns/spring (rounds) "
          "| 2 threads: ms/step, M/s | ns/spring (rounds) | 2 threads / 1 "
          "| in loop: ns/spring 1, 2 threads | in loop: 2 / 1 | CPU ns/spring, 1 thread "
          "| same bits | others' CPU, most |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        one, two = r["wall_1"], r["wall_2"]
        print(f"| {r['side']}² | {r['springs']:,} | {r['steps']} − {r['short_steps']} "
              f"| {one * 1e3:.2f}, {r['springs'] / one / 1e6:.0f} "
              f"| {ns_per_spring(r, 'wall_1'):.2f} ({spread(r, 'all_wall_1')}) "
              f"| {two * 1e3:.2f}, {r['springs'] / two / 1e6:.0f} "
              f"| {ns_per_spring(r, 'wall_2'):.2f} ({spread(r, 'all_wall_2')}) | {one / two:.2f} "
              f"| {ns_per_spring(r, 'loop_1'):.2f}, {ns_per_spring(r, 'loop_2'):.2f} "
              f"| {r['loop_1'] / r['loop_2']:.2f} "
              f"| {ns_per_spring(r, 'cpu_1'):.2f} | {'yes' if r['threads_give_the_same_positions'] else 'NO'} "
              f"| {busiest(r)} |")
    for measure, name in (("wall", "whole process"), ("loop", "in loop")):
        for t in THREADS:
            costs = [ns_per_spring(r, f"{measure}_{t}") for r in results]
            middle = statistics.median(costs)
            far = max(abs(c / middle - 1) for c in costs)
            print(f"\n{name}, {t} thread{'s' if t > 1 else ''}: per-spring cost {min(costs):.2f}–"
                  f"{max(costs):.2f} ns, at most {far * 100:.0f} % from its median {middle:.2f} ns",
                  end="")
        # The 158² sheet (98,910 springs) is the 10⁵-spring point.
        ratios = [r[f"{measure}_1"] / r[f"{measure}_2"] for r in results if r["springs"] >= 9e4]
        if ratios:
            print(f"\n{name}, 2 threads / 1 thread from 10⁵ springs (158² up): "
                  f"{min(ratios):.2f}–{max(ratios):.2f}", end="")
    shares = [max(r["others_cpu_share"]) for r in results if r.get("others_cpu_share")]
    if shares and max(shares) > 0.03:
        print(f"\nother processes took up to {max(shares) * 100:.0f} % of the machine while a "
              "size was timed: the 2-thread figures of those rows are not clean", end="")
    print()


def plot(summary, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    results = summary["results"]
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    springs = [r["springs"] for r in results]
    for t, style, color in zip(THREADS, ("-o", "-s"), ("C0", "C1")):
        costs = [ns_per_spring(r, f"wall_{t}") for r in results]
        rounds = [[v / r["springs"] * 1e9 for v in r[f"all_wall_{t}"]] for r in results]
        low = [c - min(v) for c, v in zip(costs, rounds)]
        high = [max(v) - c for c, v in zip(costs, rounds)]
        label = f"{t} thread{'s' if t > 1 else ''} (whole process; bars: the rounds' range)"
        ax.errorbar(springs, costs, yerr=[low, high], fmt=style, color=color, label=label,
                    markersize=4, capsize=2, linewidth=1)
        ax.plot(springs, [ns_per_spring(r, f"loop_{t}") for r in results], "--", color=color,
                linewidth=0.8, label=f"{t} thread{'s' if t > 1 else ''} (time loop only)")
        if t == 1:
            middle = statistics.median(costs)
            ax.axhspan(0.85 * middle, 1.15 * middle, alpha=0.12, color="C0",
                       label="±15 % of the 1-thread median")
    ax.plot(springs, [ns_per_spring(r, "cpu_1") for r in results], ":^", markersize=4,
            label="1 thread (CPU time)")
    ax.set_xscale("log")
    ax.set_xlabel("springs")
    ax.set_ylabel("ns per spring update (symplectic Euler)")
    ax.set_ylim(bottom=0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"Per-spring cost, whole processes, median of {summary['rounds']} rounds")
    fig.tight_layout()
    fig.savefig(path)


if __name__ == "__main__":
    main()
