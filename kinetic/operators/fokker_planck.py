"""Fokker-Planck operator of the heat bath on a radial grid: point values (production) and a
finite-volume matrix (positivity-preserving Picard steps).

    (FP f)(v) = beta div_v(v f) + D lap_v f = v^(1-d) d/dv [ v^(d-1) D M d/dv (f / M) ],
    M(v) = exp(-kappa v^2),  kappa = beta / (2 D)  (= m / 2 T_b for recipes 1 and 2),

docs/physics.md#heat-bath.  The residual and the Newton steps use the point values of
:meth:`FokkerPlanck.evaluate` (fourth-order differences of u = ln f, below).  The matrix is finite
volumes on the cells of ``RadialGrid`` with the exponentially
fitted (Scharfetter-Gummel) face flux between nodes a and a+1,

    Phi_{a+1/2} = D (f_{a+1} - f_a exp(E_a - E_{a+1})) / int_{v_a}^{v_{a+1}} exp(E(v) - E_{a+1}) dv,
    E(v) = kappa v^2,

which is exact for a constant flux between the nodes, so the nodal Maxwellian at the bath
temperature has zero flux on every face (an exact discrete fixed point); zero flux through
v = 0 (no area) and through the outer face, so sum_a V_a (FP f)_a = 0 exactly. Off-diagonal
entries are positive and columns sum to zero under the V-weighting: -FP is an M-matrix, which
keeps the implicit steps positivity preserving. White noise (beta = 0): kappa = 0, plain
diffusion.
"""
import numpy as np

from ..grid.radial import RadialGrid, sphere_area


def fokker_planck_matrix(grid: RadialGrid, friction: float, diffusion: float) -> np.ndarray:
    """Dense (N, N) matrix A with (FP f)_a = sum_b A[a, b] f_b (tridiagonal; units 1/time)."""
    n = grid.points
    A = np.zeros((n, n))
    if diffusion <= 0.0:
        return A
    kappa = friction / (2.0 * diffusion)
    v = grid.nodes
    xg, wg = np.polynomial.legendre.leggauss(16)
    lo, hi = v[:-1], v[1:]
    pts = lo[:, None] + 0.5 * (hi - lo)[:, None] * (xg[None, :] + 1.0)
    integral = 0.5 * (hi - lo) * (wg[None, :] * np.exp(kappa * (pts ** 2 - hi[:, None] ** 2))).sum(1)
    r = grid.faces[1:-1]
    coeff = sphere_area(grid.dim) * r ** (grid.dim - 1) * diffusion / integral
    decay = np.exp(kappa * (lo ** 2 - hi ** 2))
    V = grid.volumes
    for a in range(n - 1):
        # face a+1/2 between node a and a+1: flux c (f_{a+1} - decay f_a)
        c = coeff[a]
        A[a, a + 1] += c / V[a]
        A[a, a] -= c * decay[a] / V[a]
        A[a + 1, a + 1] -= c / V[a + 1]
        A[a + 1, a] += c * decay[a] / V[a + 1]
    return A


def _difference_matrices(grid: RadialGrid):
    """Fourth-order central differences of nodal log f: (D1 @ u)_a = u'(v_a), (D2 @ u)_a =
    u''(v_a). Ghost nodes: mirrored at v = 0 (f is even in v) and, beyond the last node, the
    quadratic through the last three nodes (the interpolant's tail rule). Exact for quadratic
    u, i.e. for Maxwellians of any temperature."""
    n, h = grid.points, grid.h
    # padded index p = a + 2; express every padded node as a combination of real nodes
    P = np.zeros((n + 4, n))
    for a in range(n):
        P[a + 2, a] = 1.0
    P[1, 0] = 1.0
    P[0, 1] = 1.0
    P[n + 2, [n - 1, n - 2, n - 3]] = [3.0, -3.0, 1.0]
    P[n + 3, [n - 1, n - 2, n - 3]] = [6.0, -8.0, 3.0]
    c1 = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12.0 * h)
    c2 = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12.0 * h * h)
    D1 = np.zeros((n, n))
    D2 = np.zeros((n, n))
    for a in range(n):
        rows = P[a:a + 5]
        D1[a] = c1 @ rows
        D2[a] = c2 @ rows
    return D1, D2


class FokkerPlanck:
    """The bath operator in two discretisations of the same equation.

    - ``matrix``: the conservative finite-volume Scharfetter-Gummel matrix (an M-matrix; used
      by the positivity-preserving Picard steps);
    - ``evaluate(u)``: point values at the nodes, consistent with the point values of the
      collision terms, from the log-derivative form

          (FP f)(v) / f = D [u'' + u'^2 + (d-1) u'/v] + beta [d + v u'],   u = ln f,

      with fourth-order differences (exact for Maxwellians at any temperature, so the bath
      Maxwellian is an exact fixed point), followed by the uniform conservative correction
      FP_a -> FP_a - f_a sum_b V_b FP_b / sum_b V_b f_b, which makes sum_a V_a FP_a = 0 exactly
      (the correction is of the order of the difference error and vanishes at the bath
      Maxwellian). Unlike face fluxes, point values keep fourth-order accuracy in the far tail,
      where log f changes by O(1) per cell. Used by the residual and the Newton steps.
    """

    def __init__(self, grid: RadialGrid, friction: float, diffusion: float):
        self.grid = grid
        self.beta = float(friction)
        self.D = float(diffusion)
        self.matrix = fokker_planck_matrix(grid, friction, diffusion)
        self.D1, self.D2 = _difference_matrices(grid)

    def evaluate(self, u: np.ndarray, jac: bool = False):
        """(FP f) at the nodes for u = ln f, and d(FP f)/du when ``jac``."""
        n = u.size
        if self.D <= 0.0:
            return np.zeros(n), (np.zeros((n, n)) if jac else None)
        d = self.grid.dim
        v = self.grid.nodes
        V = self.grid.weights
        f = np.exp(u)
        u1 = self.D1 @ u
        u2 = self.D2 @ u
        P = self.D * (u2 + u1 * u1 + (d - 1) * u1 / v) + self.beta * (d + v * u1)
        F = f * P
        M = V @ f
        S = V @ F
        out = F - f * (S / M)
        if not jac:
            return out, None
        dP = self.D * (self.D2 + (2.0 * u1 + (d - 1) / v)[:, None] * self.D1) \
            + self.beta * v[:, None] * self.D1
        dF = f[:, None] * dP + np.diag(F)
        dS = V @ dF
        dM = V * f
        dcorr = np.diag(f * (S / M)) + np.outer(f, (dS * M - S * dM) / M ** 2)
        return out, dF - dcorr
