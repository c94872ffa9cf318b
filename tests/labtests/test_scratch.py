"""The scratch test (Chapter V, MODEL.md §14.7): the cutter's walls for θ = 15°, the rake face
at depth d, the debris removal of the L cutter, and a tiny cut end to end on the shipped
24 × 12 × 12 mm prism (405 spheres)."""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import pytest

from jaxdem.analysis import cutting
from jaxdem.engine.loop import StopRun
from jaxdem.labtests.cutter import (
    CutterShape,
    cutter_walls,
    face_x,
    fixed_faces,
    rake_direction,
    rake_normal,
)
from jaxdem.labtests.runner import stage_scene
from jaxdem.labtests.scratch import Scratch, remove_debris, scratch, scratch_material
from jaxdem.labtests.setup import Setup
from jaxdem.physics.walls import build_walls, wall_geometry
from jaxdem.specimens.assembly import load
from jaxdem.specimens.layer import Layer
from jaxdem.specimens.shipped import shipped_path

TH = math.radians(15.0)


def _gap(wall, point, radius=1e-4):
    specs, wp, ws = build_walls([wall], 1, 3, jnp.float64)
    x = tuple(jnp.asarray([c]) for c in point)
    gap, n = wall_geometry(specs[0], 0, wp, ws, x, jnp.asarray([radius]))
    return float(gap[0]), np.array([float(c[0]) for c in n])


def test_rake_face_normal_and_position_at_depth():
    """θ = 15°: the rake normal (cos θ, 0, sin θ) ⟂ the face (−sin θ, 0, cos θ); the tip at
    z = H − d; a point on the face d above the tip lies at x = tip − d tan θ (gap −r there);
    the bottom faces down; the L cutter has two walls, the box six, all facing out."""
    assert rake_normal(TH) == pytest.approx([math.cos(TH), 0, math.sin(TH)])
    assert rake_normal(TH) @ rake_direction(TH) == pytest.approx(0.0, abs=1e-15)
    H, d, w, tip = 0.05, 0.01, 0.02, 0.003
    shape = CutterShape("L", d, w, 0.0125, TH, 2 * d, d)
    walls = cutter_walls(shape, tip, H, 5.0)
    assert len(walls) == 2
    face, bottom = walls
    assert face.kn_factor == 100.0 and face.friction == 0.5
    assert face.velocity == (5.0, 0.0, 0.0)
    assert np.asarray(face.normal) == pytest.approx(rake_normal(TH))
    assert bottom.normal == (0.0, 0.0, -1.0)
    # on the face at the free surface z = H (d above the tip), across the cutter's middle
    x_surf = face_x(shape, tip, H, H)
    assert x_surf == pytest.approx(tip - d * math.tan(TH))
    r = 1e-4
    # behind the face (inside the cutter) nothing is touched
    g, _ = _gap(face, np.array([x_surf, 0.0125, H]) - 0.5 * r * rake_normal(TH), r)
    assert g > 0
    # a particle touching the face from the rock's side, 1 mm off it along the normal
    p = np.array([x_surf, 0.0125, H]) + 1e-3 * rake_normal(TH)
    g, n = _gap(face, p, r)
    assert g == pytest.approx(1e-3 - r)
    assert n == pytest.approx(rake_normal(TH))
    # past the cutter's width the face does not reach
    g, _ = _gap(face, (x_surf + 1e-4, 0.0125 + 0.5 * w + 2e-3, H), r)
    assert g > 1e-3
    # the bottom at the tip's height, behind the tip
    g, n = _gap(bottom, (tip - 0.5 * d, 0.0125, H - d - 2e-4), r)
    assert g == pytest.approx(2e-4 - r) and n == pytest.approx([0, 0, -1])
    box = cutter_walls(CutterShape("box", d, w, 0.0125, TH, 2 * d, d), tip, H, 5.0)
    assert [tuple(np.round(b.normal, 12)) for b in box[2:]] == [
        (0, -1, 0), (0, 1, 0), (-1, 0, 0), (0, 0, 1)]


