"""Symplectic Euler in Taichi on the CPU (`arch=ti.cpu`, f64): one kernel, a spring loop
(`--serialize`: `ti.loop_config(serialize=True)`, Taichi's fastest form on one thread;
else a parallel loop with atomic adds) then a node loop. `--threads N` sets
`cpu_max_num_threads`. See explicit_common.py for the other arguments."""
import argparse
import sys

import numpy as np
import taichi as ti

from explicit_common import main

parser = argparse.ArgumentParser()
parser.add_argument("--serialize", action="store_true")
parser.add_argument("--threads", type=int, default=1)
options, rest_argv = parser.parse_known_args(sys.argv[1:])


def make(arrays, dt):
    x0, i, j, k, rest, fixed, mass, gravity = arrays
    ti.init(arch=ti.cpu, default_fp=ti.f64, cpu_max_num_threads=options.threads,
            log_level=ti.WARN, offline_cache=True)
    n, m = len(x0), len(i)
    x = ti.Vector.field(2, ti.f64, n)
    v = ti.Vector.field(2, ti.f64, n)
    grad = ti.Vector.field(2, ti.f64, n)
    si, sj = ti.field(ti.i32, m), ti.field(ti.i32, m)
    sk, sr = ti.field(ti.f64, m), ti.field(ti.f64, m)
    nf, nm = ti.field(ti.i32, n), ti.field(ti.f64, n)
    x.from_numpy(x0)
    v.from_numpy(np.zeros_like(x0))
    grad.from_numpy(np.zeros_like(x0))
    si.from_numpy(i)
    sj.from_numpy(j)
    sk.from_numpy(k)
    sr.from_numpy(rest)
    nf.from_numpy(fixed.astype(np.int32))
    nm.from_numpy(mass)
    gx, gy = float(gravity[0]), float(gravity[1])
    serialize = options.serialize

    @ti.kernel
    def step_once(dt: ti.f64):
        if ti.static(serialize):
            ti.loop_config(serialize=True)
        for s in range(m):
            a, b = si[s], sj[s]
            d = x[a] - x[b]
            length = ti.sqrt(d[0] * d[0] + d[1] * d[1])
            g = d * (sk[s] * (length / sr[s] - 1.0) / length)
            grad[a] += g
            grad[b] -= g
        for p in range(n):
            if nf[p] == 0:
                mp = nm[p]
                acc = (mp * ti.Vector([gx, gy]) - grad[p]) / mp
                v[p] = v[p] + dt * acc
                x[p] = x[p] + dt * v[p]
            grad[p] = ti.Vector([0.0, 0.0])

    def step(count):
        for _ in range(count):
            step_once(dt)
        ti.sync()

    return step, lambda: x.to_numpy()


if __name__ == "__main__":
    main(make, [sys.argv[0]] + rest_argv)
