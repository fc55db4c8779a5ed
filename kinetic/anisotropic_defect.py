"""The Cartesian steady pipeline with a quadrature defect correction and its error budget
(``anisotropic.solve`` with a preset whose ``defect`` is set; docs/numerics.md#steady-solver).

Stages, grids M < N (the preset's ``points``, M = ``defect_points`` where set), the cheap
quadrature c (the preset's ``resolution``) and the accurate one a (``defect``),
``operators.cartesian_defect``:

1. M x M, cheap quadrature, Newton-Krylov to ``defect_tol`` (two-level preconditioner);
2. the defect d_M = R_a - R_c at that state (one call per quadrature on M x M);
3. M x M with R_c + d_M = 0 (the preconditioner kept), to ``defect_tol``: X_M;
4. the defect d_K on a third grid K < M (``defect_check``) at the state of 3 (one call per
   quadrature on K x K);
5. N x N with R_c + I d_M = 0 by preconditioned Richardson to ``tol`` (the coarse Jacobian of
   stage 1 kept, or formed again at the start with ``refresh_fine``): X_N, the result.

With ``defect_disc`` = r > 0 (``draft``) the defect of stage 5 is, inside the central disc of r
thermal speeds of N x N, the one measured on N x N itself at its start (the accurate quadrature
on the disc nodes only, ``operators.cartesian_disc``; one cheap call, reused as the iteration's
first residual, plus about half a call), and I d_M outside; the defect part below then counts
the outside only. With ``refined_source`` the refined quadrature's defect d'_Q (below) is added
to the source as well (off in the presets: carried from Q x Q it moved T_2x by -3e-5 of the
-7.5e-5 that the refined quadrature changes on 64 x 64).

With ``anderson`` = m > 0 stage 5 is the Anderson-accelerated Richardson iteration of depth m
(``solvers.anderson``), and with ``coarse_anderson`` stages 1 and 3 as well (Newton-Krylov
from its result where it stalls); with ``scalar_tol`` > 0 these iterations also stop once the
next correction would move no T_i,k by more than ``scalar_tol`` relative (drifts: that times
the thermal speed, a2: 10x), so that the iteration part below stays about that size. Measured
(``draft``, CPU s, operator calls of stages 1-5): paper_default 25 -> 19 calls, the bath
[1.5, 0.5] 36 -> 25 calls (64 x 64: 8 -> 6, of them one of the coarse 12 x 12 grid).

Error budget of every scalar X (the parts in the dataset's ``error_budget``), from the model
X_N = A_N + E_d, A_N the solution of the accurate quadrature on N x N and E_d the effect of
carrying the defect (d_N - I d_M, and the state at which d_M was taken):

- grid = |X_N - X_M|: the change between the two grids (X_M has the accurate quadrature up to
  the state dependence of d_M; conservative for a fourth-order grid error);
- defect = 2 |dX(-M^-1 (I d_M - I d_K))|: the first-order effect on X of the defect's change
  between the grids K and M, carried to N and propagated by the N x N preconditioner M ~ J
  (no operator call), taken as an estimate of d_N - I d_M (equal for a second-order grid
  dependence, an overestimate for a faster one); the factor 2 because |A_N - A_oo| <=
  |A_N - A_M| holds for A only, and X_N - X_M = A_N - A_M + E_d;
- quadrature = (10/9) |dX(-M^-1 I (d'_Q))|, d'_Q = R_a'^Q - R_a^Q the defect of the accurate
  quadrature a against its refinement a' (``anisotropic.refined``) on a Q x Q grid
  (``quadrature_points``, 16: 2 calls, ~0.8 s), at the state of 3; with quadrature_points = 0
  the earlier rule |X_M - X_M^c| / 9 (it overestimated the accurate quadrature's error about
  10x on paper_default and 20x on the bath [1.5, 0.5]: 4e-4 against 1.2e-5 in T_2, the latter
  measured by the refined defect on 64 x 64);
- iteration = |dX(-M^-1 R(u_N))| / (1 - rho): the next Richardson correction, rho the
  contraction of the max residual over the last Richardson iterations (~0.1 at 64 x 64,
  bounded to [0.1, 0.9]; after a Newton-Krylov fallback the Newton correction J^-1 R by
  GMRES to 10 % with rho = 0.5).

Options (``CartesianPreset``; off in ``draft``): ``defect_at_start`` measures d_M at the
start (the sizing state) instead of solving stage 1 (on the bath [1.5, 0.5] the 32 x 32 solve
with that defect stalls at a residual of 4e-2: the interpolated sizing state's tails make the
defect noise there); ``defect_extrapolation`` adds c (I d_M - I d_K), c = (1 - (M/N)^2) /
((M/K)^2 - 1), as a first-order correction of the scalars (measured against d_64 by the
64 x 64 preconditioner: the bath's carried-defect error in T_2 1.8e-4 -> 2.5e-5, but
paper_default's T_1 1.4e-5 -> 3.0e-5: the defect does not converge at second order there).

X_error = grid + defect + quadrature + iteration (a linear sum: the parts are bounds, not
independent random errors).

``defect_pipeline`` is longer than 80 lines because its five stages share the grids, the two
problems, the coarse preconditioner, the defects and the stage table; split into functions they
would pass about ten values back and forth.
"""
from __future__ import annotations

