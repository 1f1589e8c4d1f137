"""Per-call overhead of the stepping API on network (b): 10^5 `sim.step()` calls
against one `sim.run` over the same 10^5 steps, and the memory either takes.

    python python/bench/step_overhead.py [--steps 100000] [--rounds 5]

Rounds are interleaved (step loop, run, step loop, run, …) and the medians reported,
since the machine is shared. `sim.step()` moves no array; the difference per step is
the cost of one Python → Rust call (and of `simulate::run`'s per-call setup). Memory:
the peak of Python's allocator (tracemalloc) during the step loop, and the process's
maximum resident set before and after, to show that a step allocates nothing that
stays.
"""

import argparse
import pathlib
import resource
import statistics
import time
import tracemalloc

import springnet as sn

ROOT = pathlib.Path(__file__).resolve().parents[2]


def network_b():
    b = ROOT / "examples" / "homework-b"
    return sn.Network.from_files(b / "nodes.txt", b / "springs.txt", fixed=[0, 2], mass=1.0)


def step_loop(net, steps, method):
    sim = sn.Simulation(net, method=method, dt=0.1, energy=False)
    start = time.perf_counter()
    for _ in range(steps):
        sim.step()
    return time.perf_counter() - start, sim


def one_run(net, steps, method):
    sim = sn.Simulation(net, method=method, dt=0.1, energy=False)
    start = time.perf_counter()
    sim.run(t_end=steps * 0.1, every=steps)
    return time.perf_counter() - start, sim


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    net = network_b()
    for method in ["implicit-euler", "newmark"]:
        loops, runs = [], []
        for _ in range(args.rounds):
            seconds, stepped = step_loop(net, args.steps, method)
            loops.append(seconds)
            seconds, ran = one_run(net, args.steps, method)
            runs.append(seconds)
            assert (stepped.x == ran.x).all(), "stepping and one run must agree bit for bit"
        loop, whole = statistics.median(loops), statistics.median(runs)
        per_step = 1e6 * loop / args.steps
        per_run_step = 1e6 * whole / args.steps
        print(
            f"{method}: {args.steps} sim.step() calls {loop:.3f} s ({per_step:.2f} µs/step), "
            f"one sim.run {whole:.3f} s ({per_run_step:.2f} µs/step); overhead per call "
            f"{per_step - per_run_step:.2f} µs, ratio {loop / whole:.2f} (medians of {args.rounds})"
        )
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
    _, sim = step_loop(net, args.steps, "implicit-euler")
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(
        f"memory over {args.steps} sim.step(): Python heap now {current} B, peak {peak} B; "
        f"max RSS {rss_before} KiB before, {rss_after} KiB after"
    )


if __name__ == "__main__":
    main()
