"""The seed's algorithm, translated faithfully: implicit Euler, Newton from x_n with a
dense np.zeros((n, n)) Jacobian assembled by a loop over the springs, np.linalg.solve on
the free DOFs, tolerance 1e-6 on the residual norm, no line search."""
import sys

import numpy as np

from common import main

TOLERANCE = 1e-6
MAX_ITERATIONS = 50


def gradient_and_hessian(x, i, j, k, rest):
    ndof = x.size
    grad = np.zeros(ndof)
    hess = np.zeros((ndof, ndof))
    for s in range(len(k)):
        a, b = 2 * i[s], 2 * j[s]
        d = x[a : a + 2] - x[b : b + 2]
        length = np.sqrt(d @ d)
        u = d / length
        strain = length / rest[s] - 1.0
        g = k[s] * strain * u
        grad[a : a + 2] += g
        grad[b : b + 2] -= g
        h = (k[s] / rest[s]) * (np.outer(u, u) + (1.0 - rest[s] / length) * (np.eye(2) - np.outer(u, u)))
        hess[a : a + 2, a : a + 2] += h
        hess[b : b + 2, b : b + 2] += h
        hess[a : a + 2, b : b + 2] -= h
        hess[b : b + 2, a : a + 2] -= h
    return grad, hess


def step(x_old, v_old, dt, i, j, k, rest, fixed, mass, force):
    free = ~fixed
    x = x_old.copy()
    for iteration in range(MAX_ITERATIONS + 1):
        grad, hess = gradient_and_hessian(x, i, j, k, rest)
        residual = mass / dt**2 * (x - x_old - dt * v_old) + grad - force
        if np.linalg.norm(residual[free]) <= TOLERANCE:
            return x, iteration
        jacobian = np.diag(mass / dt**2) + hess
        dx = np.linalg.solve(jacobian[np.ix_(free, free)], -residual[free])
        x[free] += dx
    raise RuntimeError("Newton did not converge")


if __name__ == "__main__":
    main(step, sys.argv)
