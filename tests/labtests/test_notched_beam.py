"""Appendix A's 2D notched beam end to end on a tiny beam (the shipped 25 × 50 mm rectangle
turned on its side: 50 mm long, 25 mm deep, 212 disks), and its geometry."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import SMALL_2D

from jaxdem.analysis import acoustic_emission as ae
from jaxdem.labtests.bending import notch_crossings
from jaxdem.labtests.notched_beam import (
    NotchedBeam,
    appendix_a_material,
    appendix_a_strengths,
    default_loading,
    nose_height,
    notch_zone,
    notched_beam,
    prepare,
)
from jaxdem.labtests.setup import Setup
from jaxdem.specimens.assembly import Assembly, load


@pytest.fixture(scope="module")
def beam() -> Assembly:
    a = load(SMALL_2D)
    return Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, a.density, dict(a.info))


def test_nose_touches_the_top():
    """A cylinder of radius 2 mm over two disks: its centre where it first touches the
    higher reach, √((R + r)² − dx²) above the disk's centre."""
    a = Assembly(np.array([[0.0, 0.0], [3e-3, 1e-3]]), np.array([1e-3, 1e-3]),
                 np.zeros((0, 2), int))
    want = max(0.0 + 3e-3, 1e-3 + math.sqrt(9e-6 - 9e-6))
    assert nose_height(a, 0.0, 2e-3) == pytest.approx(want)
    assert nose_height(a, 3e-3, 2e-3) == pytest.approx(4e-3)


def test_check_refuses_an_uncut_crack(beam):
    test = NotchedBeam(span=0.04, crack_depth=0.0025)
    s = Setup(beam, beta=0.1, material=appendix_a_material(), strengths=appendix_a_strengths())
    with pytest.raises(ValueError, match="cross the initial crack"):
        test.check(s)
    cut = prepare(beam, test)
    assert cut.info["notch_bonds_removed"] == int(
        notch_crossings(beam, cut.info["notch_x_m"], 0.0025, ("bottom",)).sum()) > 0
    NotchedBeam(span=0.04, crack_depth=0.0025).check(Setup(cut, beta=0.1))
    with pytest.raises(ValueError, match="stripe"):
        NotchedBeam(crack_depth=0.0025, span=0.049).check(Setup(cut, beta=0.1))


def test_tiny_notched_beam_end_to_end(beam):
    """Load rises and falls; CMOD opens; the peak's AE catalog and the end's: one event per
    damaged bond, energies summing to the bonds' dissipation (Eq. 40), broken bonds among
    them, and FPZ read-outs within the beam."""
    loading = dataclasses.replace(default_loading(), max_steps=20_000)
    ds = notched_beam(beam, span=0.04, crack_depth=0.0025, loading=loading)
    at = ds.attrs
    assert at["unstable"] == 0 and at["peak_load_n_per_m"] > 0
    k = at["peak_index"]
    assert float(ds["load"].values[k]) == pytest.approx(float(ds["load"].max()))
    assert float(ds["load"].values[-1]) < 0.7 * at["peak_load_n_per_m"]
    assert at["cmod_at_peak_m"] > 0 and float(ds["cmod"].values[-1]) > at["cmod_at_peak_m"]
    n_ev = ds.sizes["event"]
    assert n_ev == int(ds.n_damaged.values[-1]) + int(np.sum(ds.crack_damage.values == 0))
    assert int(np.sum(ds.ae_break_step.values >= 0)) == ds.sizes["crack"]
    assert set(ds.ae_kind.values) <= {ae.SOFTENING, ae.TENSION, ae.SHEAR}
    assert np.all(ds.ae_step.values >= 0) and np.all(np.diff(ds.ae_step.values) >= 0)
    assert at["ae_total_count"] == n_ev
    assert at["ae_total_energy_j"] == pytest.approx(float(ds.ae_energy.sum()))
    assert at["peak_n_events"] <= n_ev and at["peak_catalog_step"] >= int(ds.step.values[k])
    assert 0 < at["peak_fpz_width_m"] <= at["length_m"] + 2 * at["grain_m"]
    assert 0 < at["end_fpz_length_m"] <= at["depth_m"] + 2 * at["grain_m"]
    assert at["end_crack_tip_m"] <= at["depth_m"]
    # the zone grown from the notch tip is a part of the peak's events, within the beam
    assert 0 < at["peak_zone_n_events"] <= at["peak_n_events"]
    assert 0 < at["peak_zone_width_m"] <= at["length_m"] + 2 * at["grain_m"]
    assert 0 < at["peak_zone_length_m"] <= at["depth_m"] + 2 * at["grain_m"]