def test_fixed_faces_hold_bottom_far_end_and_sides():
    """Four frictionless walls of the particles' stiffness, normals into the prism."""
    walls = fixed_faces(0.1, 0.025, 0.05, 2e-3, 0.02)
    assert [w.normal for w in walls] == [(0, 0, 1.0), (-1.0, 0, 0), (0, 1.0, 0), (0, -1.0, 0)]
    assert all(w.friction == 0.0 and w.kn_factor == 1.0 for w in walls)
    g, _ = _gap(walls[1], (0.1 - 1e-3, 0.01, 0.06), 1e-3)  # the far end, above the top
    assert g == pytest.approx(0.0, abs=1e-12)


@pytest.fixture(scope="module")
def prism():
    return load(shipped_path("prism3d_24x12x12mm_seed0.nc"))


def _setup(prism, **kw):
    mat, strengths = scratch_material("S1")
    return Setup(prism, material=mat, strengths=strengths, **kw)


def test_debris_removal_moves_unbonded_particles_outside(prism):
    """A particle above the top with all its bonds broken goes to the first graveyard slot,
    held at rest; one above the top that still has a bond stays; the reference positions
    (where the catalog puts cracks) do not change."""
    test = Scratch("L", depth=3e-3, width=6e-3, distance=4e-3)
    setup = _setup(prism)
    sc, geo = stage_scene(test, setup)
    st = sc.state
    i, j = np.asarray(sc.params.bonds.i), np.asarray(sc.params.bonds.j)
    free_p, held_p = int(i[0]), int(j[-1])
    assert free_p != held_p
    broken = (i == free_p) | (j == free_p)
    bs = np.where(broken, 7, np.asarray(st.bonds.break_step))
    disp = np.asarray(st.particles.disp).copy()
    ref = np.asarray(st.particles.ref)
    for p in (free_p, held_p):
        disp[p] = np.array([0.01, 0.006, 0.02]) - ref[p]  # 8 mm above the top
    st = st.set(bonds=st.bonds.set(break_step=jnp.asarray(bs)),
                particles=st.particles.set(disp=jnp.asarray(disp)))
    out = remove_debris(geo)(sc, st)
    x = np.asarray(out.particles.ref) + np.asarray(out.particles.disp)
    assert x[free_p] == pytest.approx(geo.graveyard[0])
    assert x[held_p] == pytest.approx([0.01, 0.006, 0.02])
    assert bool(out.particles.fixed[free_p].all()) and not bool(out.particles.fixed[held_p].any())
    assert np.asarray(out.particles.ref) == pytest.approx(ref)
    # the graveyard is beyond the far end, farther apart than the contact cutoff
    g = geo.graveyard
    assert g[:, 0].min() > geo.length + 3 * geo.max_radius
    assert np.min(np.diff(np.unique(g[:, 0]))) > 2 * geo.max_radius
    # a full graveyard ends the cut (StopRun, which keeps the records) and moves nothing
    full = dataclasses.replace(geo, graveyard=geo.graveyard[:0])
    with pytest.raises(StopRun, match="graveyard is full at step 0 \\(0 slots, 0 taken, 1 "
                                      "more debris particles\\)"):
        remove_debris(full)(sc, st)


def test_scratch_refuses_a_cut_deeper_than_the_prism(prism):
    with pytest.raises(ValueError, match="depth"):
        Scratch("L", depth=0.02).check(_setup(prism))
    with pytest.raises(ValueError, match="width"):
        Scratch("L", depth=3e-3, width=0.02).check(_setup(prism))


def test_a_middle_layer_takes_its_moduli_and_its_strengths(prism):
    """A hard layer (Table 5.7: E_c = Ē_c = 7.2 GPa, σ̄_c = 52, τ̄_c = 520 MPa) across the
    middle of the prism (§5.6.1): its particles' contacts are 1.44× S1's, the bonds with an end
    in it draw the layer's strengths, every other bond keeps the homogeneous prism's."""
    layer = Layer.centred(12e-3, 6e-3)
    setup = _setup(prism)
    plain, _ = stage_scene(Scratch("L", depth=3e-3, width=6e-3), setup)
    test = Scratch("L", depth=3e-3, width=6e-3, layer=layer, layer_material="hard")
    test.check(setup)
    sc, _ = stage_scene(test, setup)
    inside = layer.particles(prism.position)
    zone = layer.bonds(prism.position, prism.bonds)
    assert 0 < inside.sum() < prism.n_particles and zone.sum() > 0
    ratio = np.asarray(sc.params.kn_self) / np.asarray(plain.params.kn_self)
    np.testing.assert_allclose(ratio[inside], 1.44, rtol=1e-12)
    np.testing.assert_allclose(ratio[~inside], 1.0, rtol=1e-12)
    t0, t1 = np.asarray(plain.params.bonds.tau_c), np.asarray(sc.params.bonds.tau_c)
    np.testing.assert_array_equal(t1[~zone], t0[~zone])
    assert np.all(np.abs(t1[zone] - 520e6) < 5 * 5.2e6)
    # the interface bonds (one end inside) take the layer's strengths too
    one_end = inside[prism.bonds[:, 0]] ^ inside[prism.bonds[:, 1]]
    assert one_end.sum() > 0 and np.all(np.abs(t1[one_end] - 520e6) < 5 * 5.2e6)


