"""The bending tests of Chapter IV (jaxdem.labtests.bending) on small beams carved from the
shipped rectangles (turned on their side: x along the beam): stripes and supports where the
set-up puts them, the rebar and elastic-bond masks, the notch, the nominal-strength formulas
(Eqs. 31, 32), the crack orientation histogram on hand-made cracks (Section 4.6), and one
short three-point bending run."""

import dataclasses
import math

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402

from jaxdem.analysis.crack_orientation import (  # noqa: E402
    crack_angles,
    orientation_histogram,
    result_orientation_histogram,
)
from jaxdem.labtests import Bending, bending  # noqa: E402
from jaxdem.labtests.bending import (  # noqa: E402
    chapter4_material,
    chapter4_strengths,
    cut_notches,
    default_length,
    default_loading,
    friction_gap_problem,
    lost_without_fracture,
    nominal_strength,
    notch_crossings,
    rebar,
    rebar_mask,
    spans_supports,
)
from jaxdem.labtests.setup import Setup  # noqa: E402
from jaxdem.specimens.assembly import Assembly, load  # noqa: E402
from jaxdem.specimens.shipped import shipped_path  # noqa: E402


def _beam(name: str) -> Assembly:
    """A shipped W × H rectangle as an H-long, W-deep beam (x and y swapped)."""
    a = load(shipped_path(name))
    return Assembly(a.position[:, ::-1].copy(), a.radius, a.bonds, a.density, dict(a.info))


@pytest.fixture(scope="module")
def small():
    """50 mm long, 25 mm deep, 212 disks."""
    return _beam("rect2d_25x50mm_seed0.nc")


@pytest.fixture(scope="module")
def long_beam():
    """120 mm long, 60 mm deep."""
    return _beam("rect2d_60x120mm_seed0.nc")


def _walls(test, a):
    s = Setup(a, material=chapter4_material(math.inf), strengths=chapter4_strengths(math.inf))
    g = test.geometry(s)
    return s, g, test.stage(s, g, "load", None)


def test_three_point_bending_stripe_and_supports(small):
    s, g, st = _walls(Bending("3pb-rebar"), small)
    lo, hi = small.bounds()
    d = hi[1] - lo[1]
    xc = 0.5 * (lo[0] + hi[0])
    assert g.span == pytest.approx(2 * 0.8 * d)  # λ = S/(2D) = 0.8 by default
    top, left, right = st.walls
    assert top.point[0] == pytest.approx(xc) and top.normal == (0.0, -1.0)
    assert left.point[0] == pytest.approx(xc - 0.5 * g.span)
    assert right.point[0] - left.point[0] == pytest.approx(g.span)
    assert left.normal == right.normal == (0.0, 1.0)
    assert top.velocity == (0.0, -0.04) and left.velocity == right.velocity == (0.0, 0.0)
    assert all(w.friction == 0.5 for w in st.walls)
    # narrow stripes: D/10, at least two mean diameters
    assert top.half_extent[0] == pytest.approx(0.5 * max(0.1 * d, 4 * small.radius.mean()))
    # each touches the beam: no particle beyond it, one on it
    x, y, r = small.position[:, 0], small.position[:, 1], small.radius
    under = np.abs(x - xc) < g.wall_half[0]
    assert np.max(y[under] + r[under]) <= top.point[1] + 1e-12
    assert np.max(y[under] + r[under]) == pytest.approx(top.point[1], abs=1e-9)
    assert left.point[1] == pytest.approx(lo[1], abs=0.5 * r.max())
    # λ = 1.6 on this beam puts the supports off its ends: refused
    with pytest.raises(ValueError, match="past the beam's ends"):
        Bending("3pb-rebar", lam=1.6).check(s)
    with pytest.raises(ValueError, match="span or lam"):
        Bending("3pb-rebar", span=0.03, lam=0.8)