import time

import numpy as np

from .operators.cartesian_defect import carry_defect, quadrature_defect
from .operators.cartesian_disc import disc_defect
from .solvers.anderson import anderson_richardson, preconditioned_richardson
from .solvers.cartesian_two_level import TwoLevelProblem
from .solvers.newton_krylov import NKResult, Problem, newton_krylov

__all__ = ["defect_pipeline", "PARTS"]

#: the parts of the error budget, in the order of the module docstring
PARTS = ("grid", "defect", "quadrature", "iteration")


def _solution(an, scene, grids, r):
    return an.Solution(grids, r.u, r, [g.moments(ui, m) for g, ui, m
                                       in zip(grids, r.u, scene.masses)])


def _moved(an, scene, sol, M, vec):
    """The scalars of ``sol`` after ``vec`` (flattened, the residual's layout) is added to its
    residual, to first order: u -> u - M^-1 vec."""
    x = np.concatenate([u.ravel() for u in sol.u])
    du = M.matvec(np.asarray(vec, float))
    off = np.concatenate([[0], np.cumsum([u.size for u in sol.u])])
    u2 = [(x - du)[off[i]:off[i + 1]].reshape(u.shape) for i, u in enumerate(sol.u)]
    return an.scalars(scene, an.Solution(sol.grids, u2, sol.result, [
        g.moments(ui, m) for g, ui, m in zip(sol.grids, u2, scene.masses)]))


def _effect(an, scene, sol, M, vec):
    """|first-order change| of the scalars of ``sol`` under ``vec`` added to its residual."""
    a, b = an.scalars(scene, sol), _moved(an, scene, sol, M, vec)
    return {k: np.abs(b[k] - a[k]) for k in a}


def _newton_correction(problem, x, M):
    """(R(x), an operator standing in for M^-1 that maps R(x) to the Newton correction
    J^-1 R(x), J by finite differences, GMRES to 10 %)."""
    from scipy.sparse.linalg import LinearOperator

    from .solvers.newton_krylov import gmres_right

    R, _ = problem.residual(x)
    scale = 1e-7 * (1.0 + np.sqrt(np.mean(x * x)))

    def jv(v):
        nv = np.sqrt(np.mean(v * v))
        return np.zeros_like(v) if nv == 0 else (problem.residual(x + scale / nv * v)[0]
                                                 - R) / (scale / nv)
    delta, _ = gmres_right(LinearOperator((x.size, x.size), matvec=jv), R, M, 0.1)
    return R, LinearOperator((x.size, x.size), matvec=lambda r: delta)


