"""The linear point contact with Coulomb slip (Eqs. 1–3, MODEL.md §2) against closed forms:
particle–wall and particle–particle sliding, the stiffness conventions, no tension, and the
bond + contact springs in parallel in compression."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import KN_BAR, UNBREAKABLE, R, bond_area, bonded_pair, scan

from jaxdem.engine.loop import run
from jaxdem.engine.scene import build_scene
from jaxdem.physics.materials import Material
from jaxdem.physics.particles import make_particles, prescribe
from jaxdem.physics.walls import Wall

KN_13 = {2: 5.0e10, 3: 1.23e8}  # [N/m] K_n of the default 'series' convention (2D: E_c t;
# 3D: 4E_c R_A R_B/(R_A + R_B) = 2E_c R); Eq. 1 as printed, 2E_c(R_A+R_B), is 2.46e8
KN_LITERAL = 2.46e8
N_FREE = 4000  # scan length of the free-contact scenes
OVERLAP = 1e-6  # [m] initial overlap of the free pairs (one neighbor box, one compile per d)


def free_pair(dim, overlap, v1, material=Material(), dt=None, v0=None):
    """Two unbonded particles on x, centre distance 2R − overlap; both prescribed (0 fixed
    unless ``v0`` is given)."""
    pos = np.zeros((2, dim))
    pos[1, 0] = 2 * R - overlap
    p = make_particles(pos, [R, R])
    p = prescribe(p, np.array([True, False]), np.zeros(dim) if v0 is None else v0)
    p = prescribe(p, np.array([False, True]), np.asarray(v1, float))
    return build_scene(p, np.zeros((0, 2)), material=material, damping=0.0, dt=dt,
                       free_contacts=True, records=("step",), record_every=100)


@pytest.mark.parametrize("dim", [2, 3])
def test_wall_coulomb_sliding(dim):
    """A particle pressed into a frictional plane wall (fixed overlap δ₀) and dragged along
    it: F_n = K_n δ₀, the tangential force grows as K_s × slip and saturates at μ F_n."""
    mu = 0.4
    overlap = 1e-6
    speed = 0.01
    pos = np.zeros((1, dim))
    pos[0, 1] = R - overlap
    p = make_particles(pos, [R])
    v = np.zeros(dim)
    v[0] = speed
    p = prescribe(p, np.array([True]), v)
    wall = Wall.plane(np.zeros(dim), np.eye(dim)[1], friction=mu)
    scene = build_scene(p, np.zeros((0, 2)), walls=[wall], free_contacts=False, damping=0.0,
                        records=("step", "wall_force", "wall_load"), record_every=10)
    kn, ks = KN_13[dim], KN_13[dim] / 4.0  # wall = the particle's twin contact (factor 1)
    dt = float(scene.params.dt)
    slip_onset = mu * kn * overlap / ks
    n_steps = int(3 * slip_onset / (speed * dt))
    rec = run(scene, n_steps, chunk_records=1000).records
    f = rec["wall_force"][:, 0]  # force of the particle on the wall [d]
    fn = -f[:, 1]  # the wall pushes the particle out (+y), so the particle pushes it −y
    ft = f[:, [0] + list(range(2, dim))]
    np.testing.assert_allclose(fn, kn * overlap, rtol=1e-12)
    np.testing.assert_allclose(rec["wall_load"][:, 0], kn * overlap, rtol=1e-12)
    # the particle drags the wall along +x (friction on the particle opposes its motion)
    assert np.all(ft[:, 0] >= 0) and np.all(np.abs(ft[:, 1:]) < 1e-12 * kn * overlap)
    slip = (rec["step"] - 1) * speed * dt  # slip at which each recorded force was computed
    np.testing.assert_allclose(ft[:, 0], np.minimum(ks * slip, mu * kn * overlap), rtol=1e-9)
    sliding = slip > 1.05 * slip_onset
    assert sliding.sum() > 10
    np.testing.assert_allclose(ft[sliding, 0] / fn[sliding], mu, rtol=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("carried", [False, True])
def test_particle_particle_coulomb_sliding(dim, carried):
    """Two unbonded particles pressed together and sheared: |F_s| = K_s δ_s until slip,
    then |F_s| = μ F_n with F_n = K_n × overlap (Eqs. 2–3, free contact via the neighbor
    list). ``carried``: both also travel 2R together along the contact plane, so the list
    is rebuilt ~40 times and the shear history must follow the pair through the rebuilds."""
    mu = 0.5
    overlap = OVERLAP
    probe = free_pair(dim, overlap, np.zeros(dim), material=Material(friction=mu))
    dt = float(probe.params.dt)
    kn, ks = KN_13[dim], KN_13[dim] / 4.0
    slip_onset = mu * kn * overlap / ks
    common = np.zeros(dim)
    if carried:
        common[1] = 2 * R / (N_FREE * dt)
    v = common.copy()
    v[1] += 3 * slip_onset / (N_FREE * dt)
    scene = free_pair(dim, overlap, v, material=Material(friction=mu), v0=common)
    st, tr = scan(scene, N_FREE)
    assert int(st.free.n_builds) > (10 if carried else 0)
    assert not bool(st.free.overflow)
    dx = np.zeros(dim)
    dx[0] = 2 * R - overlap
    dx = dx + tr["rel"]
    n = dx / np.linalg.norm(dx, axis=1)[:, None]
    f = tr["force1"]
    fn = np.sum(f * n, axis=1)
    ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
    np.testing.assert_allclose(fn, -kn * tr["gap"], rtol=1e-9)
    assert np.all(tr["gap"] < 0)
    slip = tr["rel"][:, 1]
    stick = slip < 0.95 * slip_onset
    sliding = slip > 1.05 * slip_onset
    assert stick.sum() > 100 and sliding.sum() > 100
    np.testing.assert_allclose(ft[stick], ks * slip[stick], rtol=1e-4)
    np.testing.assert_allclose(ft[sliding] / fn[sliding], mu, rtol=1e-9)
    # friction opposes the relative motion of particle 1 (+y)
    assert np.all(f[sliding, 1] < 0)


@pytest.mark.parametrize("dim,convention", [(2, "series"), (2, "v4"), (3, "series"),
                                            (2, "literal"), (3, "literal")])
def test_normal_stiffness_and_no_tension(dim, convention):
    """K_n = E_c t (2D 'series'), 2E_c t (2D 'v4', MODEL.md §13: 1.0e11 N/m),
    4E_c R_A R_B/(R_A + R_B) (3D 'series': 1.23e8 N/m) or 2E_c(R_A + R_B) ('literal', Eq. 1:
    2.46e8 N/m). F_n = K_n × overlap, and nothing once the gap opens."""
    overlap = OVERLAP
    speed = 4 * overlap / (N_FREE * 1e-7)
    mat = Material(contact_2d=convention) if dim == 2 else Material(contact_3d=convention)
    v = np.zeros(dim)
    v[0] = speed
    scene = free_pair(dim, overlap, v, material=mat, dt=1e-7)
    kn = {"series": KN_13[dim], "v4": 1.0e11, "literal": KN_LITERAL}[convention]
    _, tr = scan(scene, N_FREE)
    gap = tr["gap"]
    f = tr["force1"][:, 0]
    touching = gap < 0
    assert touching.sum() > 100 and (~touching).sum() > 100
    np.testing.assert_allclose(f[touching], -kn * gap[touching], rtol=1e-9)
    assert np.all(f[~touching] == 0.0)  # Eq. 3: no tension


@pytest.mark.parametrize("dim", [2, 3])
def test_bond_and_contact_in_parallel_under_compression(dim):
    """A bonded pair pushed together: the bond (k̄_n A) and the point contact (K_n) act in
    parallel, F = (K_n + k̄_n A) × overlap (MODEL.md §2, §4); pulled apart: the bond alone."""
    n_steps = 20000
    probe = bonded_pair(dim, normal_strength=UNBREAKABLE, shear_strength=UNBREAKABLE)
    dt = float(probe.params.dt)
    speed = 1e-6 / (n_steps * dt)
    k_bond = KN_BAR * bond_area(dim)
    for sign in (-1.0, 1.0):
        v = np.zeros(dim)
        v[0] = sign * speed
        scene = bonded_pair(dim, v1=v, normal_strength=UNBREAKABLE,
                            shear_strength=UNBREAKABLE)
        _, tr = scan(scene, n_steps)
        delta = tr["rel"][:, 0]
        k = k_bond + (KN_13[dim] if sign < 0 else 0.0)
        sel = np.abs(delta) > 1e-3 * speed * dt * n_steps
        np.testing.assert_allclose(tr["force1"][sel, 0], -k * delta[sel], rtol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_particle_behind_finite_wall_is_untouched(dim):
    """A strip wall (half-extent 5R) with one particle resting on it and one far behind it:
    the one behind feels nothing (no force, no moment), the one on it F_n = K_n δ₀."""
    overlap = 1e-6
    pos = np.zeros((2, dim))
    pos[0, 1] = R - overlap
    pos[1, 1] = -10 * R
    p = make_particles(pos, [R, R])
    wall = Wall.plane(np.zeros(dim), np.eye(dim)[1], half_extent=5 * R)
    scene = build_scene(p, np.zeros((0, 2)), walls=[wall], free_contacts=False, damping=0.0,
                        records=("step", "wall_force"), record_every=1)
    res = run(scene, 2)
    st = res.state.particles
    assert res.records["wall_force"][0, 0, 1] == pytest.approx(-KN_13[dim] * overlap,
                                                                 rel=1e-9)
    assert np.all(np.asarray(st.force[1]) == 0.0)
    assert np.all(np.isfinite(np.asarray(st.moment))) and np.all(np.asarray(st.moment) == 0)
    assert np.all(np.isfinite(np.asarray(st.angvel)))
