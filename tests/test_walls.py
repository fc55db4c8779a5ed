"""Wall and gravity kernels of the walled box (dsmc_check.spatial.walls; docs/spatial.md#vertical-box).

Exact flight and wall-collision times against closed forms and a brute-force dense scan, the wall
laws' distributions, the energy bookkeeping, and the collisionless equilibria (barometric law with
the mass-aware thermal wall; temperature m_i T_w with the printed mass-blind wall).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, stats


from dsmc_check.spatial import walls as W  # noqa: E402

def _gap(s, t, y, vy, g, amp, om):
    return y + vy * s - 0.5 * g * s * s - amp * (1.0 + np.sin(om * (t + s)))


def _dense_first_root(t, y, vy, g, amp, om, h, n=200_001):
    """First crossing of the gap by a dense scan plus brentq on the bracketing cell."""
    s = np.linspace(0.0, h, n)
    f = _gap(s, t, y, vy, g, amp, om)
    neg = np.nonzero(f <= 0.0)[0]
    if neg.size == 0:
        return math.inf
    k = neg[0]
    if k == 0:
        return 0.0
    return optimize.brentq(_gap, s[k - 1], s[k], args=(t, y, vy, g, amp, om), xtol=1e-14)


def test_flat_wall_times_closed_form():
    rng = np.random.default_rng(1)
    for _ in range(300):
        y = rng.uniform(0, 10)
        vy = rng.normal(0, 5)
        g = rng.choice([0.0, 1.0, 3.0])
        ly = y + rng.uniform(0.0, 5.0)
        tf = W.floor_time(y, vy, g)
        if g > 0 or vy < 0:
            assert tf >= 0
            assert abs(y + vy * tf - 0.5 * g * tf * tf) < 1e-9 * (1 + abs(vy) * tf)
            # it is the first root: the parabola is positive before it
            ss = np.linspace(0, tf, 50)[1:-1]
            assert np.all(y + vy * ss - 0.5 * g * ss * ss > -1e-12)
        else:
            assert tf == math.inf
        tc = W.ceiling_time(y, vy, g, ly)
        if tc < math.inf:
            assert abs(y + vy * tc - 0.5 * g * tc * tc - ly) < 1e-9 * (1 + ly)
        else:
            top = y + vy * vy / (2 * g) if (g > 0 and vy > 0) else (y if vy <= 0 else math.inf)
            assert top < ly + 1e-12
    # the cancellation-free form for a grazing drop: tiny y, large upward speed
    assert W.floor_time(1e-14, 10.0, 1.0) == pytest.approx(20.0, rel=1e-15)
    assert W.floor_time(1e-14, -10.0, 1.0) == pytest.approx(1e-15, rel=1e-9)


@pytest.mark.parametrize("om", [0.5, 2.0, 7.0])
def test_harmonic_crossing_matches_dense_scan(om):
    """First crossing of a parabola with A sin(omega t): conservative advancement against a dense
    scan (200k points) refined by brentq; no earlier crossing is missed, time error < 1e-8."""
    rng = np.random.default_rng(int(om * 10))
    amp, g, h = 1.0, 1.0, 1.5
    hits = 0
    for _ in range(150):
        t = rng.uniform(0, 20)
        yw = amp * (1.0 + math.sin(om * t))
        y = yw + rng.exponential(0.5)
        vy = rng.normal(0, 2)
        s, flag = W.harmonic_time(t, y, vy, g, amp, om, h)
        ref = _dense_first_root(t, y, vy, g, amp, om, h)
        if ref == math.inf:
            assert s == math.inf
            continue
        hits += 1
        assert flag == 0
        # near-grazing contacts are where a dense scan and the root finder may legitimately
        # differ by the tolerance on the gap; a transversal root must agree to 1e-8 in time
        fp = vy - g * ref - amp * om * math.cos(om * (t + ref))
        tol = 1e-8 if abs(fp) > 1e-3 else 1e-4
        assert abs(s - ref) < tol, (t, y, vy, s, ref)
    assert hits > 20


def test_harmonic_grazing_not_skipped():
    """A parabola that dips below the wall for a very short time is caught (no root skipped)."""
    amp, om, g = 1.0, 3.0, 1.0
    t = 0.0
    # particle tangent to the wall top at s0, then lowered by 1e-6: a shallow crossing pair
    s0 = math.pi / (2 * om)
    vy = g * s0
    y = 2 * amp - 1e-6 - vy * s0 + 0.5 * g * s0 * s0
    s, _ = W.harmonic_time(t, y, vy, g, amp, om, 2 * s0)
    ref = _dense_first_root(t, y, vy, g, amp, om, 2 * s0, n=2_000_001)
    assert ref < math.inf and abs(s - ref) < 1e-5


def _gas(n_per, masses, box, temps, seed, ymin=0.0):
    rng = np.random.default_rng(seed)
    ns = len(masses)
    d = len(box)
    offsets = np.arange(ns + 1, dtype=np.int64) * n_per
    sp = np.repeat(np.arange(ns, dtype=np.int64), n_per)
    pos = np.empty((ns * n_per, d))
    vel = np.empty((ns * n_per, d))
    for i in range(ns):
        sl = slice(offsets[i], offsets[i + 1])
        for c in range(d):
            pos[sl, c] = rng.uniform(0, box[c], n_per)
            vel[sl, c] = rng.normal(0, math.sqrt(temps[i] / masses[i]), n_per)
        pos[sl, d - 1] = rng.uniform(ymin, box[d - 1], n_per)
    return pos, vel, sp


def _spp(masses):
    spp = np.zeros((len(masses), 4))
    spp[:, 0] = masses
    return spp


def _run(pos, vel, sp, masses, box, steps, dt, g, kind, tw=1.0, amp=0.0, om=0.0,
         aw=1.0, seed=3, sample=None, t0=0.0):
    """Stream ``steps`` flights of ``dt``; returns ``(t, acc, wp)``."""
    keys = np.random.SeedSequence(seed).generate_state(steps, dtype=np.uint64)
    acc = np.zeros((len(masses), 4))
    wp = W.wall_params(kind, g, tw, amp, om, aw)
    spp = _spp(np.asarray(masses, dtype=np.float64))
    box = np.asarray(box, dtype=np.float64)
    t = t0
    for k in range(steps):
        W.stream_walls(pos, vel, sp, dt, t, box, spp, wp, keys[k], acc)
        t += dt
        if sample is not None:
            sample(k, t, pos, vel)
    return t, acc, wp


def _energy(pos, vel, sp, masses, g):
    out = np.zeros(len(masses))
    W.mechanical_energy(pos, vel, sp, _spp(np.asarray(masses, dtype=np.float64)), g, out)
    return out


def test_parabola_exact_between_walls():
    """Free flight over many steps equals the single exact parabola (no walls met)."""
    pos = np.array([[0.3, 5.0]])
    vel = np.array([[1.0, 2.0]])
    sp = np.zeros(1, dtype=np.int64)
    t, *_ = _run(pos, vel, sp, [1.0], [10.0, 100.0], 37, 0.1, 1.5, W.BOTTOM_THERMAL)
    assert pos[0, 1] == pytest.approx(5.0 + 2.0 * t - 0.75 * t * t, abs=1e-12)
    assert vel[0, 1] == pytest.approx(2.0 - 1.5 * t, abs=1e-12)
    assert pos[0, 0] == pytest.approx((0.3 + t) % 10.0, abs=1e-12)


def test_elastic_walls_conserve_energy_and_stay_inside():
    """A static (A = 0) elastic harmonic floor and the elastic top: the mechanical energy
    m v^2/2 + m g y of every particle is conserved to rounding, nobody leaves the box."""
    masses = [0.5, 2.0]
    box = [5.0, 4.0]
    pos, vel, sp = _gas(200, masses, box, [3.0, 3.0], 5)
    e0 = _energy(pos, vel, sp, masses, 1.0)
    t, acc, wp = _run(pos, vel, sp, masses, box, 400, 0.05, 1.0, W.BOTTOM_HARMONIC,
                      amp=0.0, om=1.0, aw=1.0)
    e1 = _energy(pos, vel, sp, masses, 1.0)
    assert np.all(acc[:, 2] > 100)
    np.testing.assert_allclose(e1, e0, rtol=1e-10)
    assert np.all(acc[:, 1] == 0.0)
    assert W.check_inside(pos, t, np.array(box), wp, 0.0) == 0
    assert wp[W.WP_FLAGS] == 0 and wp[W.WP_FLAGS + 1] == 0


@pytest.mark.parametrize("kind", [W.BOTTOM_THERMAL, W.BOTTOM_HARMONIC])
def test_wall_energy_and_impulse_bookkeeping(kind):
    """The energy injected by the bottom wall equals the change of the total mechanical energy;
    the impulse it gives equals the momentum change plus the weight's impulse (top wall off:
    nobody reaches the top)."""
    masses = [0.5, 2.0]
    box = [5.0, 1e4]
    pos, vel, sp = _gas(300, masses, box, [2.0, 2.0], 7, ymin=1.0)
    pos[:, 1] = np.minimum(pos[:, 1], 5.0)
    e0 = _energy(pos, vel, sp, masses, 1.0)
    p0 = np.array([(np.asarray(masses)[sp] * vel[:, 1])[sp == i].sum() for i in range(2)])
    t, acc, wp = _run(pos, vel, sp, masses, box, 300, 0.05, 1.0, kind, tw=5.0, amp=0.5,
                      om=3.0, aw=0.8)
    e1 = _energy(pos, vel, sp, masses, 1.0)
    p1 = np.array([(np.asarray(masses)[sp] * vel[:, 1])[sp == i].sum() for i in range(2)])
    assert np.all(acc[:, 2] > 50)
    assert pos[:, 1].max() < 200.0
    np.testing.assert_allclose(e1 - e0, acc[:, 1], rtol=1e-9, atol=1e-9 * np.abs(e0).max())
    weight = np.array([masses[i] * 1.0 * 300 * t for i in range(2)])
    np.testing.assert_allclose(p1 - p0, acc[:, 3] - weight, rtol=1e-9, atol=1e-8 * weight.max())
    assert W.check_inside(pos, t, np.array(box), wp, 0.0) == 0


def test_thermal_wall_law_distribution():
    """Re-emitted velocities: v_y flux-weighted (Rayleigh, scale sqrt(T_w/m)), v_x Gaussian with
    variance T_w/m (mass-aware) or T_w (mass-blind, the printed law)."""
    for kind, m, var in [(W.BOTTOM_THERMAL, 2.0, 10.0), (W.BOTTOM_THERMAL_MASS_BLIND, 2.0, 20.0)]:
        n = 20000
        # every particle just above the floor falling: one wall hit each in the step;
        # g = 0 and a tiny step, so the velocity leaving the wall is the one recorded
        pos = np.column_stack([np.zeros(n), np.full(n, 1e-9)])
        vel = np.column_stack([np.zeros(n), np.full(n, -1.0)])
        sp = np.zeros(n, dtype=np.int64)
        t, acc, wp = _run(pos, vel, sp, [m], [1.0, 1e6], 1, 1e-6, 0.0, kind, tw=20.0,
                          seed=11)
        assert acc[0, 2] == n
        sd = math.sqrt(var)
        assert stats.kstest(vel[:, 0] / sd, "norm").pvalue > 1e-3
        assert stats.kstest(vel[:, 1] / sd, "rayleigh").pvalue > 1e-3
        de = 0.5 * m * ((vel ** 2).sum(axis=1) - 1.0).sum()
        assert acc[0, 1] == pytest.approx(de, rel=1e-12)


def _profile_run(masses, kind, tw, seed, n_per=3000, steps=1500, box=(4.0, 12.0), g=1.0):
    """Collisionless gas between a thermal floor and the elastic top: histograms of y and
    m <v_x^2>, m <v_y^2> per species after a transient."""
    pos, vel, sp = _gas(n_per, masses, box, [tw, tw], seed)
    edges = np.linspace(0, box[1], 13)
    ns = len(masses)
    cnt = np.zeros((ns, 12))
    sx = np.zeros(ns)
    sy = np.zeros(ns)
    ntot = np.zeros(ns)

    def sample(k, t, p, v):
        if k < steps // 3 or k % 5:
            return
        for i in range(ns):
            sel = sp == i
            cnt[i] += np.histogram(p[sel, 1], edges)[0]
            sx[i] += (v[sel, 0] ** 2).sum()
            sy[i] += (v[sel, 1] ** 2).sum()
            ntot[i] += sel.sum()

    _run(pos, vel, sp, masses, list(box), steps, 0.05, g, kind, tw=tw, seed=seed,
         sample=sample)
    m = np.asarray(masses)
    return edges, cnt, m * sx / ntot, m * sy / ntot


def _barometric(edges, lam, ly):
    """Bin probabilities of the density exp(-y/lam) normalised on [0, ly]."""
    cdf = (1 - np.exp(-edges / lam)) / (1 - np.exp(-ly / lam))
    return np.diff(cdf)


def test_collisionless_barometric_mass_aware_and_mass_blind():
    """No collisions: the mass-aware thermal wall gives n_i ~ exp(-m_i g y / T_w) and T_i = T_w;
    the printed mass-blind wall gives T_i = m_i T_w and n_i ~ exp(-g y / T_w) for every mass."""
    masses = np.array([0.5, 2.0])
    tw = 4.0
    for kind, temp, lam in [(W.BOTTOM_THERMAL, [tw, tw], tw / masses),
                            (W.BOTTOM_THERMAL_MASS_BLIND, masses * tw, [tw, tw])]:
        edges, cnt, tx, ty = _profile_run(masses, kind, tw, 21)
        for i in range(2):
            p = _barometric(edges, lam[i], edges[-1])
            frac = cnt[i] / cnt[i].sum()
            # statistical error: samples are correlated over ~ a flight time; use a generous
            # 3% of the bin probability plus an absolute floor
            np.testing.assert_allclose(frac, p, rtol=0.05, atol=2e-3)
            assert tx[i] == pytest.approx(temp[i], rel=0.03)
            assert ty[i] == pytest.approx(temp[i], rel=0.03)


def test_harmonic_elastic_tiny_amplitude_no_net_energy():
    """alpha_w = 1 and A -> 0: the vibrating floor injects no net energy (it is elastic and at
    rest in the limit); the injected energy per wall collision is far below k T."""
    masses = [0.5, 2.0]
    box = [4.0, 10.0]
    pos, vel, sp = _gas(1000, masses, box, [2.0, 2.0], 9, ymin=0.01)
    t, acc, wp = _run(pos, vel, sp, masses, box, 1000, 0.05, 1.0, W.BOTTOM_HARMONIC,
                      amp=1e-3, om=2.0, aw=1.0)
    per_hit = acc[:, 1].sum() / acc[:, 2].sum()
    assert acc[:, 2].sum() > 10000
    assert abs(per_hit) < 2e-3 * 2.0
    assert W.check_inside(pos, t, np.array(box), wp, 0.0) == 0


def test_harmonic_inelastic_wall_law():
    """One collision with the moving wall: v_y' = -alpha_w v_y + (1 + alpha_w) V_w at the exact
    contact time, horizontal velocity unchanged."""
    amp, om, aw, g = 0.7, 2.5, 0.6, 1.0
    pos = np.array([[1.0, 1.9]])
    vel = np.array([[0.3, -2.0]])
    sp = np.zeros(1, dtype=np.int64)
    t0 = 0.2
    s_ref = _dense_first_root(t0, 1.9, -2.0, g, amp, om, 1.0)
    assert s_ref < 1.0
    vy_hit = -2.0 - g * s_ref
    vw = amp * om * math.cos(om * (t0 + s_ref))
    vy1 = -aw * vy_hit + (1 + aw) * vw
    dt = s_ref + 0.01
    t, acc, wp = _run(pos, vel, sp, [1.0], [5.0, 10.0], 1, dt, g, W.BOTTOM_HARMONIC,
                      amp=amp, om=om, aw=aw, t0=t0)
    assert acc[0, 2] == 1
    assert vel[0, 0] == 0.3
    assert vel[0, 1] == pytest.approx(vy1 - g * 0.01, abs=1e-8)
    yw = amp * (1.0 + math.sin(om * (t0 + s_ref)))
    assert pos[0, 1] == pytest.approx(yw + vy1 * 0.01 - 0.5 * g * 1e-4, abs=1e-8)
    assert acc[0, 1] == pytest.approx(0.5 * (vy1 ** 2 - vy_hit ** 2), abs=1e-7)
    assert acc[0, 3] == pytest.approx(vy1 - vy_hit, abs=1e-7)
