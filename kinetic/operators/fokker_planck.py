"""Finite-volume Fokker-Planck operator of the heat bath on a radial grid.

    (FP f)(v) = beta div_v(v f) + D lap_v f = v^(1-d) d/dv [ v^(d-1) D M d/dv (f / M) ],
    M(v) = exp(-kappa v^2),  kappa = beta / (2 D)  (= m / 2 T_b for recipes 1 and 2),

PHYSICS.md section 4. Finite volumes on the cells of ``RadialGrid`` with the exponentially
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
