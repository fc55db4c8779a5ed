"""Observables of an isotropic velocity distribution on a radial grid (docs/physics.md#observables and docs/physics.md#exact-identities).

All integrals use the log-f interpolant of the nodal values (Gauss-Legendre points inside every
cell), which is exact for Maxwellians; speeds in reduced units, temperatures in units of T_b.

- moments: n_i, T_i = m_i <v^2> / d, a2 = <c^4>/<c^4>_M - 1, a3 = -<c^6>/<c^6>_M + 3<c^4>/<c^4>_M - 2,
  c = |v| / sqrt(2 T_i / m_i), <c^4>_M = d(d+2)/4, <c^6>_M = d(d+2)(d+4)/8;
- tails: phi(c) = -ln(f(c)/f(0)), local exponent b(c) = d ln phi / d ln c, overpopulation
  R(c) = f(c) / f_M(c) (Maxwellian at the species' own T_i and density);
- pdfs of the reduced speed and of one Cartesian component (unit variance), bin averages;
- the exact steady-state identities of section 9, with the collisional moments evaluated by an
  independent weak-form quadrature (forward collisions only).
"""
from dataclasses import dataclass

import numpy as np
from .dataset import COMPONENT_EDGES, SPEED_EDGES, TAIL_C
from .kernels.collision import weak_moments_pair
from .operators.quadrature import AngleRule, ImpactRule, PartnerRule
from .operators.resolution import pair_kick
from .physics import maxwellian_log


@dataclass
class Moments:
    density: float
    temperature: float
    a2: float
    a3: float
    v2: float      # <v^2>
    v4: float      # <v^4>


def moments(grid, u, mass: float) -> Moments:
    """Density, temperature and Sonine coefficients of the interpolant of ``u`` = log f."""
    d = grid.dim
    v, w = grid.quadrature()
    f = np.exp(grid.log_f(u, v))
    n = w @ f
    v2 = (w @ (f * v ** 2)) / n
    v4 = (w @ (f * v ** 4)) / n
    v6 = (w @ (f * v ** 6)) / n
    T = mass * v2 / d
    s2 = 2.0 * T / mass
    c4 = v4 / s2 ** 2 / (d * (d + 2) / 4.0)
    c6 = v6 / s2 ** 3 / (d * (d + 2) * (d + 4) / 8.0)
    return Moments(float(n), float(T), float(c4 - 1.0), float(-c6 + 3.0 * c4 - 2.0),
                   float(v2), float(v4))


def tails(grid, u, mass: float, mom: Moments, c=TAIL_C, depth: float = 1e-12):
    """phi(c), b(c), R(c) at reduced speeds ``c`` (NaN beyond the grid) and the reduced speed
    where f/f(0) first falls to ``depth`` (NaN if the grid does not reach it)."""
    s = np.sqrt(2.0 * mom.temperature / mass)
    v = np.asarray(c, float) * s
    inside = v <= grid.v_max
    l0 = grid.log_f(u, np.array([0.0]))[0]
    lf = grid.log_f(u, v)
    phi = l0 - lf
    dlf = grid.dlog_f(u, v)
    b = np.where(phi > 0, -dlf * v / np.where(phi > 0, phi, 1.0), np.nan)
    R = np.exp(lf - maxwellian_log(grid.dim, mom.density, mass, mom.temperature, v))
    for arr in (phi, b, R):
        arr[~inside] = np.nan
    vv = np.linspace(0.0, grid.v_max, 4 * grid.points + 1)
    ll = grid.log_f(u, vv) - l0
    target = np.log(depth)
    below = np.nonzero(ll <= target)[0]
    if below.size == 0:
        c_depth = np.nan
    else:
        k = below[0]
        if k == 0:
            c_depth = 0.0
        else:
            x0, x1, y0, y1 = vv[k - 1], vv[k], ll[k - 1], ll[k]
            c_depth = (x0 + (target - y0) * (x1 - x0) / (y1 - y0)) / s
    return phi, b, R, float(c_depth)


def depth_speed(grid, u, mass, temperature, depth):
    """Reduced speed where log(f/f(0)) reaches ln(depth), extrapolating beyond the grid with the
    interpolant's own tail rule (used to size the grid)."""
    s = np.sqrt(2.0 * temperature / mass)
    l0 = grid.log_f(u, np.array([0.0]))[0]
    vv = np.linspace(0.0, 4.0 * grid.v_max, 16 * grid.points + 1)
    ll = grid.log_f(u, vv) - l0
    below = np.nonzero(ll <= np.log(depth))[0]
    return float(vv[below[0]] / s) if below.size else np.inf


def _bin_average(fun, edges, per_bin=4):
    x, w = np.polynomial.legendre.leggauss(per_bin)
    lo, hi = edges[:-1, None], edges[1:, None]
    pts = lo + 0.5 * (hi - lo) * (x[None, :] + 1.0)
    vals = fun(pts.ravel()).reshape(pts.shape)
    return (0.5 * w[None, :] * vals).sum(1)


