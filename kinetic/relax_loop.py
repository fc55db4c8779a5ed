"""The integration loop of the relaxation (kinetic.relaxation): segments of BDF on fixed grids
(kinetic.relax_bdf.RelaxBDF, scipy's BDF with a one-correction Newton), driven step by step,
with the exact Jacobian.

- The first segments (the filling of cold tails, ``RelaxPreset.fill_time`` collision times or up
  to the first regrid by temperature) integrate f at the filling nodes and ln f elsewhere
  (kinetic.relax_vars); later ones ln f everywhere.
- Output times are interpolated with the BDF's dense output.
- A regrid (kinetic.relaxation._regrid_reason) ends a segment; the next starts on the new grids.
- Driven scenes end with the linear tail (kinetic.relax_tail) once its remainder bound is
  below the tolerance: every later output time from one matrix exponential, on grids sized by
  its steady state as the steady solver sizes them (``RelaxPreset.tail_resize``), so that the
  end does not depend on when the last regrid happened.

``integrate`` is longer than 80 lines because its segment loop (steps, outputs, early stop,
linear tail, regrids) shares one set of bookkeeping; split, it would pass a dozen values back
and forth.
"""
from __future__ import annotations

import time

import numpy as np

from .dataset import STATUS_FAILED, STATUS_NOT_CONVERGED, STATUS_OK
from .relax_bdf import RelaxBDF
from .relax_rate import KineticRate
from .relax_start import start_state
from .relax_state import (_atol, _initial_y, _record, _regrid, _regrid_reason, move_state,
                          sized_grids)
from .relax_tail import linear_tail
from .relax_vars import MixedRate, filling_nodes

__all__ = ["integrate"]

#: first step after a regrid, in units of the last step before it, when the segment before
#: it took more than RESTART_MIN_STEPS steps
RESTART_STEP = 0.02
RESTART_MIN_STEPS = 5


def _new_solver(scene, rate, y, t, t_end, h, p, mixed):
    """A BDF on the segment that starts at (t, y): the unknowns z of kinetic.relax_vars (f at
    the filling nodes while ``mixed``, ln f elsewhere), their tolerances, the first step."""
    atol_y = _atol(scene, rate, y, p)
    r = rate(t, y) if (mixed or h is None) else None
    F = filling_nodes(rate, y, r) if mixed else np.zeros(y.size, bool)
    mr = MixedRate(rate, F)
    if h is None:   # scipy's first-step estimate underflows with rates of 1e40
        L = ~F
        h = min(0.01 * t_end, 0.1 * float(np.min(atol_y[L] / (np.abs(r[L]) + 1e-300))))
    z = mr.to_z(y)
    solver = RelaxBDF(mr, t, z, t_end, rtol=1e-12, atol=mr.atol(atol_y, z),
                      jac_with_rhs=mr.jac_with_rhs, first_step=min(h, t_end - t),
                      vectorized=False, lu_scale=mr.lu_scale if mr.any and rate.comoving else None)
    solver.atol = mr.atol(atol_y, z, solver.D[1])
    return mr, solver


def _dense_y(mr, solver, z_old, tt):
    """ln f at time tt inside the last step (f on F kept positive: the dense polynomial of a
    node filled from the floor may dip below zero between the step's ends)."""
    z = solver.dense_output()(tt)
    if mr.any:
        floor = 0.5 * np.minimum(z_old, solver.y)
        z[mr.F] = np.where(z[mr.F] > 0.0, z[mr.F], floor[mr.F])
    return mr.to_y(z)


def _follow_tail(scene, rate, tail, t_end, times, records, progress, stats):
    """Records at the output ``times`` from the linear tail, and its state at ``t_end``."""
    times = np.append(times, t_end) if (times.size == 0 or times[-1] < t_end) else times
    for (yt, rt), tt in zip(tail.states(times), times):
        records.append(_record(scene, rate, yt, float(tt), rhs=rt))
        if progress is not None:
            progress(float(tt), t_end, records[-1].temperature)
    stats["tail"] = {"t": tail.t0, "newton_steps": tail.newton_steps,
                     "operator_calls": tail.operator_calls, "slowest_rate": tail.slowest_rate,
                     "error_estimate": tail.error_estimate}
    return float(t_end), yt