def test_four_point_bending_walls_and_the_variant_without_outer_supports(long_beam):
    lo, hi = long_beam.bounds()
    d, xc = hi[1] - lo[1], 0.5 * (lo[0] + hi[0])
    s, g, st = _walls(Bending("4pb"), long_beam)
    Bending("4pb").check(s)
    assert g.span == pytest.approx(d)  # D/S = 1
    assert g.load_width == pytest.approx(0.02)  # w = 20 mm
    top_in, bottom_in, bottom_left, top_right = st.walls
    assert top_in.point[0] == pytest.approx(xc - 0.5 * d) and top_in.normal == (0.0, -1.0)
    assert bottom_in.point[0] == pytest.approx(xc + 0.5 * d) and bottom_in.normal == (0.0, 1.0)
    assert top_in.half_extent[0] == bottom_in.half_extent[0] == pytest.approx(0.01)
    assert bottom_left.point[0] < top_in.point[0] - 0.01 and bottom_left.normal == (0.0, 1.0)
    assert top_right.point[0] > bottom_in.point[0] + 0.01 and top_right.normal == (0.0, -1.0)
    assert top_in.velocity == (0.0, -0.04)
    assert all(w.velocity == (0.0, 0.0) for w in st.walls[1:])
    assert not st.unbreakable.any()  # intact: no elastic zone
    _, _, st2 = _walls(Bending("4pb", outer_supports=False), long_beam)
    assert len(st2.walls) == 2
    with pytest.raises(ValueError, match="outer_supports"):
        Bending("3pb-rebar", outer_supports=False)


def test_the_variant_without_outer_supports_needs_the_stripes_friction_to_hold_the_beam(
        long_beam):
    """Rigid-body statics: the two stripes' loads P, a gap g = S − w apart, make a couple P g
    that only their friction (at most μ_w P each, a depth D apart) balances: g ≤ μ_w D."""
    d = 0.06  # D [m]; one stripe on top, one below, centres 60 mm apart
    for w, mu, held in ((0.020, 0.5, False), (0.030, 0.5, True), (0.0299, 0.5, False),
                        (0.040, 0.5, True), (0.040, 0.0, False), (0.060, 0.0, True)):
        walls = [(0.1, -1.0, 0.5 * w), (0.16, 1.0, 0.5 * w)]
        why = friction_gap_problem(walls, d, mu)
        assert (why is None) == held, (w, mu, why)
    assert "mm" in friction_gap_problem([(0.1, -1.0, 0.01), (0.16, 1.0, 0.01)], d, 0.5)
    # the full four-point layout and three-point bending are held by their supports
    three = [(0.1, -1.0, 0.003), (0.05, 1.0, 0.003), (0.15, 1.0, 0.003)]
    assert friction_gap_problem(three, d, 0.0) is None
    # the test refuses the variant on the 60 mm deep beam (S = D) with w = 20 mm, not 40 mm
    s = Setup(long_beam, material=chapter4_material(math.inf),
              strengths=chapter4_strengths(math.inf))
    with pytest.raises(ValueError, match="friction"):
        Bending("4pb", outer_supports=False).check(s)
    Bending("4pb", outer_supports=False, load_width=0.04).check(s)
    Bending("4pb", load_width=0.02).check(s)  # with its outer supports


def test_a_load_that_falls_away_with_few_bonds_broken_is_no_fracture():
    rise = np.linspace(0.0, 1e6, 50)
    slid = np.r_[rise, np.linspace(1e6, 0.1e6, 20)]  # down to 10 % of the peak
    # a 100 mm ligament of 2.5 mm particles: a crack across it breaks about 40 bonds
    assert lost_without_fracture(slid, 2, 0.1, 2.5e-3, 0.7)
    assert lost_without_fracture(slid, 19, 0.1, 2.5e-3, 0.7)
    assert not lost_without_fracture(slid, 20, 0.1, 2.5e-3, 0.7)  # half a crack: fracture
    assert lost_without_fracture(slid, 30, 0.2, 2.5e-3, 0.7)  # a deeper beam needs 40
    held = np.r_[rise, np.linspace(1e6, 0.4e6, 20)]  # 40 %: above half of 0.7
    assert not lost_without_fracture(held, 0, 0.1, 2.5e-3, 0.7)
    assert lost_without_fracture(np.r_[slid, np.nan], 0, 0.1, 2.5e-3, 0.7)  # NaN past the end
    assert not lost_without_fracture(np.zeros(5), 0, 0.1, 2.5e-3, 0.7)