def speed_pdf(grid, u, mass, mom: Moments, edges=SPEED_EDGES):
    """Bin averages of the pdf of c = |v|/sqrt(2T/m): P(c) = omega_d v^(d-1) f(v) (dv/dc) / n."""
    from .grid.radial import sphere_area
    s = np.sqrt(2.0 * mom.temperature / mass)
    d = grid.dim

    def P(c):
        v = c * s
        return sphere_area(d) * v ** (d - 1) * np.exp(grid.log_f(u, v)) * s / mom.density

    return _bin_average(P, edges)


def component_pdf(grid, u, mass, mom: Moments, edges=COMPONENT_EDGES, points=48):
    """Bin averages of the pdf of one Cartesian component scaled to unit variance,
    x = v_x / sqrt(T/m): P(v_x) = int f d^(d-1) v_perp (Gauss-Legendre in the transverse speed
    up to the grid's end)."""
    s = np.sqrt(mom.temperature / mass)
    d = grid.dim
    y, wy = np.polynomial.legendre.leggauss(points)

    def P(x):
        vx = np.abs(x * s)
        out = np.zeros_like(vx)
        top = np.sqrt(np.maximum(grid.v_max ** 2 - vx ** 2, 0.0))
        for k in range(points):
            r = 0.5 * top * (y[k] + 1.0)
            jac = 0.5 * top * wy[k] * (2.0 if d == 2 else 2.0 * np.pi * r)
            out += jac * np.exp(grid.log_f(u, np.sqrt(vx ** 2 + r ** 2)))
        return out * s / mom.density

    return _bin_average(P, edges)


def collisional_moments(scene, grids, u, res):
    """sum_j int v^2 J_ij dv and sum_j int v^4 J_ij dv per species (weak form, forward
    collisions, independent of the gain quadrature), and their gross turnovers (sum of
    |psi(v') - psi(v)|). Returns an array (S, 4)."""
    S = scene.n_species
    d = scene.dimension
    out = np.zeros((S, 4))
    for i in range(S):
        vp, Wv = grids[i].quadrature(2)
        Fi = np.exp(grids[i].log_f(u[i], vp))
        for j in range(S):
            alpha = float(scene.restitution[i, j])
            mi, mj = scene.masses[i], scene.masses[j]
            mu_ji = mj / (mi + mj)
            rp = res.for_kick(pair_kick(alpha, mi, mj))
            partner = PartnerRule.panels(d, grids[j].thermal_speed,
                                         min(rp.partner_range, grids[j].c_max), rp.partner,
                                         split=vp)
            Fj = np.exp(grids[j].log_f(u[j], partner.w))
            angle = AngleRule.build(d, rp.angles)
            impact = ImpactRule.build(d, rp.impact, 1.0, azimuths=rp.azimuths)
            acc = np.zeros(4)
            weak_moments_pair(vp, Wv, Fi, partner.w, partner.W, Fj, angle.cos, angle.sin,
                              angle.W, impact.sx, impact.sy, impact.sz, impact.W,
                              (1.0 + alpha) * mu_ji, float(scene.sigma[i, j]) ** (d - 1), acc)
            out[i] += acc
    return out


def balance_residuals(scene, mom_list, coll):
    """Relative residuals of the exact steady-state identities (docs/physics.md#exact-identities):

        sum_j int v^2 J_ij = 2 beta_i n_i <v^2> - 2 d D_i n_i,
        sum_j int v^4 J_ij = 4 beta_i n_i <v^4> - 4 (d+2) D_i n_i <v^2>,

    each divided by the larger of its bath-injection term (2 d D_i n_i, resp.
    4 (d+2) D_i n_i <v^2>) and the gross collisional turnover of the same moment (with a weak
    bath or a trace species the collisions move far more energy than the bath injects, and the
    quadrature error scales with that turnover). Also returns the cooling rates
    zeta_i = -m_i sum_j int v^2 J_ij / (d n_i T_i)."""
    d = scene.dimension
    beta, D = scene.friction, scene.diffusion
    e_res, f_res, zeta = [], [], []
    for i, m in enumerate(mom_list):
        n = m.density
        rhs2 = 2 * beta[i] * n * m.v2 - 2 * d * D[i] * n
        rhs4 = 4 * beta[i] * n * m.v4 - 4 * (d + 2) * D[i] * n * m.v2
        e_res.append((coll[i, 0] - rhs2) / max(2 * d * D[i] * n, coll[i, 2]))
        f_res.append((coll[i, 1] - rhs4) / max(4 * (d + 2) * D[i] * n * m.v2, coll[i, 3]))
        zeta.append(-scene.masses[i] * coll[i, 0] / (d * n * m.temperature))
    return np.array(e_res), np.array(f_res), np.array(zeta)
