"""Shared by the explicit-step peers: the sheet as arrays, and the timed loop.

`peer.py SCENARIO STEPS DT OUT.json [options]`: STEPS symplectic-Euler steps from rest,
with the spring law of springnet (force on node i: -k (L/l - 1) d / L, d = x_i - x_j,
l the initial length); free nodes only move. The arrays are cached next to the scenario
(`explicit-arrays.npz`) so that a 4e6-spring sheet is parsed once.
"""
import json
import statistics
import time
import tomllib
from pathlib import Path

import numpy as np


def load(scenario_path):
    """x0 (n, 2), i, j (int32), k, rest, fixed (n,) bool, mass (n,), gravity (2,)."""
    scenario_path = Path(scenario_path)
    s = tomllib.loads(scenario_path.read_text())
    cache = scenario_path.parent / "explicit-arrays.npz"
    if cache.exists() and cache.stat().st_mtime >= scenario_path.stat().st_mtime:
        a = np.load(cache)
        return tuple(a[name] for name in ("x0", "i", "j", "k", "rest", "fixed", "mass", "gravity"))
    base = scenario_path.parent
    nodes = np.loadtxt(base / s["nodes"], ndmin=2)
    springs = np.loadtxt(base / s["springs"], ndmin=2)
    i = springs[:, 0].astype(np.int32)
    j = springs[:, 1].astype(np.int32)
    k = springs[:, 2].copy()
    d = nodes[i] - nodes[j]
    rest = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
    fixed = np.zeros(len(nodes), dtype=bool)
    fixed[np.asarray(s.get("fixed", []), dtype=np.int64)] = True
    mass = np.full(len(nodes), float(s.get("mass", 1.0)))
    gravity = np.asarray(s.get("gravity", [0.0, -9.81]), dtype=np.float64)
    arrays = (nodes, i, j, k, rest, fixed, mass, gravity)
    np.savez(cache, **dict(zip(("x0", "i", "j", "k", "rest", "fixed", "mass", "gravity"), arrays)))
    return arrays


def main(make_stepper, argv):
    """Builds the peer (`make_stepper(arrays, dt) -> (step(count), positions())`), checks
    nothing itself (the driver compares positions), then times STEPS steps in batches."""
    scenario, steps, dt, out = argv[1], int(argv[2]), float(argv[3]), argv[4]
    arrays = load(scenario)
    started = time.perf_counter()
    step, positions = make_stepper(arrays, dt)
    step(1)  # compiles the kernels
    setup = time.perf_counter() - started
    batch = max(1, steps // 10)
    times, done = [], 1
    while done < steps:
        count = min(batch, steps - done)
        start = time.perf_counter()
        step(count)
        times.append((time.perf_counter() - start) / count)
        done += count
    Path(out).write_text(json.dumps({
        "seconds_per_step": times,
        "median_seconds_per_step": statistics.median(times) if times else None,
        "setup_seconds": setup,
        "positions": positions().reshape(-1).tolist(),
    }))