def _small(an, scene, grids, tol):
    """``small(x, g)`` for ``anderson_richardson``: the correction g would move no per-axis
    temperature by more than ``tol`` relative, no drift by more than ``tol`` times the thermal
    speed and no a2 by more than 10 ``tol`` (None for tol = 0)."""
    if not tol:
        return None
    off = np.concatenate([[0], np.cumsum([g.points ** 2 for g in grids])])

    def moments(x):
        return [g.moments(x[off[i]:off[i + 1]].reshape(g.points, g.points), m)
                for i, (g, m) in enumerate(zip(grids, scene.masses))]

    def small(x, g):
        a, b = moments(x), moments(x + g)
        for ma, mb in zip(a, b):
            T = np.asarray(ma["temperature_axis"], float)
            if (np.max(np.abs(np.asarray(mb["temperature_axis"]) - T) / T) > tol
                    or np.max(np.abs(np.asarray(mb["drift"]) - np.asarray(ma["drift"]))
                              / np.sqrt(T.max())) > tol
                    or abs(mb["a2"] - ma["a2"]) > 10.0 * tol):
                return False
        return True
    return small


def _rule_floor(scal, tol):
    """The change of each scalar that the stopping rule of ``_small`` at ``tol`` allows."""
    T = np.asarray(scal["temperature_axis"], float)
    out = {k: tol * np.abs(np.asarray(scal[k], float)) for k in
           ("temperature", "temperature_axis", "temperature_ratio") if k in scal}
    out.update({"a2": np.full_like(np.asarray(scal["a2"], float), 10.0 * tol),
                "a3": np.full_like(np.asarray(scal["a3"], float), 10.0 * tol),
                "drift_velocity": tol * np.sqrt(T.max(axis=-1, keepdims=True)) * np.ones_like(T)})
    return out


def _solve_level(an, problem, u0, p, progress):
    """The M x M solve to ``defect_tol``: Newton-Krylov, or with ``coarse_anderson`` the
    Anderson-accelerated Richardson iteration (depth ``anderson``, at most ``max_richardson``
    iterations) and Newton-Krylov from its result where that did not converge."""
    if not (p.coarse_anderson and p.anderson > 0):
        return newton_krylov(problem, u0, tol=p.defect_tol, max_newton=30, progress=progress)
    ra = anderson_richardson(problem, u0, tol=p.defect_tol, max_iter=p.max_richardson,
                             depth=p.anderson, progress=progress,
                             small=_small(an, problem.scene, problem.grids, p.scalar_tol))
    if ra.converged:
        return ra
    rk = newton_krylov(problem, ra.u, tol=p.defect_tol, max_newton=30, progress=progress)
    rk.operator_calls += ra.operator_calls
    rk.newton_steps += ra.newton_steps
    return rk


def _defect_at(an, scene, drv, theta, drift, K, c_max, pair, state, grids_to):
    """The defect R_b - R_a of the quadrature pair (a, b) on a K x K grid at ``state`` (a
    Solution, transferred), carried to ``grids_to`` (one call per quadrature)."""
    ga, opa, fpa = an.build(scene, drv, theta, drift, K, c_max, pair[0])
    pb = Problem(scene, *an.build(scene, drv, theta, drift, K, c_max, pair[1]))
    d = quadrature_defect(pb, Problem(scene, ga, opa, fpa), an.transfer_start(state)(ga))
    return carry_defect(ga, d, grids_to)