def test_the_outer_supports_overhang_sets_their_distance_from_the_ends(long_beam):
    lo, hi = long_beam.bounds()
    dbar = 2.0 * long_beam.radius.mean()
    for o in (None, 0.01):
        _, g, st = _walls(Bending("4pb", outer_overhang=o), long_beam)
        _, _, bottom_left, top_right = st.walls
        want = dbar if o is None else o  # one mean diameter unless given
        assert bottom_left.point[0] - bottom_left.half_extent[0] == pytest.approx(lo[0] + want)
        assert top_right.point[0] + top_right.half_extent[0] == pytest.approx(hi[0] - want)
    # a made beam is longer by twice the overhang over one mean diameter
    args = (0.1, 0.1, 0.02, 0.01, 2.46e-3)
    assert default_length("4pb", *args, overhang=0.025) - default_length("4pb", *args) == \
        pytest.approx(2 * (0.025 - 2.46e-3))
    for bad in (dict(kind="3pb-rebar"), dict(kind="4pb", outer_supports=False)):
        with pytest.raises(ValueError, match="outer_overhang"):
            Bending(outer_overhang=0.01, **bad)


def test_rebar_mask_is_the_bottom_layer_thickened_until_it_spans(small, long_beam):
    for a in (small, long_beam):
        s = Setup(a)
        t = Bending("3pb-rebar")
        g = t.geometry(s)
        mask, thick, spans = rebar(a, g)
        lo = a.bounds()[0][1]
        dbar = 2 * a.radius.mean()
        layer = a.position[:, 1] <= lo + thick
        hand = layer[a.bonds[:, 0]] & layer[a.bonds[:, 1]]
        np.testing.assert_array_equal(mask, hand)
        np.testing.assert_array_equal(t.unbreakable(s, g), hand)
        assert spans and dbar <= thick <= 3 * dbar
        assert spans_supports(a, mask, g.wall_x[1], g.wall_x[2])
        # one diameter alone leaves gaps along these beams (docs/bending.md)
        one = rebar_mask(a, lo, dbar)
        assert not spans_supports(a, one, g.wall_x[1], g.wall_x[2])
        assert one.sum() < mask.sum()
    # the small beam: 18 bonds in one diameter, 22 once 1.25 diameters thick
    g = Bending("3pb-rebar").geometry(Setup(small))
    assert rebar_mask(small, small.bounds()[0][1], g.mean_diameter).sum() == 18
    mask, thick, _ = rebar(small, g)
    assert thick == pytest.approx(1.25 * g.mean_diameter) and mask.sum() == 22
    # a fixed thickness is kept as given
    fixed = Bending("3pb-rebar", rebar_thickness=float(g.mean_diameter))
    assert fixed.unbreakable(Setup(small), g).sum() == 18