def test_eccentric_notch_under_force_balance(beam):
    """Section A.5 on the tiny beam: the notch at s = ζ S/2 (ζ = 0.33) off mid-span, the
    cylinder held to the supports' reactions within 5 %. The crack is cut and read where the
    notch is; before the peak the load and the reactions differ by at most 10 % of the peak
    after the ramp; the cylinder travels less than at its constant speed in the same steps;
    the process zone grows from the eccentric tip. A notch off the span is refused."""
    loading = dataclasses.replace(default_loading(), max_steps=40_000)
    s = 0.33 * 0.02
    ds = notched_beam(beam, span=0.04, crack_depth=0.0025, loading=loading, notch_offset=s,
                      force_balance=0.05)
    at = ds.attrs
    lo, hi = beam.bounds()
    assert at["crack_x_m"] == pytest.approx(0.5 * float(lo[0] + hi[0]) + s, abs=1e-12)
    assert at["notch_offset_m"] == s and at["force_balance_tolerance"] == 0.05
    assert at["unstable"] == 0 and at["peak_load_n_per_m"] > 0
    k = at["peak_index"]
    steps = np.asarray(ds.step.values)
    after_ramp = steps >= loading.ramp_steps
    imbalance = np.abs(ds["load"].values - ds["reaction"].values) / at["peak_load_n_per_m"]
    assert imbalance[: k + 1][after_ramp[: k + 1]].max() <= 0.10
    nominal = loading.velocity * at["dt_s"] * (steps[k] - 0.5 * loading.ramp_steps)
    assert at["deflection_at_peak_m"] < 0.9 * nominal
    assert 0 < at["peak_zone_n_events"] <= at["peak_n_events"]
    with pytest.raises(ValueError, match="notch_offset"):
        notched_beam(beam, span=0.04, crack_depth=0.0025, notch_offset=0.021)

def test_notch_zone_leaves_out_events_not_chained_to_the_tip():
    """Events in a 6 × 10 mm block from a notch tip 4 mm above the mouth (x_c = 20 mm, mouth
    at y = 1 mm), plus one event under the loading nose and one at a support: the zone is the
    block (width and length its extent plus one grain of 1 mm), its crack tip the highest
    broken event above the mouth; in 3D the thickness (z) does not widen
    it; with no event near the tip the zone is empty."""
    g, xc, y0, a = 1e-3, 20e-3, 1e-3, 4e-3
    xs = np.arange(-3e-3, 3e-3 + 1e-12, 0.5e-3)
    ys = np.arange(0.0, 10e-3 + 1e-12, 0.5e-3)
    block = np.array([(xc + x, y0 + a + y) for y in ys for x in xs])
    far = np.array([[xc, y0 + 25e-3], [xc - 18e-3, y0]])
    pos = np.vstack([block, far])
    broken = np.zeros(len(pos), bool)
    broken[: 3 * len(xs)] = True  # the block's three lowest rows broke
    z = notch_zone(pos, broken, xc, y0, a, g)
    assert z["zone_n_events"] == len(block)
    assert z["zone_width_m"] == pytest.approx(7e-3)
    assert z["zone_length_m"] == pytest.approx(11e-3)  # the block's 10 mm plus one grain
    assert z["zone_crack_tip_m"] == pytest.approx(a + 1e-3)
    thick = np.array([(x, y, t) for x, y in block for t in (0.0, 5e-3, 10e-3)])
    z3 = notch_zone(thick, np.zeros(len(thick), bool), xc, y0, a, g)
    assert z3["zone_n_events"] == len(thick) and z3["zone_width_m"] == pytest.approx(7e-3)
    assert math.isnan(z3["zone_crack_tip_m"])
    none = notch_zone(far, np.zeros(2, bool), xc, y0, a, g)
    assert none["zone_n_events"] == 0 and math.isnan(none["zone_width_m"])


