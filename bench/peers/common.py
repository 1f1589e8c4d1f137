"""Shared by the peers: read a springnet scenario and write the result."""
import json
import sys
import time
import tomllib
from pathlib import Path

import numpy as np


def load(scenario_path):
    """Nodes (n, 2), springs (i, j, k), rest lengths, fixed DOF mask, masses per DOF,
    gravity force per DOF, dt, from a 2D springnet scenario with a uniform mass."""
    scenario_path = Path(scenario_path)
    s = tomllib.loads(scenario_path.read_text())
    base = scenario_path.parent
    nodes = np.loadtxt(base / s["nodes"], ndmin=2)
    springs = np.loadtxt(base / s["springs"], ndmin=2)
    i = springs[:, 0].astype(np.int64)
    j = springs[:, 1].astype(np.int64)
    k = springs[:, 2]
    x0 = nodes.reshape(-1)
    d = nodes[i] - nodes[j]
    rest = np.sqrt((d * d).sum(axis=1))
    ndof = x0.size
    fixed = np.zeros(ndof, dtype=bool)
    for n in s.get("fixed", []):
        fixed[2 * n : 2 * n + 2] = True
    mass = np.full(ndof, float(s.get("mass", 1.0)))
    g = s.get("gravity", [0.0, -9.81])
    force = mass * np.tile(g, ndof // 2)
    return x0, i, j, k, rest, fixed, mass, force, float(s["time"]["dt"])


def main(step, argv):
    """`peer.py SCENARIO STEPS OUT.json`: STEPS implicit Euler steps from rest."""
    scenario, steps, out = argv[1], int(argv[2]), argv[3]
    x0, i, j, k, rest, fixed, mass, force, dt = load(scenario)
    x, v = x0.copy(), np.zeros_like(x0)
    times, iterations = [], []
    for _ in range(steps):
        start = time.perf_counter()
        x_new, its = step(x, v, dt, i, j, k, rest, fixed, mass, force)
        times.append(time.perf_counter() - start)
        iterations.append(its)
        v = (x_new - x) / dt
        x = x_new
    Path(out).write_text(
        json.dumps(
            {
                "seconds_per_step": times,
                "iterations": iterations,
                "positions": x.tolist(),
            }
        )
    )


if __name__ == "__main__":
    sys.exit("run seed_dense.py or scipy_sparse.py")