#: relative change of a grid's scale temperature or reach above which the linear tail moves to
#: the grids sized by its steady state (_tail_on_steady_grids)
RESIZE_TOL = 1e-3


def _tail_on_steady_grids(scene, rate, y, t, tail, theta, c_max, p):
    """The linear tail on grids sized as the steady solver sizes them, by the steady state
    itself (scale temperature T_i*, reach 1.05 x its depth speed): (tail, rate, y, operator
    calls, (theta, c_max) or None where the grids were kept).

    Without this the relaxation ends on the grids of its last regrid, sized by a state that was
    still relaxing, and its end moves with the regrid path (paper_default at standard against
    the fine preset: 5e-5 to 3.5e-4 in T_i between paths of 8 and 7 regrids). The new grids'
    tail starts from the current state interpolated onto them; where it is not accepted the
    old one is kept."""
    grids, th, cm = sized_grids(scene, rate, tail.y_star, p)
    change = max(np.max(np.abs(th / theta - 1)), np.max(np.abs(cm / c_max - 1)))
    if change <= RESIZE_TOL:
        return tail, rate, y, 0, None
    new_rate = KineticRate(scene, grids, p.resolution, rate.comoving)
    y_new = move_state(rate, grids, y)
    new_tail, calls, _ = linear_tail(new_rate, y_new, t, _atol(scene, new_rate, y_new, p))
    calls += new_rate.evals
    new_rate.evals = new_rate.jacs = 0
    if new_tail is None:
        return tail, rate, y, calls, None
    return new_tail, new_rate, y_new, calls, (th, cm)


