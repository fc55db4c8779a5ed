"""Exact per-axis moment identities of a Cartesian (d = 2) steady state, checked by an
independent weak-form double sum (docs/physics.md#exact-identities, docs/physics.md#anisotropy).
"""
import numpy as np

from ..kernels.cartesian import weak_moments_pair
from ..physics import angular_b


def balance_residuals(scene, drv, grids, u):
    """Exact per-axis moment identities of a steady state (``drv``: ``anisotropic.Driving``) (docs/physics.md#exact-identities and docs/physics.md#anisotropy analogues):

        momentum:  sum_j int m v_k J_ij + n_i (F_k - m beta <v_k>) = 0,
        energy:    sum_j int v_k^2 J_ij + n_i (2 D_k - 2 beta <v_k^2> + 2 a_k <v_k>) = 0,

    the collisional moments from an independent weak-form double sum over the nodes
    (``kernels.cartesian.weak_moments_pair``), the rest from the same f's moments. Returns
    (momentum residual, energy residual), each (S, 2); the energy residual relative to the
    larger of the bath injection 2 n_i D_k and the collisional turnover (sum over pairs of
    |moment|), the momentum residual relative to n_i beta_i <v_k^2>^(1/2) + |collisional|."""
    S = scene.n_species
    m = scene.masses
    b3, b5 = angular_b(3, 2), angular_b(5, 2)
    c4 = b3 - b5
    a4 = b5 - c4
    pts = []
    for g, ui in zip(grids, u):
        X, Y = g.mesh
        pts.append((X.ravel().copy(), Y.ravel().copy(), (g.weight * np.exp(ui)).ravel()))
    mom_res = np.zeros((S, 2))
    en_res = np.zeros((S, 2))
    for i in range(S):
        coll = np.zeros(4)
        gross = np.zeros(4)
        for j in range(S):
            alpha = scene.restitution[i, j]
            kf = (1.0 + alpha) * m[j] / (m[i] + m[j])
            out = np.zeros((pts[i][0].size, 4))
            weak_moments_pair(*pts[i], *pts[j], kf, b3, a4, c4, out)
            out *= scene.sigma[i, j]
            coll += out.sum(0)
            gross += np.abs(out).sum(0)
        X, Y, Wf = pts[i]
        n = Wf.sum()
        v1 = np.array([Wf @ X, Wf @ Y]) / n
        v2 = np.array([Wf @ (X * X), Wf @ (Y * Y)]) / n
        bath_m = n * (drv.accel[i] - drv.friction[i] * v1)
        bath_e = n * (2 * drv.diffusion[i] - 2 * drv.friction[i] * v2 + 2 * drv.accel[i] * v1)
        ref_m = n * np.sqrt(v2) * drv.friction[i] + np.abs(coll[:2]) + 1e-300
        ref_e = np.maximum(2.0 * n * drv.diffusion[i], gross[2:]) + 1e-300
        mom_res[i] = (coll[:2] + bath_m) / ref_m
        en_res[i] = (coll[2:] + bath_e) / ref_e
    return mom_res, en_res