def defect_pipeline(scene, drv, p, theta, drift, start, prog, timer=time.process_time):
    """Stages 1-5 and the error budget (module docstring) on grids centred at ``drift`` and
    scaled to ``theta`` (S, 2), from ``start`` (callable grid_list -> ln f). ``prog(stage)``
    returns a progress callable or None. Returns (solutions [X_M, X_N], best, errors, parts
    {part: {scalar: array}}, operator calls, stage table [(name, calls, CPU s)])."""
    from . import anisotropic_build as an

    M, N = int(p.defect_points or p.points[0]), int(p.points[1])
    if M >= N:
        raise ValueError(f"defect pipeline grids {M} and {N}: the first must be the coarser")
    K, Q = int(p.defect_check), int(p.quadrature_points)
    if p.defect_at_start and Q <= 0:
        raise ValueError("defect_at_start needs quadrature_points > 0 (no cheap-only solve to "
                         "compare with)")
    build = an.build
    cheap, accurate, c_max = p.resolution, p.defect, p.c_max
    coarse = build(scene, drv, theta, drift, p.coarse_points, c_max, cheap)
    stages, cat = [], np.concatenate

    def stage(name, calls, t0):
        stages.append((name, int(calls), timer() - t0))

    t = timer()
    grids, op, fps = build(scene, drv, theta, drift, M, c_max, cheap)
    pc = TwoLevelProblem(scene, grids, op, fps, coarse=coarse)
    pa = Problem(scene, *build(scene, drv, theta, drift, M, c_max, accurate))
    u0, sq, d0 = start(grids), None, None
    if p.defect_at_start:
        # stage 1 replaced: the defect at the start (the sizing state), solve with it
        d0 = cat([x.ravel() for x in quadrature_defect(pa, pc, u0)])
        stage(f"defect {M}^2 at the start", 2, t)
        t = timer()
    else:
        rq = _solve_level(an, pc, u0, p, prog(f"N={M} cheap"))
        stage(f"{M}^2 cheap", rq.operator_calls + pc.setup_calls, t)
        sq, u0 = _solution(an, scene, grids, rq), rq.u
        t = timer()
    if d0 is None:
        d = quadrature_defect(pa, pc, u0)
        stage(f"defect {M}^2", 2, t)
        t = timer()
        pc.source = cat([x.ravel() for x in d])
    else:
        pc.source = d0
    rm = _solve_level(an, pc, u0, p, prog(f"N={M} + defect"))
    stage(f"{M}^2 cheap + defect", rm.operator_calls + (pc.setup_calls if sq is None else 0), t)
    sm = _solution(an, scene, grids, rm)
    if d0 is not None:
        # the defect again at the solution (its state dependence: small, corrected to first
        # order in X_M below)
        t = timer()
        d = quadrature_defect(pa, pc, rm.u)
        stage(f"defect {M}^2", 2, t)
    t = timer()
    gn, opn, fpn = build(scene, drv, theta, drift, N, c_max, cheap)
    dn = carry_defect(grids, d, gn)
    dk = _defect_at(an, scene, drv, theta, drift, K, c_max, (cheap, accurate), sm, gn)
    # the defect's grid dependence extrapolated to N (second order in the spacing)
    ext = p.defect_extrapolation * (1.0 - (M / N) ** 2) / ((M / K) ** 2 - 1.0)
    step = [ext * (a - b) for a, b in zip(dn, dk)]
    # the defect part: the effect of the extrapolation step, without one of d_M - d_K
    change = step if ext != 0.0 else [a - b for a, b in zip(dn, dk)]
    stage(f"defect {K}^2", 2, t)
    dq = None
    if Q > 0:
        # the accurate quadrature's own error: its defect against the refined one on Q x Q
        t = timer()
        dq = _defect_at(an, scene, drv, theta, drift, Q, c_max, (accurate, an.refined(accurate)),
                        sm, gn)
        stage(f"refined defect {Q}^2", 2, t)
    t = timer()
    u0n, first = an.transfer_start(sm)(gn), None
    if p.defect_disc > 0:
        # the accurate quadrature on the central disc of N x N at the start (the solution of
        # stage 3 interpolated): there the defect measured on N x N itself, outside the
        # carried one; the cheap residual at the start is the Richardson solve's first
        dd, R0, aux0, masks = disc_defect(Problem(scene, gn, opn, fpn), accurate,
                                          p.defect_disc, u0n)
        dn = [np.where(m, a, b) for m, a, b in zip(masks, dd, dn)]
        change = [np.where(m, 0.0, c) for m, c in zip(masks, change)]
        stage(f"defect {N}^2 on the disc {p.defect_disc:g}", 2, t)
        t = timer()
    if p.refined_source and dq is not None:
        # the accurate quadrature's own defect (against the refined one, carried from Q x Q)
        # in the source too: the result has the refined quadrature to first order
        dn = [a + b for a, b in zip(dn, dq)]
    if p.defect_disc > 0:
        first = (R0 + cat([x.ravel() for x in dn]), aux0)
    pn = TwoLevelProblem(scene, gn, opn, fpn, source=dn, coarse=coarse,
                         K=None if p.refresh_fine else pc.K)
    seen, show, iterates = [], prog(f"N={N} + defect"), []

    def record(k, r):
        seen.append(r)
        if show is not None:
            show(k, r)
    if p.anderson > 0:
        inner = _small(an, scene, gn, p.scalar_tol)

        def small(x, g):
            # the scalars of every iterate: the last Anderson step's change enters the
            # iteration part (its last correction alone can miss the remaining error)
            iterates.append(an.scalars(scene, _solution(an, scene, gn, NKResult(
                pn.split(x), True, 0.0, 0, 0, 0, ""))))
            return inner is not None and inner(x, g)
        rn = anderson_richardson(pn, u0n, tol=p.tol, max_iter=p.max_richardson,
                                 depth=p.anderson, progress=record, small=small, first=first)
    else:
        rn = preconditioned_richardson(pn, u0n, tol=p.tol, max_iter=p.max_richardson,
                                       progress=record)
    rich_calls = rn.operator_calls
    # contraction of the last iterations (max residuals), bounded to [0.1, 0.9]; 0.5 after
    # one iteration or a Newton fallback
    rho = float(np.clip(max(b / a for a, b in zip(seen[-3:-1], seen[-2:])) if len(seen) > 1
                        else 0.5, 0.1, 0.9))
    Mn = pn.preconditioner(None, None, 0.0)       # the frozen one of the Richardson solve
    last, nk_calls, Mi = rn.last_residual, 0, Mn
    if not rn.converged:
        # Richardson stalled (its residual grew, so M^-1 R is no error estimate either):
        # Newton-Krylov from its last state, and for the iteration part the Newton correction
        # J^-1 R there (GMRES to 10 %; a few calls)
        rk = newton_krylov(pn, rn.u, tol=p.tol, max_newton=10, progress=prog(f"N={N} Newton"))
        rk.newton_steps += rn.newton_steps
        calls0 = pn.op.calls
        x = np.concatenate([u.ravel() for u in rk.u])
        last, Mi = _newton_correction(pn, x, Mn)
        rn, nk_calls, rho = rk, rk.operator_calls + pn.op.calls - calls0, 0.5
    stage(f"{N}^2 cheap + defect", rich_calls + nk_calls + pn.setup_calls, t)
    sn = _solution(an, scene, gn, rn)
    scal_m, scal_n = an.scalars(scene, sm), an.scalars(scene, sn)
    # stopped on the observables: the next correction is bounded by the stopping rule only
    # where it was computed, so the iteration part is at least that rule's tolerance
    floor = {} if not (p.scalar_tol and rn.residual >= p.tol) else _rule_floor(scal_n,
                                                                               p.scalar_tol)
    if ext != 0.0:
        # the extrapolated part of the defect as a first-order correction of the scalars (as
        # a source it makes the 64 x 64 equations stall: the difference of the two coarse
        # defects is noise in the far tails)
        scal_n = _moved(an, scene, sn, Mn, cat([x.ravel() for x in step]))
    if d0 is not None:
        # X_M with the defect at its own state: the first-order effect of d - d0
        moved = _moved(an, scene, sn, Mn, cat([x.ravel() for x in carry_defect(
            grids, [a - b for a, b in zip(d, pc.split(d0))], gn)]))
        scal_m = {k: v + moved[k] - scal_n[k] for k, v in scal_m.items()}
    if dq is None:
        sc_q = an.scalars(scene, sq)
        quad = {k: np.abs(scal_m[k] - sc_q[k]) / 9.0 for k in scal_n}
    else:
        quad = {k: v * 10.0 / 9.0 for k, v in
                _effect(an, scene, sn, Mn, cat([x.ravel() for x in dq])).items()}
    parts = {
        "grid": {k: np.abs(scal_n[k] - scal_m[k]) for k in scal_n},
        "defect": {k: p.defect_factor * v for k, v in
                   _effect(an, scene, sn, Mn, cat([x.ravel() for x in change])).items()},
        "quadrature": quad,
        "iteration": {k: np.maximum(v, floor.get(k, 0.0)) / (1.0 - rho) for k, v in
                      _effect(an, scene, sn, Mi, last).items()},
    }
    if rn.converged and len(iterates) > 1 and nk_calls == 0:
        parts["iteration"] = {k: np.maximum(v, np.abs(iterates[-1][k] - iterates[-2][k]))
                              for k, v in parts["iteration"].items()}
    err = {k: sum(parts[q][k] for q in PARTS) for k in scal_n}
    calls = sum(s[1] for s in stages)
    return [sm, sn], scal_n, err, parts, calls, stages