def test_notch_cut_and_elastic_zones(long_beam):
    a = long_beam
    lo, hi = a.bounds()
    d, xc = hi[1] - lo[1], 0.5 * (lo[0] + hi[0])
    depth = d / 6
    cross = notch_crossings(a, xc, depth)
    # by hand: bonds whose centre line crosses x = xc within a of the top or bottom face
    p, q = a.position[a.bonds[:, 0]], a.position[a.bonds[:, 1]]
    hand = 0
    for pi, qi in zip(p, q, strict=True):
        if min(pi[0], qi[0]) < xc <= max(pi[0], qi[0]):
            y = pi[1] + (xc - pi[0]) * (qi[1] - pi[1]) / (qi[0] - pi[0])
            hand += y >= hi[1] - depth or y <= lo[1] + depth
    assert cross.sum() == hand > 0
    cut = cut_notches(a, depth)
    assert cut.n_bonds == a.n_bonds - hand and cut.n_particles == a.n_particles
    assert cut.info["notch_bonds_removed"] == hand
    test = Bending("4pb-notched", notch_depth=depth)
    with pytest.raises(ValueError, match="cross the notches"):
        test.check(Setup(a))
    s = Setup(cut)
    test.check(s)
    g = test.geometry(s)
    assert g.span == pytest.approx(0.375 * d)  # the 60/160 mm example
    mask = test.unbreakable(s, g)
    # the zones: within a mean diameter of the inner stripes' x-extent and w + d̄ of the face
    x, y = cut.position[:, 0], cut.position[:, 1]
    zone = np.zeros(cut.n_particles, bool)
    for k in (0, 1):
        zone |= (np.abs(x - g.wall_x[k]) <= g.wall_half[k] + g.mean_diameter) & \
            (np.abs(y - g.wall_y[k]) <= g.load_width + g.mean_diameter)
    np.testing.assert_array_equal(mask, zone[cut.bonds[:, 0]] & zone[cut.bonds[:, 1]])
    assert mask.sum() > 10
    # no elastic bond reaches the ligament between the notch tips
    ends = cut.position[cut.bonds[mask]]
    assert np.all(np.abs(ends[..., 0] - xc) > 0.5 * g.mean_diameter)
    # a notch with a width removes the particles in the slot too
    slot = cut_notches(a, depth, width=0.004)
    assert slot.n_particles < a.n_particles and slot.info["notch_particles_removed"] > 0


def test_nominal_strength_formulas():
    p, d, a = 3.0e5, 0.06, 0.01
    assert nominal_strength("3pb-rebar", p, d) == pytest.approx(p / (2 * 1.0 * d))  # Eq. 31
    assert nominal_strength("4pb-notched", p, d, a) == pytest.approx(p / (d - 2 * a))  # Eq. 32
    assert nominal_strength("4pb", p, d) == pytest.approx(p / d)  # Eq. 32, a = 0
    assert nominal_strength("3pb-rebar", p, d, thickness=2.0) == pytest.approx(p / (4 * d))
    # the curves read the stripe's load and travel from hand-made records
    g = Bending("3pb-rebar").geometry(Setup(_beam("rect2d_25x50mm_seed0.nc")))
    rec = {"wall_load": np.array([[0.0, 0, 0], [1e5, 4e4, 6e4], [2e5, 1e5, 1e5]]),
           "wall_position": np.zeros((3, 3, 2))}
    rec["wall_position"][:, 0, 1] = g.wall_y[0] - np.array([0.0, 1e-5, 2e-5])
    c = Bending("3pb-rebar").curves(rec, g)
    np.testing.assert_allclose(c["deflection"], [0, 1e-5, 2e-5], atol=1e-15)
    np.testing.assert_allclose(c["nominal_stress"], c["load"] / (2 * g.depth))
    np.testing.assert_allclose(c["reaction"], [0, 1e5, 2e5])
    np.testing.assert_allclose(Bending("3pb-rebar").work(c, g), [0, 0.5, 2.0])  # ∫P du


def test_table_4_1_defaults():
    m = chapter4_material(math.inf)
    assert (m.contact_modulus, m.bond_modulus) == (50e9, 50e9)
    assert m.bond_stiffness_ratio == 1.0 and m.contact_stiffness_ratio == 4.0
    n, s = chapter4_strengths(math.inf)
    assert (n.a, n.b, s.a, s.b) == (50e6, 5e6, 20e6, 2e6)
    n, _ = chapter4_strengths(0.1)
    assert (n.a, n.b) == (15e6, 1.5e6)  # Section 4.5.2's β = 0.1
    assert default_loading("4pb").velocity == 0.04
    # the rebar beams stop at 30 % of the peak, the others at 70 %
    assert default_loading("3pb-rebar").stop_fraction == 0.3
    assert default_loading("4pb").stop_fraction == default_loading("4pb-notched").stop_fraction \
        == 0.7
    assert Bending("3pb-rebar").default_loading() == default_loading("3pb-rebar")
    with pytest.raises(ValueError, match="kind"):
        default_loading("5pb")


