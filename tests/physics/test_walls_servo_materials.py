"""Servo-controlled and cylindrical walls, density scaling, and reproducible strength draws."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from jaxdem.engine.loop import load_below, run
from jaxdem.engine.scene import build_scene
from jaxdem.physics.materials import Material, Strength, contact_stiffness
from jaxdem.physics.particles import make_particles, prescribe
from jaxdem.physics.walls import Wall

R = 1.0e-3


def test_servo_wall_holds_its_target_load():
    """A servo plane presses on a fixed particle: the wall load settles on the target."""
    p = prescribe(make_particles(np.zeros((1, 2)), [R]), np.array([True]), (0.0, 0.0))
    kn = float(contact_stiffness(Material(), np.array([R]), np.array([R]), 2)[0][0])
    dt = 1e-8
    target = 1.0e4  # [N] per metre of thickness
    wall = Wall.plane((0.0, R + 1e-7), (0.0, -1.0), servo=True, target_load=target,
                      gain=0.2 / (kn * dt), vmax=1.0)
    sc = build_scene(p, np.zeros((0, 2)), walls=[wall], free_contacts=False, dt=dt,
                     records=("wall_load",), record_every=50)
    res = run(sc, 20000, chunk_records=40)
    load = res.records["wall_load"][:, 0]
    assert load[-1] == pytest.approx(target, rel=1e-3)
    assert np.all(np.abs(load[-20:] - target) < 5e-3 * target)


def test_cylinder_wall_load_is_stiffness_times_overlap():
    """A particle held against the inside of a circular wall (2D) with overlap δ: P = K_n δ;
    the same particle outside a circular nose: P = K_n δ as well."""
    kn = float(contact_stiffness(Material(), np.array([R]), np.array([R]), 2)[0][0])
    overlap = 2e-7
    for inside in (True, False):
        x = 5 * R - R + overlap if inside else 5 * R + R - overlap
        p = prescribe(make_particles(np.array([[x, 0.0]]), [R]), np.array([True]), (0.0, 0.0))
        wall = Wall.cylinder((0.0, 0.0), 5 * R, inside=inside)
        sc = build_scene(p, np.zeros((0, 2)), walls=[wall], free_contacts=False, dt=1e-8,
                         records=("wall_load", "wall_force"), record_every=10)
        res = run(sc, 20, chunk_records=2)
        assert res.records["wall_load"][-1, 0] == pytest.approx(kn * overlap, rel=1e-9)
        fx = res.records["wall_force"][-1, 0, 0]  # the particle pushes the wall along ±x
        assert fx == pytest.approx(kn * overlap if inside else -kn * overlap, rel=1e-9)


def test_density_scaling_makes_a_larger_step_stable():
    """With mass scaling a step 4× the critical one is accepted and stays stable; without it
    the same step is refused."""
    pos = np.array([[0.0, 0.0], [2 * R, 0.0]])
    p = make_particles(pos, [R, R], velocity=np.array([[0.0, 0.0], [1e-3, 0.0]]))
    base = build_scene(p, np.array([[0, 1]]), free_contacts=False)
    dt = 4 * base.dt_crit
    with pytest.raises(ValueError, match="dt"):
        build_scene(p, np.array([[0, 1]]), free_contacts=False, dt=dt)
    sc = build_scene(p, np.array([[0, 1]]), free_contacts=False, dt=dt, mass_scaling=True,
                     damping=0.0, normal_strength=Strength.gaussian(1e12, 0.0),
                     records=("kinetic_energy",), record_every=100)
    assert sc.dt_crit >= dt * (1 - 1e-12)
    res = run(sc, 5000)
    ke = res.records["kinetic_energy"]
    ke0 = 0.5 * float(sc.state.particles.mass[1]) * 1e-3**2
    # bounded oscillation (leapfrog at ω Δt = √2 overshoots the true kinetic energy by ≤ 2×);
    # an unstable step would grow without bound
    assert np.all(np.isfinite(ke)) and ke.max() < 3 * ke0
    assert ke.max() > 0.3 * ke0


def test_strength_draws_are_reproducible_and_follow_their_law():
    rng = lambda s: np.random.default_rng(s)  # noqa: E731
    g = Strength.gaussian(50e6, 5e6)
    assert np.array_equal(g.sample(rng(3), 1000), g.sample(rng(3), 1000))
    assert not np.array_equal(g.sample(rng(3), 1000), g.sample(rng(4), 1000))
    x = g.sample(rng(0), 20000)
    assert x.min() > 0 and x.mean() == pytest.approx(50e6, rel=5e-3)
    assert x.std() == pytest.approx(5e6, rel=3e-2)
    w = Strength.weibull(110e6, 1.5).sample(rng(0), 20000)  # Eq. 29, §3.7.3
    assert w.mean() == pytest.approx(110e6 * math.gamma(1 + 1 / 1.5), rel=2e-2)
    # the median of Eq. 29 is σ̄ (ln 2)^(1/m)
    assert np.median(w) == pytest.approx(110e6 * math.log(2) ** (1 / 1.5), rel=2e-2)


def test_load_below_stop_condition():
    cond = load_below(0.5)
    rec = {"wall_load": np.array([[1.0], [3.0], [2.0]])}
    assert not cond(rec)
    rec = {"wall_load": np.array([[1.0], [3.0], [1.4]])}
    assert cond(rec)


@pytest.mark.parametrize("kw,name,unit,allowed", [
    (dict(contact_modulus=1e20), "contact_modulus", "Pa", "(0, 1e+13] Pa"),
    (dict(bond_modulus=1e20), "bond_modulus", "Pa", "(0, 1e+13] Pa"),
    (dict(contact_modulus=math.inf), "contact_modulus", "Pa", "(0, 1e+13] Pa"),
    (dict(bond_modulus=math.nan), "bond_modulus", "Pa", "(0, 1e+13] Pa"),
    (dict(contact_modulus=0.0), "contact_modulus", "Pa", "(0, 1e+13] Pa"),
    (dict(density=math.inf), "density", "kg/m³", "(0, 100000] kg/m³"),
    (dict(density=math.nan), "density", "kg/m³", "(0, 100000] kg/m³"),
    (dict(density=-2630.0), "density", "kg/m³", "(0, 100000] kg/m³"),
    (dict(density=1e6), "density", "kg/m³", "(0, 100000] kg/m³"),
    (dict(contact_stiffness_ratio=math.inf), "contact_stiffness_ratio", None,
     "(0, 1000] (dimensionless)"),
    (dict(friction=math.inf), "friction", None, "[0, 100] (dimensionless)"),
    (dict(radius_multiplier=math.nan), "radius_multiplier", None, "(0, 10] (dimensionless)"),
    (dict(unload_alpha=2.0), "unload_alpha", None, "(0, 1] (dimensionless)"),
    (dict(moment_factor=-0.5), "moment_factor", None, "[0, 1] (dimensionless)"),
])
def test_material_refuses_blow_ups_naming_parameter_unit_and_range(kw, name, unit, allowed):
    """A modulus of 1e20 Pa, an infinite or NaN density or modulus (issue 17, §2 "bounded
    blow-ups") are refused when the material is made, before any scene is built or stepped:
    one line naming the parameter, its unit and the allowed range."""
    with pytest.raises(ValueError) as e:
        Material(**kw)
    msg = str(e.value)
    assert msg.startswith(f"Material {name} = ") and msg.endswith(f"is out of range: allowed "
                                                                  f"{allowed}")
    if unit is not None:
        assert f" {unit} is out of range" in msg
    assert "\n" not in msg
    # dataclasses.replace (genesis imposes its density so) checks as well
    with pytest.raises(ValueError, match=f"Material {name} = "):
        dataclasses.replace(Material(), **kw)


def test_material_refuses_a_non_number():
    with pytest.raises(ValueError, match=r"Material density must be a number, got 'x'; "
                                         r"allowed \(0, 100000\] kg/m³"):
        Material(density="x")


def test_the_project_materials_pass_the_ranges():
    """The materials the project uses: Table 2.1, the soft test moduli (1e3 Pa), frictions up
    to 10, the YADE comparison's (kn/ks = 0.4, no moment contribution), the bounds
    themselves."""
    Material()
    Material(contact_modulus=1e3, friction=0.0, bond_stiffness_ratio=1.0)
    Material(friction=10.0)
    Material(moment_factor=0.5)
    Material(contact_modulus=50e9, contact_stiffness_ratio=1 / 0.4, bond_modulus=50e9,
             bond_stiffness_ratio=1 / 0.4, radius_multiplier=1.0, density=2630.0,
             moment_factor=0.0)
    Material(contact_modulus=1e13, bond_modulus=1e-3, density=1e5, friction=100.0,
             unload_alpha=1.0, moment_factor=1.0, radius_multiplier=10.0,
             contact_stiffness_ratio=1e3, bond_stiffness_ratio=1e-3)


def test_force_balance_wall_speeds_up_while_balanced_and_slows_while_not():
    """Section A.5's control (walls.move_walls): a loading plane moving down at 0.04 m/s
    held to the reactions of two supports. Balanced (top 10 N, supports 4.9 + 5 N, within 5 %)
    its speed fraction grows by the rate per step up to the ramp; unbalanced (supports 2 + 2 N)
    it shrinks by the factor 1 − rate; a wall list with a bad partner is refused."""
    import jax.numpy as jnp

    from jaxdem.physics.walls import BALANCE, build_walls, move_walls

    walls = [Wall.plane((0.0, 1.0), (0.0, -1.0), velocity=(0.0, -0.04), balance_with=(1, 2),
                        balance_rate=0.1),
             Wall.plane((-1.0, 0.0), (0.0, 1.0)), Wall.plane((1.0, 0.0), (0.0, 1.0))]
    specs, wp, ws = build_walls(walls, 4, 2, jnp.float64)
    assert specs[0].control == BALANCE and specs[0].partners == (1, 2)

    def after(force_y, steps, ramp=1.0, state=ws):
        # the particles push the top wall up and the supports down
        f = jnp.asarray([[0.0, force_y[0]], [0.0, -force_y[1]], [0.0, -force_y[2]]])
        for _ in range(steps):
            state = move_walls(specs, wp, state.set(force=f), jnp.asarray(ramp), 1e-6)
        return state

    up = after((10.0, 4.9, 5.0), 3)
    assert float(up.vel[0, 1]) == pytest.approx(-0.04 * 0.3)
    assert float(after((10.0, 4.9, 5.0), 30).vel[0, 1]) == pytest.approx(-0.04)
    assert float(after((10.0, 4.9, 5.0), 30, ramp=0.5).vel[0, 1]) == pytest.approx(-0.02)
    down = after((10.0, 2.0, 2.0), 2, state=up)
    assert float(down.vel[0, 1]) == pytest.approx(-0.04 * 0.3 * 0.81)
    # the supports do not move; the top wall's displacement is the sum of its steps
    assert float(jnp.abs(down.vel[1:]).max()) == 0.0
    assert float(down.disp[0, 1]) == pytest.approx(-0.04 * 1e-6 * (0.1 + 0.2 + 0.3 + 0.27
                                                                    + 0.243))
    with pytest.raises(ValueError, match="balance_with"):
        build_walls([dataclasses.replace(walls[0], balance_with=(0, 5))] + walls[1:], 4, 2,
                    jnp.float64)
    with pytest.raises(ValueError, match="balance_tolerance"):
        build_walls([dataclasses.replace(walls[0], balance_tolerance=0.0)] + walls[1:], 4, 2,
                    jnp.float64)