def integrate(scene, t_end, out_times, p, preset_name, progress, initial, steady_tol):
    """The relaxation of kinetic.relaxation.relax (arguments checked there); the dataset."""
    t_wall = time.perf_counter()
    comoving = not scene.bath.driven
    start = start_state(scene, initial, p.tail_depth)
    grids, theta, c_max, y = _initial_y(scene, start, p, comoving)
    rate = KineticRate(scene, grids, p.resolution, comoving)
    records, stats = [], {"steps": 0, "evals": 0, "jacs": 0, "regrids": 0, "diag_evals": 0,
                          "regrid_log": []}
    t, h, k_out = 0.0, None, 0
    status, message = STATUS_OK, ""

    def take(rt, yt, tt):
        records.append(_record(scene, rt, yt, tt))
        stats["diag_evals"] += 1

    try:
        if out_times[0] == 0.0:
            take(rate, y, 0.0)
            k_out = 1
        mixed, tail, tail_next = True, None, p.tail_threshold
        rate(0.0, y)
        t_fill = p.fill_time / min(float(np.min(nu)) for nu in rate.nu)
        while t < t_end:
            mixed = mixed and t < t_fill
            mr, solver = _new_solver(scene, rate, y, t, t_end, h, p, mixed)
            reason, done_early, seg_steps = None, False, 0
            while solver.status == "running":
                z_old, y_old, t_old = solver.y.copy(), y, solver.t
                msg = solver.step()
                if solver.status == "failed":
                    raise RuntimeError(msg or "step failed")
                if not mr.positive(solver.y):
                    # a step that would accept f <= 0: the segment again from its last state,
                    # in ln f everywhere
                    y, t, h, mixed, reason = y_old, t_old, 0.25 * solver.step_size, False, "f"
                    break
                stats["steps"] += 1
                t, h = solver.t, solver.step_size
                y = mr.to_y(solver.y)
                while k_out < out_times.size and out_times[k_out] <= t:
                    take(rate, _dense_y(mr, solver, z_old, out_times[k_out]),
                         float(out_times[k_out]))
                    k_out += 1
                if progress is not None:
                    progress(t, t_end, records[-1].temperature if records else start.temperature)
                if steady_tol is not None and rate.nu is not None:
                    dy = rate.split((y - y_old) / (t - t_old))
                    if max(np.max(np.abs(a) / b) for a, b in zip(dy, rate.nu)) < steady_tol:
                        done_early = True
                        break
                seg_steps += 1
                # at least 3 steps on a grid (a flat floor-level tail must not thrash)
                reason = (_regrid_reason(scene, rate, y, theta, c_max, p) if seg_steps >= 3
                          else None)
                if reason is not None or (mixed and t >= t_fill):
                    break
                if tail_next and not mr.any and seg_steps >= 3 and not rate.comoving:
                    q = max(np.max(np.abs(a) / b) for a, b in
                            zip(rate.split(solver.D[1] / solver.h_abs), rate.nu))
                    if q < tail_next:
                        tail, calls, err = linear_tail(rate, y, t, _atol(scene, rate, y, p))
                        stats["evals"] += calls
                        stats["jacs"] += calls
                        if tail is not None and p.tail_resize:
                            stats["evals"] += rate.evals
                            stats["jacs"] += rate.jacs
                            rate.evals = rate.jacs = 0
                            tail, rate, y, calls, sized = _tail_on_steady_grids(
                                scene, rate, y, t, tail, theta, c_max, p)
                            stats["evals"] += calls
                            stats["jacs"] += calls
                            if sized is not None:
                                theta, c_max = sized
                                stats["regrids"] += 1
                                stats["regrid_log"].append([float(t), "grids of the steady state"])
                        # the remainder falls as q^2: the next try where it should pass
                        tail_next = q * (float(np.clip(np.sqrt(0.2 / err), 0.05, 0.5))
                                         if err and np.isfinite(err) else 0.25)
                        if tail is not None:
                            break
                solver.atol = mr.atol(_atol(scene, rate, y, p), solver.y)
            stats["evals"] += rate.evals
            stats["jacs"] += rate.jacs
            rate.evals = rate.jacs = 0
            if done_early:
                message = f"steady: max |d ln f/dt| / nu < {steady_tol:g} at t = {t:.6g}"
                break
            if tail is not None:
                t, y = _follow_tail(scene, rate, tail, t_end, out_times[k_out:], records,
                                    progress, stats)
                break
            if reason is not None and reason != "f" and t < t_end:
                mixed = mixed and "left the grid's scale" not in reason
                grids, theta, c_max, y = _regrid(scene, rate, y, p)
                rate = KineticRate(scene, grids, p.resolution, comoving)
                stats["regrids"] += 1
                stats["regrid_log"].append([float(t), reason])
                # the new segment starts at order 1: its step is that of order 1 for the error
                # the last step (up to order 5) made, about RESTART_STEP of it (measured on
                # paper_default: 3 rejected first steps, 12 evaluations, with the old step);
                # not after a segment of only a few steps (still at low order, and regrids in
                # a row would shrink the step geometrically: a quick mixture stalled at
                # t = 0.28 after 1648 regrids)
                if seg_steps > RESTART_MIN_STEPS:
                    h = RESTART_STEP * h
        if not records or records[-1].t < t:
            take(rate, y, float(t))
    except KeyboardInterrupt:
        status, message = STATUS_NOT_CONVERGED, f"interrupted at t = {t:.6g} of {t_end:g}"
        if not records or records[-1].t < t:
            take(rate, y, float(t))
    except (RuntimeError, np.linalg.LinAlgError, FloatingPointError) as exc:
        status, message = STATUS_FAILED, f"integration failed at t = {t:.6g}: {exc}"
        if not records:
            take(rate, y, float(t))
    stats["evals"] += rate.evals
    stats["jacs"] += rate.jacs
    if not message:
        message = f"reached t = {t:.6g}"
    from .relax_dataset import build_dataset
    return build_dataset(scene, rate, y, records, stats, status, message, p, preset_name,
                         time.perf_counter() - t_wall)