def test_orientation_histogram_of_hand_made_cracks():
    deg = np.radians
    # bond normals; the crack line is the normal turned by 90°
    angles = np.array([3.0, 92.0, 47.0, 183.0, 272.0, 100.0, 1.0, 359.0])  # off the edges
    normal = np.stack([np.cos(deg(angles)), np.sin(deg(angles))], 1)
    mode = np.array([1, 1, 2, 2, 1, 2, 1, 2])
    np.testing.assert_allclose(crack_angles(normal), [93, 2, 137, 93, 2, 10, 91, 89],
                               atol=1e-9)
    h = orientation_histogram(normal, mode)
    assert len(h["edges_deg"]) == 21 and h["edges_deg"][-1] == 180.0
    want_t = np.zeros(20, int)
    want_s = np.zeros(20, int)
    for a, m in zip([93, 2, 137, 93, 2, 10, 91, 89], mode, strict=True):
        (want_t if m == 1 else want_s)[int(a // 9)] += 1
    np.testing.assert_array_equal(h["tensile"], want_t)
    np.testing.assert_array_equal(h["shear"], want_s)
    assert h["n_tensile"] == 4 and h["n_shear"] == 4
    hn = orientation_histogram(normal, mode, of="normal", bins=4)
    # normals mod 180: 3, 92, 47, 3, 92, 100, 1, 179 in 45° buckets
    np.testing.assert_array_equal(hn["total"], [3, 1, 3, 1])
    sel = orientation_histogram(normal, mode, select=mode == 2)
    assert sel["n_tensile"] == 0 and sel["n_shear"] == 4
    # from a result's crack catalog, in a box and up to a step
    ds = xr.Dataset({"crack_normal": (("crack", "axis"), normal),
                     "crack_mode": ("crack", mode),
                     "crack_position": (("crack", "axis"), np.c_[np.arange(8.0), np.zeros(8)]),
                     "crack_step": ("crack", np.arange(8) * 10)})
    r = result_orientation_histogram(ds, box=((0.0, -1.0), (3.0, 1.0)), until_step=20)
    assert r["n_tensile"] + r["n_shear"] == 3
    np.testing.assert_array_equal(r["total"], orientation_histogram(normal[:3], mode[:3])["total"])


def test_short_three_point_bending_run_breaks_bonds_and_reads_its_peak(small):
    loading = dataclasses.replace(default_loading("3pb-rebar"), max_steps=30_000)
    ds = bending(small, kind="3pb-rebar", loading=loading)
    at = ds.attrs
    assert at["test"] == "three-point bending (rebar)" and at["kind"] == "3pb-rebar"
    assert int(ds.n_broken.values[-1]) > 0
    assert math.isfinite(at["peak_load_n_per_m"]) and at["peak_load_n_per_m"] > 0
    k = at["peak_index"]  # ds["load"]: ds.load is the Dataset method
    assert float(ds["load"].values[k]) == pytest.approx(float(ds["load"].max()))
    assert at["nominal_strength_pa"] == pytest.approx(at["peak_load_n_per_m"] /
                                                      (2 * at["depth_m"]))  # Eq. 31
    assert at["n_tensile"] + at["n_shear"] == int(ds.n_broken.values[-1]) == ds.sizes["crack"]
    assert at["n_tensile_at_peak"] + at["n_shear_at_peak"] == at["n_broken_at_peak"]
    assert at["rebar_spans_supports"] == 1 and at["n_unbreakable_bonds"] == 22
    assert at["deflection_at_peak_m"] > 0 and at["unstable"] == 0
    assert at["load_lost_without_fracture"] == 0
    assert set(ds.crack_mode.values) <= {1, 2}
