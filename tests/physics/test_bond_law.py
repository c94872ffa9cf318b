"""The softening parallel bond against its closed forms (MODEL.md §3–§10, §12, §13).

Two particles of radius R = 1.23 mm share one bond; particle 0 is fixed and particle 1 is
driven kinematically (prescribed velocity, or an imposed spin), so the bond sees exactly the
stretch/rotation history the test chooses and its force is read back from the particle.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import KN_BAR, UNBREAKABLE, R, bond_area, bond_inertia, bonded_pair, scan

from jaxdem.engine.loop import run
from jaxdem.engine.records import bond_counts
from jaxdem.physics import bonds as bl
from jaxdem.physics.materials import Material, Strength, scaled_strength

BETAS = [0.015, 0.1, 1.0, math.inf]
N_STEPS = 20000  # one scan length for every kinematic bond test (one compile per config)
SIGMA_INF = 50e6  # [Pa] σ̄_c(∞), Table 2.1

# MODEL.md §13 worked numbers: σ̄_c (Eq. 10) [Pa], δ̄_1, δ̄_2 [m], peak force 2D/3D [N]
TABLE_13 = {
    math.inf: (50e6, 2.460e-6, 2.460e-6, 1.23e5, 237.6),
    0.1: (15.076e6, 7.417e-7, 8.159e-6, 3.709e4, 71.65),
    0.015: (6.078e6, 2.991e-7, 2.0236e-5, 1.495e4, 28.89),
}
E_OAB = {2: 0.15129, 3: 2.923e-4}  # [J] MODEL.md §13, the same for every β (Eq. 10)


def d2_of(d1: float, beta: float) -> float:
    """δ̄_2 = δ̄_1 (1+β)/β (Eq. 8, A01); δ̄_1 for β = ∞."""
    return d1 if math.isinf(beta) else d1 * (1.0 + beta) / beta


def envelope(delta, sigma_c, beta, area):
    """Monotonic tension-positive traction T(δ̄_n) of MODEL.md §5 (written out here)."""
    d1 = sigma_c / KN_BAR
    d2 = d2_of(d1, beta)
    delta = np.asarray(delta, float)
    elastic = KN_BAR * area * delta
    if math.isinf(beta):
        return np.where(delta < d1, elastic, 0.0)
    soft = area * (sigma_c - beta * KN_BAR * (delta - d1))
    return np.where(delta <= d1, elastic, np.where(delta < d2, soft, 0.0))


def pull_scene(dim, beta, speed, sigma_c, **kw):
    v = np.zeros(dim)
    v[0] = speed
    return bonded_pair(dim, v1=v, beta=beta, normal_strength=Strength.gaussian(sigma_c, 0.0),
                       shear_strength=UNBREAKABLE, **kw)


def test_scaled_strength_matches_eq10_table():
    """Eq. 10 means of MODEL.md §9: 6.078, 10.911, 15.076, 35.36 MPa; ∞ keeps 50 MPa."""
    for beta, want in [(0.015, 6.078e6), (0.05, 10.911e6), (0.1, 15.076e6), (1.0, 35.36e6),
                       (math.inf, 50e6)]:
        assert scaled_strength(SIGMA_INF, beta) == pytest.approx(want, rel=2e-4)
    # the scaling keeps the triangle oAB (fracture energy per bond) equal for every β
    a = bond_area(2)
    e = [bl.triangle_energy(scaled_strength(SIGMA_INF, b), a, KN_BAR, b) for b in BETAS]
    np.testing.assert_allclose(e, E_OAB[2], rtol=2e-4)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("beta", BETAS)
def test_pull_apart_envelope_peak_break_and_energy(dim, beta):
    """Constant-rate pull of one bond: T(δ) follows Eq. 4/6, peaks at σ̄_c A at δ̄_1,
    vanishes at δ̄_2 and the energy released equals the triangle oAB (MODEL.md §5, §9, §13)."""
    sigma_c = scaled_strength(SIGMA_INF, beta)
    area = bond_area(dim)
    d1 = sigma_c / KN_BAR
    d2 = d2_of(d1, beta)
    dt = float(pull_scene(dim, beta, 0.0, sigma_c).params.dt)
    speed = 1.2345 * d2 / (N_STEPS * dt)  # break at ~80 % of the run, incommensurate steps
    scene = pull_scene(dim, beta, speed, sigma_c)
    st, tr = scan(scene, N_STEPS)
    step = speed * dt

    delta = tr["rel"][:, 0]  # opening of the pair where the step's forces were computed
    tension = -tr["force1"][:, 0]  # T = −F̄_n: force of the bond on B along −n
    broken = tr["broken"]
    kb = int(np.argmax(broken))
    assert broken.any() and broken[kb:].all()
    # the bond's own stretch equals the geometric opening (pure axial motion)
    np.testing.assert_allclose(tr["stretch"][:kb], delta[:kb], rtol=0, atol=1e-15)

    # the whole loading curve up to breakage lies on the envelope
    t_law = envelope(delta[:kb], sigma_c, beta, area)
    assert np.max(np.abs(tension[:kb] - t_law)) <= 1e-9 * sigma_c * area
    # peak tension σ̄_c A at δ̄_1 (within one load step), MODEL.md §13 numbers
    ip = int(np.argmax(tension))
    assert tension[ip] == pytest.approx(sigma_c * area, rel=1e-3)
    assert abs(delta[ip] - d1) <= 1.01 * step
    if beta in TABLE_13:
        s13, d1_13, d2_13, f2, f3 = TABLE_13[beta]
        assert d1 == pytest.approx(d1_13, rel=5e-4)
        assert d2 == pytest.approx(d2_13, rel=5e-4)
        assert tension[ip] == pytest.approx(f2 if dim == 2 else f3, rel=2e-3)
    # breakage at δ̄_2: the first step whose stretch reaches it, nothing carried afterwards
    assert delta[kb] >= d2 and delta[kb] - d2 <= 1.01 * step
    assert int(st.bonds.break_mode[0]) == bl.MODE_TENSION
    assert np.all(tr["force1"][kb:] == 0.0)
    assert int(st.bonds.break_step[0]) == int(tr["step"][kb]) - 1

    # released energy = triangle oAB: from the library, from ∫T dδ, and MODEL.md §13
    e_lib = float(bl.dissipated_energy(scene.params.bonds, st.bonds, scene.params.inv_beta,
                                       scene.params.unload_alpha)[0])
    e_tri = bl.triangle_energy(sigma_c, area, KN_BAR, beta)
    e_work = np.trapezoid(np.r_[0.0, tension[:kb], 0.0], np.r_[0.0, delta[:kb], delta[kb]])
    assert e_tri == pytest.approx(E_OAB[dim], rel=5e-4)
    assert e_lib == pytest.approx(e_tri, rel=1e-3)
    assert e_work == pytest.approx(e_tri, rel=1e-3)


def test_eq40_worked_numbers():
    """Eq. 40 with k = δ̄_1 = 1, α = 1 (MODEL.md §13): β = 0.1 → ΔE(1) = 0, ΔE(6) = 4.125;
    β = 0.5 → ΔE(2) = 1.125, ΔE(3) = 1.5, evaluated for intact bonds on the envelope
    (δ̄_n = δ_m); nothing is dissipated before softening (δ_m = 0.5)."""
    dm = jnp.array([1.0, 6.0, 2.0, 3.0, 0.5])
    inv_beta = jnp.array([10.0, 10.0, 2.0, 2.0, 10.0])
    want = [0.0, 4.125, 1.125, 1.5, 0.0]
    one = jnp.ones(5)
    bp = bl.BondParams(i=jnp.zeros(5, int), j=jnp.ones(5, int), kn_c=one, ks_c=one, kn_a=one,
                       ks_a=one, kn_i=one, ks_j=one, area=one, rbar=one, d1=one, tau_c=one)
    bs = bl.init_bond_state(5, 2).set(stretch=dm, max_stretch=dm)
    got = bl.dissipated_energy(bp, bs, inv_beta, jnp.ones(5))
    np.testing.assert_allclose(np.asarray(got), want, rtol=0, atol=1e-12)
    # a bond broken at δ̄_2 = 11 (β = 0.1) released E_oAB = 5.5
    bs_b = bl.init_bond_state(1, 2).set(stretch=jnp.array([11.0]), max_stretch=jnp.array([11.0]),
                                        break_step=jnp.array([7], jnp.int32))
    bp1 = bp.set(**{k: getattr(bp, k)[:1] for k in ("i", "j", "kn_c", "ks_c", "kn_a", "ks_a",
                                                     "kn_i", "ks_j", "area", "rbar", "d1",
                                                     "tau_c")})
    e = bl.dissipated_energy(bp1, bs_b, jnp.array([10.0]), jnp.array([1.0]))
    assert float(e[0]) == pytest.approx(5.5, rel=1e-12)


def test_broken_bond_energy_does_not_grow_past_delta2():
    """T = 0 beyond δ̄_2 (§5), so the work done on a bond that broke past δ̄_2 is E_oAB."""
    one = jnp.ones(1)
    bp = bl.BondParams(i=jnp.zeros(1, int), j=jnp.ones(1, int), kn_c=one, ks_c=one, kn_a=one,
                       ks_a=one, kn_i=one, ks_j=one, area=one, rbar=one, d1=one, tau_c=one)
    dm = jnp.array([13.0])  # β = 0.1: δ̄_2 = 11, one large step beyond it
    bs = bl.init_bond_state(1, 2).set(stretch=dm, max_stretch=dm,
                                      break_step=jnp.array([7], jnp.int32))
    e = bl.dissipated_energy(bp, bs, jnp.array([10.0]), one)
    assert float(e[0]) == pytest.approx(5.5, rel=1e-9)


@pytest.mark.parametrize("alpha", [1.0, 0.5])
def test_unload_reload_law(alpha):
    """MODEL.md §6 on arrays: from (δ_m, T_m) the traction unloads and reloads on one line of
    slope α k̄_n A, continues into compression, and rejoins the envelope at δ_m."""
    beta = 0.1
    sigma_c = scaled_strength(SIGMA_INF, beta)
    area = bond_area(2)
    k = KN_BAR * area
    d1 = sigma_c / KN_BAR
    d2 = d2_of(d1, beta)
    dm = d1 + 0.4 * (d2 - d1)
    # load to δ_m, unload to well past zero traction, reload to the break stretch
    up = np.linspace(0.0, dm, 401)
    down = np.linspace(dm, dm - 1.5 * sigma_c * area / (alpha * k), 401)[1:]
    re = np.linspace(down[-1], d2, 801)[1:]
    path = np.concatenate([up, down, re])
    run_max = np.maximum.accumulate(path)
    t = np.asarray(bl.traction(jnp.asarray(path), jnp.asarray(run_max), d1, k, 1.0 / beta,
                               alpha, True))
    t_m = area * (sigma_c - beta * KN_BAR * (dm - d1))
    line = t_m - alpha * k * (dm - path)
    n_up, n_down = len(up), len(down)
    on_line = slice(n_up, n_up + n_down + np.searchsorted(re, dm))
    np.testing.assert_allclose(t[:n_up], envelope(up, sigma_c, beta, area), rtol=1e-12,
                               atol=1e-9)
    np.testing.assert_allclose(t[on_line], line[on_line], rtol=0, atol=1e-9 * sigma_c * area)
    slope = np.polyfit(path[n_up:n_up + n_down], t[n_up:n_up + n_down], 1)[0]
    assert slope == pytest.approx(alpha * k, rel=1e-9)
    assert t[n_up + n_down - 1] < 0  # the line continues into compression (δ̄_n < δ_0)
    # reloading uses the same line (no hysteresis) and then the envelope beyond δ_m
    i_re = n_up + n_down + np.arange(len(re))
    past = re > dm
    np.testing.assert_allclose(t[i_re[past]], envelope(re[past], sigma_c, beta, area)
                               * (re[past] < d2), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_unload_reload_dynamic(dim):
    """Velocity reversal in a run (loop.run, state passed between phases): load into
    softening, unload past zero traction, reload through δ_m to breakage (MODEL.md §6, §10)."""
    beta = 0.1
    sigma_c = scaled_strength(SIGMA_INF, beta)
    area = bond_area(dim)
    k = KN_BAR * area
    d1 = sigma_c / KN_BAR
    d2 = d2_of(d1, beta)
    chunk = 50
    scene = pull_scene(dim, beta, 0.0, sigma_c, records=("strain_energy", "bond_dissipation"),
                       record_every=chunk)
    dt = float(scene.params.dt)
    fast = (d2 - d1) / (60 * chunk * dt)  # δ̄_2 − δ̄_1 in 60 chunks
    slow = d1 / (40 * chunk * dt)  # δ̄_1 in 40 chunks

    def set_speed(st, v):
        pv = np.zeros((2, dim))
        pv[1, 0] = v
        p = st.particles
        return st.set(particles=p.set(prescribed_vel=jnp.asarray(pv, p.vel.dtype)))

    hist = []

    def phase(st, v, until):
        st = set_speed(st, v)
        for _ in range(500):
            res = run(scene, chunk, chunk_records=1, state=st)
            st = res.state
            b = st.bonds
            hist.append((float(b.stretch[0]), float(b.max_stretch[0]),
                         -float(st.particles.force[1, 0]), int(b.break_step[0]),
                         float(res.records["strain_energy"][-1]),
                         float(res.records["bond_dissipation"][-1])))
            if until(b):
                return st
        raise AssertionError("phase did not reach its end condition")

    dm_target = d1 + 0.5 * (d2 - d1)
    st = phase(scene.state, fast, lambda b: float(b.stretch[0]) >= dm_target)
    n_load = len(hist)
    dm_load = float(st.bonds.max_stretch[0])
    t_load = area * (sigma_c - beta * KN_BAR * (dm_load - d1))
    low = dm_load - 1.5 * t_load / k  # past zero traction; still an open gap, no contact
    assert low > 0
    st = phase(st, -slow, lambda b: float(b.stretch[0]) <= low)
    n_unload = len(hist)
    # the first step after the reversal still moves with the old half-step velocity
    dm = float(st.bonds.max_stretch[0])
    assert 0.0 <= dm - dm_load <= 1.01 * fast * dt
    t_m = area * (sigma_c - beta * KN_BAR * (dm - d1))
    # Eq. 40 for the intact, unloaded bond (closed form, MODEL.md §10)
    e40 = (k * d1**2 / 2 + (2 * k * d1 - beta * k * (dm - d1)) / 2 * (dm - d1)
           - t_m**2 / (2 * k))
    st = phase(st, slow, lambda b: float(b.stretch[0]) >= dm + 0.5 * d1)
    st = phase(st, fast, lambda b: int(b.break_step[0]) >= 0)
    h = np.array(hist)
    delta, dmax, tension, brk, e_strain, e_diss = h.T

    # loading: on the envelope
    np.testing.assert_allclose(tension[:n_load], envelope(delta[:n_load], sigma_c, beta, area),
                               rtol=0, atol=1e-9 * sigma_c * area)
    # unloading: δ_m frozen, T on the line of slope k̄_n A through (δ_m, T_m), into compression
    un = slice(n_load, n_unload)
    assert np.all(dmax[un] == dm)
    np.testing.assert_allclose(tension[un], t_m - k * (dm - delta[un]), rtol=0,
                               atol=1e-9 * sigma_c * area)
    assert tension[n_unload - 1] < -0.4 * t_m
    # stored energy T²/(2k) and Eq. 40 dissipation, as recorded by the run
    np.testing.assert_allclose(e_strain[un], tension[un] ** 2 / (2 * k), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(e_diss[un], e40, rtol=1e-9)
    # reloading below δ_m: the same line; beyond δ_m: back on the envelope
    rel = np.arange(n_unload, len(h))
    below = rel[(delta[rel] < dm) & (brk[rel] < 0)]
    above = rel[(delta[rel] > dm) & (brk[rel] < 0)]
    assert len(below) > 10 and len(above) > 10
    np.testing.assert_allclose(tension[below], t_m - k * (dm - delta[below]), rtol=0,
                               atol=1e-9 * sigma_c * area)
    np.testing.assert_allclose(tension[above], envelope(delta[above], sigma_c, beta, area),
                               rtol=0, atol=1e-9 * sigma_c * area)
    # breakage at δ̄_2, and the unload/reload loop dissipated nothing extra (α = 1)
    assert 0.0 <= float(st.bonds.stretch[0]) - d2 <= 1.01 * fast * dt
    e_tri = bl.triangle_energy(sigma_c, area, KN_BAR, beta)
    assert e_diss[-1] == pytest.approx(e_tri, rel=1e-3)
    assert e_strain[-1] == 0.0


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("beta,moment_factor", [(0.1, 1.0), (0.1, 0.5), (math.inf, 1.0)])
def test_bending_moment_and_rotation_failure(dim, beta, moment_factor):
    """Particle 1 spun about its centre (translations fixed): M̄ = −k̄_n I θ̄ (Eq. 4), the
    contact point shears the bond by R θ̄, and the bond breaks in tension, before softening,
    when β̄ R̄ |θ̄| ≥ δ̄_2 (Eq. 7 with δ̄_n = 0)."""
    sigma_c = scaled_strength(SIGMA_INF, beta)
    d2 = d2_of(sigma_c / KN_BAR, beta)
    area, inertia = bond_area(dim), bond_inertia(dim)
    ks_a = KN_BAR / 4.0 * area  # k̄_n/k̄_s = 4 (Table 2.1)
    scene = bonded_pair(dim, spin_free=True, beta=beta,
                        normal_strength=Strength.gaussian(sigma_c, 0.0),
                        shear_strength=UNBREAKABLE,
                        material=Material(moment_factor=moment_factor))
    dt = float(scene.params.dt)
    theta_fail = d2 / (moment_factor * R)
    w = 1.2345 * theta_fail / (N_STEPS * dt)
    spin = w if dim == 2 else np.array([0.0, 0.0, w])
    st, tr = scan(scene, N_STEPS, spin=spin)

    broken = tr["broken"]
    kb = int(np.argmax(broken))
    assert broken.any()
    # θ̄ after each step: the spin imposed before step 0 is not an increment (no prior motion)
    theta = np.arange(N_STEPS) * w * dt
    m_bond = tr["moment"] if dim == 2 else tr["moment"][:, 2]
    m_part = tr["moment1"] if dim == 2 else tr["moment1"][:, 2]
    np.testing.assert_allclose(m_bond[:kb], -KN_BAR * inertia * theta[:kb], rtol=1e-9)
    # moment on B: bending plus the couple of the bond shear ks A R θ̄ at the contact point
    np.testing.assert_allclose(m_part[:kb], -(KN_BAR * inertia + ks_a * R**2) * theta[:kb],
                               rtol=1e-9)
    np.testing.assert_allclose(tr["force1"][:kb, 1], ks_a * R * theta[:kb], rtol=1e-9)
    assert np.all(tr["stretch"] == 0.0)  # pure rotation does not open the bond centre
    # failure at θ̄_fail = δ̄_2/(β̄ R̄), in tension, never softened
    assert theta[kb - 1] < theta_fail <= theta[kb] * (1 + 1e-12)
    assert int(st.bonds.break_mode[0]) == bl.MODE_TENSION
    assert float(st.bonds.max_stretch[0]) <= 0.0
    assert np.all(tr["moment1"][kb:] == 0.0) and np.all(tr["force1"][kb:] == 0.0)


def test_twist_moment_3d():
    """3D twist about the bond axis: M̄_t = −k̄_s J θ̄_t, no slip at the contact point, no
    failure from twist (A07/A08)."""
    beta = math.inf
    scene = bonded_pair(3, spin_free=True, beta=beta,
                        normal_strength=Strength.gaussian(SIGMA_INF, 0.0),
                        shear_strength=Strength.gaussian(320e6, 0.0))
    dt = float(scene.params.dt)
    w = 0.5 / (N_STEPS * dt)  # twist to 0.5 rad
    st, tr = scan(scene, N_STEPS, spin=np.array([w, 0.0, 0.0]))
    theta = np.arange(N_STEPS) * w * dt
    j_polar = np.pi * R**4 / 2.0
    ks_bar = KN_BAR / 4.0
    assert not tr["broken"].any()
    np.testing.assert_allclose(tr["twist"], -ks_bar * j_polar * theta, rtol=1e-9)
    np.testing.assert_allclose(tr["moment1"][:, 0], -ks_bar * j_polar * theta, rtol=1e-9)
    assert np.max(np.abs(tr["shear"])) == 0.0 and np.max(np.abs(tr["force1"])) == 0.0


@pytest.mark.parametrize("dim", [2, 3])
def test_tension_plus_bending_eq9(dim):
    """Stretch and rotation together: breakage when δ̄_n + R̄|θ̄| ≥ δ̄_2 (Eq. 7) at the
    centre stretch δ̄_* = δ̄_2 − R̄|θ̄| (Eq. 9), with ξ_* = (δ̄_* − δ̄_1)/(δ̄_2 − δ̄_1) and the
    normal work along the envelope to δ̄_* released (MODEL.md §8, §10)."""
    beta = 0.1
    sigma_c = scaled_strength(SIGMA_INF, beta)
    area = bond_area(dim)
    d1 = sigma_c / KN_BAR
    d2 = d2_of(d1, beta)
    scene0 = pull_scene(dim, beta, 0.0, sigma_c)
    dt = float(scene0.params.dt)
    speed = 1.2345 * d2 / (N_STEPS * dt)
    ratio = 0.5  # R̄ ω / v
    w = ratio * speed / R
    v = np.zeros(dim)
    v[0] = speed
    scene = bonded_pair(dim, v1=v, spin_free=True, beta=beta,
                        normal_strength=Strength.gaussian(sigma_c, 0.0),
                        shear_strength=UNBREAKABLE)
    st, tr = scan(scene, N_STEPS, spin=w if dim == 2 else np.array([0.0, 0.0, w]))
    kb = int(np.argmax(tr["broken"]))
    assert tr["broken"].any()
    b = st.bonds
    star = float(b.stretch[0])
    theta = kb * w * dt  # the spin imposed before step 0 is not an increment
    # Eq. 7 met at the breaking step and not before
    assert star + R * theta >= d2
    assert tr["stretch"][kb - 1] + R * ((kb - 1) * w * dt) < d2
    assert star == pytest.approx(d2 - R * theta, abs=2 * speed * dt)
    assert star == pytest.approx(d2 / (1 + ratio), rel=2e-3)
    assert int(b.break_mode[0]) == bl.MODE_TENSION
    xi = float(bl.damage(scene.params.bonds, b, scene.params.inv_beta)[0])
    assert xi == pytest.approx((star - d1) / (d2 - d1), rel=1e-9)
    assert 0.5 < xi < 1.0
    t_star = area * (sigma_c - beta * KN_BAR * (star - d1))
    e_work = 0.5 * sigma_c * area * d1 + 0.5 * (sigma_c * area + t_star) * (star - d1)
    e = float(bl.dissipated_energy(scene.params.bonds, b, scene.params.inv_beta,
                                   scene.params.unload_alpha)[0])
    assert e == pytest.approx(e_work, rel=1e-9)
    assert e < bl.triangle_energy(sigma_c, area, KN_BAR, beta)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("beta", [0.1, math.inf])
def test_shear_failure(dim, beta):
    """Relative tangential motion: F̄_s = −k̄_s A δ̄_s (Eq. 4); the bond breaks in shear when
    |F̄_s|/A ≥ τ̄_c (Eq. 7) at slip τ̄_c/k̄_s, carrying τ̄_c A just before."""
    tau_c = 30e6
    sigma_c = scaled_strength(SIGMA_INF, beta)
    area = bond_area(dim)
    ks_bar = KN_BAR / 4.0
    slip_fail = tau_c / ks_bar
    probe = bonded_pair(dim, beta=beta, normal_strength=Strength.gaussian(sigma_c, 0.0),
                        shear_strength=Strength.gaussian(tau_c, 0.0))
    dt = float(probe.params.dt)
    speed = 1.2345 * slip_fail / (N_STEPS * dt)
    v = np.zeros(dim)
    v[1] = speed
    scene = bonded_pair(dim, v1=v, beta=beta, normal_strength=Strength.gaussian(sigma_c, 0.0),
                        shear_strength=Strength.gaussian(tau_c, 0.0))
    st, tr = scan(scene, N_STEPS)
    broken = tr["broken"]
    kb = int(np.argmax(broken))
    assert broken.any()
    slip = tr["rel"][:, 1]
    fs = np.linalg.norm(tr["shear"], axis=1)
    # linear elastic shear up to failure (the frame turns by only ~slip/2R ≈ 2e-3 rad)
    np.testing.assert_allclose(fs[:kb], ks_bar * area * slip[:kb], rtol=1e-5)
    np.testing.assert_allclose(-tr["force1"][:kb, 1], ks_bar * area * slip[:kb], rtol=1e-5)
    assert int(st.bonds.break_mode[0]) == bl.MODE_SHEAR
    assert fs[kb - 1] == pytest.approx(tau_c * area, rel=1e-3)
    assert fs[kb - 1] < tau_c * area
    assert abs(slip[kb] - slip_fail) <= 1.01 * speed * dt + 1e-5 * slip_fail
    assert float(st.bonds.max_stretch[0]) < 0.01 * sigma_c / KN_BAR  # no normal damage
    assert np.all(tr["force1"][kb:] == 0.0)


def test_brittle_bond_never_counted_as_softened():
    sigma_c = SIGMA_INF
    dt = float(pull_scene(2, math.inf, 0.0, sigma_c).params.dt)
    scene = pull_scene(2, math.inf, 2 * sigma_c / KN_BAR / (N_STEPS * dt), sigma_c)
    st, tr = scan(scene, N_STEPS)
    counts = np.asarray(bond_counts(scene.params, st))
    assert counts[2] == 1  # broken
    assert counts[1] == 0  # N_d: a brittle bond never softens


def test_bond_stretch_matches_geometry_with_initial_velocity():
    """A bond installed unloaded (MODEL.md §4) between a fixed disk and one launched outward
    at v₀: its stretch stays equal to the geometric opening (pure axial motion)."""
    v0 = 0.01
    scene = bonded_pair(2, v1=[v0, 0.0], driven=False, normal_strength=UNBREAKABLE,
                        shear_strength=UNBREAKABLE)
    _, tr = scan(scene, N_STEPS)
    assert tr["force1"][0, 0] == 0.0  # the geometry of step 0 is the installation geometry
    np.testing.assert_allclose(tr["stretch"], tr["rel"][:, 0], rtol=0,
                               atol=1e-3 * v0 * float(scene.params.dt))


@pytest.mark.parametrize("dim", [2, 3])
def test_bilateral_bonded_contact_pulls_while_the_bond_holds(dim):
    """Material.bonded_contact: an intact bond's point contact opened by δ carries −K_n δ in the
    'bilateral' diagnostic and nothing in the default (Eq. 3, no tension); the bond's own
    force k̄_n A δ is the same in both, and once the bond has broken neither pulls."""
    from jaxdem.physics.materials import contact_stiffness

    v = 1e-3  # [m/s] B pulled away along the bond
    rates = {}
    strong = (UNBREAKABLE, UNBREAKABLE)
    for law in ("unilateral", "bilateral"):
        mat = Material(bonded_contact=law)
        sc = bonded_pair(dim, v1=np.eye(dim)[0] * v, material=mat, beta=math.inf,
                         normal_strength=strong[0], shear_strength=strong[1])
        assert sc.config.bilateral_bonded == (law == "bilateral")
        _, tr = scan(sc, 2000)
        gap, fx = tr["gap"][-1], tr["force1"][-1, 0]
        assert gap > 0
        rates[law] = -fx / gap
    kn_c = float(contact_stiffness(Material(), np.array([R]), np.array([R]), dim)[0][0])
    k_bond = KN_BAR * bond_area(dim)
    assert rates["unilateral"] == pytest.approx(k_bond, rel=1e-3)
    assert rates["bilateral"] == pytest.approx(k_bond + kn_c, rel=1e-3)
    # a broken bond: Eqs. 2-3 in both, nothing pulls B back
    weak = Strength.gaussian(1e3, 0.0)
    sc = bonded_pair(dim, v1=np.eye(dim)[0] * v, material=Material(bonded_contact="bilateral"),
                     beta=math.inf, normal_strength=weak, shear_strength=UNBREAKABLE)
    _, tr = scan(sc, 2000)
    assert tr["gap"][-1] > 0 and tr["force1"][-1, 0] == 0.0


def test_bonded_contact_is_checked():
    with pytest.raises(ValueError, match="bonded_contact"):
        Material(bonded_contact="sticky")