def beam3d() -> Assembly:
    """A 3D beam 25 × 17 × 16.5 mm (x × y × z, 382 spheres) carved from the shipped
    20 × 25 mm cylinder (its axis turned to x)."""
    from jaxdem.specimens.assembly import carve_box
    from jaxdem.specimens.shipped import shipped_path

    c = carve_box(load(shipped_path("cyl3d_20x25mm_seed0.nc")), (0.003, 0.003, -1.0),
                  (0.017, 0.017, 1.0))
    return Assembly(c.position[:, [2, 1, 0]].copy(), c.radius, c.bonds, c.density,
                    dict(c.info))


def test_3d_notch_plane_and_walls():
    """3D: two layers of the 2D grid of test_cmod_crack along z; the notch plane x = 2 mm,
    2 mm deep, cuts the bonds 0-1 and the diagonal 0-4 of both layers and nothing between
    the layers. The 3D beam's cylinder lies along z and its supports span the thickness."""
    x2 = np.array([(1, 1), (3, 1), (5, 1), (1, 3), (3, 3), (5, 3)], float) * 1e-3
    pos = np.vstack([np.c_[x2, np.full(6, 1e-3)], np.c_[x2, np.full(6, 3e-3)]])
    b2 = np.array([[0, 1], [1, 2], [3, 4], [4, 5], [0, 3], [1, 4], [2, 5], [0, 4]])
    bonds = np.vstack([b2, b2 + 6, np.c_[np.arange(6), np.arange(6) + 6]])
    a = Assembly(pos, np.full(12, 1e-3), bonds)
    cut = np.flatnonzero(notch_crossings(a, 2e-3, 2e-3, ("bottom",)))
    assert set(cut) == {0, 7, 8, 15}
    b = beam3d()
    test = NotchedBeam(span=0.018, crack_depth=0.004)
    s = Setup(prepare(b, test), beta=0.1)
    g = test.geometry(s)
    lo, hi = b.bounds()
    assert g.dim == 3 and g.thickness == pytest.approx(float(hi[2] - lo[2]))
    st = test.stage(s, g, "load", None)
    nose, left, right = st.walls
    assert nose.kind == "cylinder" and nose.normal == (0.0, 0.0, 1.0) and not nose.inside
    assert nose.velocity == (0.0, -0.04, 0.0)
    assert left.half_extent == (g.thickness, g.support_half)
    assert st.probes.shape == (1, b.n_particles, 3)


@pytest.mark.slow
def test_tiny_3d_notched_beam_end_to_end():
    """The 3D beam (weak bonds, 1 MPa, so that it breaks in a few thousand steps): a peak,
    an opening CMOD, AE events, a load in N."""
    from jaxdem.physics.materials import Strength

    loading = dataclasses.replace(default_loading(), max_steps=20_000)
    ds = notched_beam(beam3d(), span=0.018, crack_depth=0.004, loading=loading,
                      strengths=(Strength.gaussian(1e6, 1e5), Strength.gaussian(1e7, 1e6)))
    at = ds.attrs
    assert at["unstable"] == 0 and at["peak_load_n"] > 0 and ds["load"].attrs["units"] == "N"
    assert at["assembly_notch_bonds_removed"] > 0
    assert at["cmod_at_peak_m"] > 0 and at["ae_total_count"] >= at["end_n_broken"] > 0
