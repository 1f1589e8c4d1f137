"""Symplectic Euler in NVIDIA Warp on the CPU (`device="cpu"`, float64): a spring kernel
with atomic adds into the gradient, then a node kernel. Warp runs CPU kernels on one
thread. See explicit_common.py for the arguments."""
import sys

import numpy as np
import warp as wp

from explicit_common import main


@wp.kernel
def spring_gradient(x: wp.array(dtype=wp.vec2d), i: wp.array(dtype=wp.int32),
                    j: wp.array(dtype=wp.int32), k: wp.array(dtype=wp.float64),
                    rest: wp.array(dtype=wp.float64), grad: wp.array(dtype=wp.vec2d)):
    s = wp.tid()
    a = i[s]
    b = j[s]
    d = x[a] - x[b]
    length = wp.sqrt(d[0] * d[0] + d[1] * d[1])
    g = d * (k[s] * (length / rest[s] - wp.float64(1.0)) / length)
    wp.atomic_add(grad, a, g)
    wp.atomic_sub(grad, b, g)


@wp.kernel
def update(x: wp.array(dtype=wp.vec2d), v: wp.array(dtype=wp.vec2d),
           grad: wp.array(dtype=wp.vec2d), fixed: wp.array(dtype=wp.int32),
           mass: wp.array(dtype=wp.float64), gravity: wp.vec2d, dt: wp.float64):
    n = wp.tid()
    if fixed[n] == 0:
        m = mass[n]
        acc = (m * gravity - grad[n]) / m
        v[n] = v[n] + dt * acc
        x[n] = x[n] + dt * v[n]
    grad[n] = wp.vec2d(wp.float64(0.0), wp.float64(0.0))


def make(arrays, dt):
    x0, i, j, k, rest, fixed, mass, gravity = arrays
    wp.init()
    dev = "cpu"
    x = wp.array(x0, dtype=wp.vec2d, device=dev)
    v = wp.zeros(len(x0), dtype=wp.vec2d, device=dev)
    grad = wp.zeros(len(x0), dtype=wp.vec2d, device=dev)
    wi, wj = wp.array(i, dtype=wp.int32, device=dev), wp.array(j, dtype=wp.int32, device=dev)
    wk, wr = wp.array(k, dtype=wp.float64, device=dev), wp.array(rest, dtype=wp.float64, device=dev)
    wf = wp.array(fixed.astype(np.int32), dtype=wp.int32, device=dev)
    wm = wp.array(mass, dtype=wp.float64, device=dev)
    g = wp.vec2d(float(gravity[0]), float(gravity[1]))
    wdt = wp.float64(dt)

    def step(count):
        for _ in range(count):
            wp.launch(spring_gradient, dim=len(i), inputs=[x, wi, wj, wk, wr, grad], device=dev)
            wp.launch(update, dim=len(x0), inputs=[x, v, grad, wf, wm, g, wdt], device=dev)
        wp.synchronize_device(dev)

    return step, lambda: x.numpy()


if __name__ == "__main__":
    wp.config.quiet = True
    main(make, sys.argv)