def test_the_valley_of_a_layered_cut_is_read_past_the_ramp(prism):
    """A record that starts with the cutter's ramp (s advancing non-uniformly) and holds a
    4 kN dip over 40–60 mm on a flat 10 kN: the valley is read within 10–70 mm, its bottom in
    the dip and its depth the dip's (the whole record is not uniform in s, so it cannot be
    filtered as one)."""
    test = Scratch("L", depth=3e-3, width=6e-3, layer=Layer(10e-3, 14e-3), valley_cutoff=5e-3)
    setup = _setup(prism)
    geo = test.geometry(setup)
    ramp = np.array([0.0, 1e-6, 4e-6, 1e-5])
    s = np.concatenate([ramp, np.arange(2e-5, 0.08, 2e-5)])
    f = 10e3 - 4e3 * np.exp(-(((s - 0.05) / 0.006) ** 2))
    out = test.readouts({"distance": s, "force_h": f, "force_v": 0.5 * f}, {}, {}, geo, setup)
    assert 0.045 < out["valley_bottom_m"] < 0.055
    assert out["valley_dip_n"] == pytest.approx(4e3, rel=0.1)
    assert out["layer_stiffness_factor"] == 0.56 and out["n_layer_particles"] > 0


def test_a_layer_outside_the_prism_or_of_another_kind_is_refused(prism):
    with pytest.raises(ValueError, match="layer"):
        Scratch("L", depth=3e-3, layer=Layer(20e-3, 30e-3)).check(_setup(prism))
    mat, strengths = scratch_material("S1")
    other = Setup(prism, material=dataclasses.replace(mat, friction=0.3), strengths=strengths)
    with pytest.raises(ValueError, match="layer_material 'soft'"):
        Scratch("L", depth=3e-3, layer=Layer(10e-3, 14e-3)).check(other)
    with pytest.raises(ValueError, match="material must be one of"):
        Scratch("L", depth=3e-3, layer=Layer(10e-3, 14e-3), layer_material="granite")
    # the layer takes the prism's contact convention: a literal-contact prism is accepted
    literal = Setup(prism, material=dataclasses.replace(mat, contact_3d="literal"),
                    strengths=strengths)
    assert Scratch("L", depth=3e-3, layer=Layer(10e-3, 14e-3)).layer_factor(literal) == 0.56


def test_tiny_cut_end_to_end(prism):
    """An L cut 3 mm deep, 6 mm wide at 5 m/s over 1 mm of the 24 mm prism: s advances V_x dt
    per step; the rock pushes the cutter back (F_h > 0 once it bites) and bonds break; E and
    S are the window means over w d (no record falls in the thesis' windows here: NaN)."""
    ds = scratch(prism, cutter="L", depth=3e-3, width=6e-3, velocity=5.0, distance=1e-3)
    s, fh = ds["distance"].values, ds["force_h"].values
    assert ds.attrs["stopped_by"] == "stop condition"
    assert s[-1] >= 1e-3
    ramp = ds.attrs["ramp_steps"]
    late = ds["step"].values > ramp
    v = np.diff(s[late]) / np.diff(ds["time"].values[late])
    assert v == pytest.approx(5.0, rel=1e-9)
    assert fh.max() > 0 and ds["n_broken"].values[-1] > 0
    assert math.isnan(ds.attrs["mean_force_h_5_3_n"])
    fh_mean = cutting.window_mean(s, fh, (0.0, 1e-3))
    assert cutting.specific_energy(fh_mean, 6e-3, 3e-3) == pytest.approx(fh_mean / 18e-6)
