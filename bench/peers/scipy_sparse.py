"""A vectorised NumPy + scipy.sparse implicit Euler: the same Newton (from x_n, tolerance
1e-6, no line search), with the gradient and the Hessian assembled by array operations into
a COO matrix and solved by scipy.sparse.linalg.spsolve on the free DOFs."""
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from common import main

TOLERANCE = 1e-6
MAX_ITERATIONS = 50


def step(x_old, v_old, dt, i, j, k, rest, fixed, mass, force):
    free = ~fixed
    ndof = x_old.size
    index = np.flatnonzero(free)
    # Local DOFs of each spring: [2i, 2i+1, 2j, 2j+1].
    local = np.stack([2 * i, 2 * i + 1, 2 * j, 2 * j + 1], axis=1)
    rows = np.repeat(local, 4, axis=1).reshape(-1)
    cols = np.tile(local, (1, 4)).reshape(-1)
    sign = np.array([[1, 1, -1, -1], [1, 1, -1, -1], [-1, -1, 1, 1], [-1, -1, 1, 1]]).reshape(-1)
    x = x_old.copy()
    for iteration in range(MAX_ITERATIONS + 1):
        p = x.reshape(-1, 2)
        d = p[i] - p[j]
        length = np.sqrt((d * d).sum(axis=1))
        u = d / length[:, None]
        strain = length / rest - 1.0
        g = (k * strain)[:, None] * u
        grad = np.zeros(ndof)
        np.add.at(grad, 2 * i, g[:, 0])
        np.add.at(grad, 2 * i + 1, g[:, 1])
        np.add.at(grad, 2 * j, -g[:, 0])
        np.add.at(grad, 2 * j + 1, -g[:, 1])
        residual = mass / dt**2 * (x - x_old - dt * v_old) + grad - force
        if np.linalg.norm(residual[free]) <= TOLERANCE:
            return x, iteration
        uu = u[:, :, None] * u[:, None, :]
        geometric = (1.0 - rest / length)[:, None, None]
        h = (k / rest)[:, None, None] * (uu + geometric * (np.eye(2) - uu))  # (s, 2, 2)
        blocks = np.tile(h, (1, 2, 2)).reshape(len(k), 16) * sign
        hessian = sp.coo_matrix((blocks.reshape(-1), (rows, cols)), shape=(ndof, ndof)).tocsr()
        jacobian = (hessian + sp.diags(mass / dt**2))[index][:, index]
        dx = spla.spsolve(jacobian.tocsc(), -residual[free])
        x[free] += dx
    raise RuntimeError("Newton did not converge")


if __name__ == "__main__":
    main(step, sys.argv)
