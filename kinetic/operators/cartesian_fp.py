"""Fokker-Planck operator of the heat bath on a Cartesian grid (d = 2), per-axis diffusion and a
constant force as a drift (docs/physics.md#heat-bath and docs/physics.md#anisotropy):

    (FP f)(v) = beta div_v(v f) + sum_k D_k d^2 f / dv_k^2 - (F / m) . grad_v f,

D_k = beta T_k / m (recipe 2 with bath temperature T_k per axis; recipe 1: beta = gamma / m_i,
D_k = gamma T_k / m_i^2; white noise: beta = 0, D_k = xi_i^2 / 2). Its fixed point is the
drifting anisotropic Maxwellian with T_k and drift F / (m beta).

Point values from the log-derivative form, u = ln f,

    (FP f) / f = beta (2 + v . grad u) + sum_k D_k (u_kk + u_k^2) - (F / m) . grad u,

with fourth-order central differences along each axis (ghost nodes from the quadratic through
the last three nodes, the interpolant's extrapolation), exact for quadratic u: every drifting
anisotropic Maxwellian, in particular the bath's own, is reproduced exactly. A conservative
correction FP -> FP - f (c0 + c1 xi + c2 eta) (xi, eta as in the collision operator) makes the
discrete mass and momentum balances exact,

    sum W FP = 0,    sum W v FP = sum W f (F / m - beta v),

so a force-free drifting state loses momentum exactly at the friction rate beta (recipe 2); the
correction is of the order of the difference error and vanishes at the bath Maxwellian when
the grid is centred at its drift.
"""
import numpy as np
import scipy.sparse as sp


def difference_matrices(n: int, h: float):
    """(D1, D2): fourth-order first and second derivative at the nodes of a uniform axis,
    ghost nodes by quadratic extrapolation at both ends (exact for quadratics)."""
    P = np.zeros((n + 4, n))
    for a in range(n):
        P[a + 2, a] = 1.0
    P[1, [0, 1, 2]] = [3.0, -3.0, 1.0]
    P[0, [0, 1, 2]] = [6.0, -8.0, 3.0]
    P[n + 2, [n - 1, n - 2, n - 3]] = [3.0, -3.0, 1.0]
    P[n + 3, [n - 1, n - 2, n - 3]] = [6.0, -8.0, 3.0]
    c1 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12.0 * h)
    c2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * h * h)
    D1 = np.array([c1 @ P[a:a + 5] for a in range(n)])
    D2 = np.array([c2 @ P[a:a + 5] for a in range(n)])
    return D1, D2


class CartesianFokkerPlanck:
    """Bath operator of one species on a ``CartesianGrid``: friction ``beta``, diffusion per
    axis ``diffusion`` (D_x, D_y), acceleration ``accel`` = F / m."""

    def __init__(self, grid, friction: float, diffusion, accel=(0.0, 0.0)):
        self.grid = grid
        self.beta = float(friction)
        self.D = np.broadcast_to(np.asarray(diffusion, float), (2,)).copy()
        self.a = np.asarray(accel, float)
        if np.any(self.D < 0):
            raise ValueError(f"diffusion = {self.D.tolist()}: must be >= 0")
        n = grid.points
        self.D1x, self.D2x = difference_matrices(n, grid.h[0])
        self.D1y, self.D2y = difference_matrices(n, grid.h[1])

    def rate(self, u):
        """P = (FP f) / f before the conservative correction, and the first derivatives."""
        X, Y = self.grid.mesh
        ux = self.D1x @ u
        uy = u @ self.D1y.T
        uxx = self.D2x @ u
        uyy = u @ self.D2y.T
        P = (self.beta * (2.0 + X * ux + Y * uy) + self.D[0] * (uxx + ux * ux)
             + self.D[1] * (uyy + uy * uy) - self.a[0] * ux - self.a[1] * uy)
        return P, ux, uy

    def evaluate(self, u):
        """(FP f) at the nodes for u = ln f, with the conservative correction."""
        g = self.grid
        f = np.exp(u)
        P, _, _ = self.rate(u)
        F = f * P
        X, Y = g.mesh
        W = g.weight
        xi = (X - g.centre[0]) / g.thermal_speed[0]
        eta = (Y - g.centre[1]) / g.thermal_speed[1]
        psi = (np.ones_like(X), X, Y)
        phi = (np.ones_like(X), xi, eta)
        A = np.array([[W * (f * a * b).sum() for b in phi] for a in psi])
        target = np.array([0.0, W * (f * (self.a[0] - self.beta * X)).sum(),
                           W * (f * (self.a[1] - self.beta * Y)).sum()])
        rhs = np.array([W * (F * a).sum() for a in psi]) - target
        c = np.linalg.solve(A, rhs)
        return F - f * (c[0] + c[1] * xi + c[2] * eta)

    def rate_jacobian(self, u) -> sp.csr_matrix:
        """Sparse d P / d u (flattened row-major, x index first): the local part of the
        steady solver's preconditioner."""
        n = self.grid.points
        X, Y = self.grid.mesh
        _, ux, uy = self.rate(u)
        I = sp.identity(n, format="csr")
        Dx, Dxx = sp.kron(sp.csr_matrix(self.D1x), I), sp.kron(sp.csr_matrix(self.D2x), I)
        Dy, Dyy = sp.kron(I, sp.csr_matrix(self.D1y)), sp.kron(I, sp.csr_matrix(self.D2y))
        cx = (self.beta * X + 2.0 * self.D[0] * ux - self.a[0]).ravel()
        cy = (self.beta * Y + 2.0 * self.D[1] * uy - self.a[1]).ravel()
        return (sp.diags(cx) @ Dx + self.D[0] * Dxx + sp.diags(cy) @ Dy
                + self.D[1] * Dyy).tocsr()
