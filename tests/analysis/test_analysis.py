"""Post-processing: elastic constants, Hoek–Brown fit (Eq. 12), Mohr–Coulomb equivalent
(MODEL.md §14.2–14.4) and the crack-map / stress–strain figures. numpy only (the fit through
scipy least_squares)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

from jaxdem.analysis import elastic, hoek_brown  # noqa: E402
from jaxdem.plots import figures as plots  # noqa: E402

E, NU, PEAK = 50e9, 0.25, 100e6  # [Pa], [-], [Pa]


def synthetic_curve(nu_sign: float = 1.0):
    """Uniaxial curve: seating (slope E/3) to 5 % of the peak, linear E up to 60 %, parabolic
    hardening (slope continuous) to the 100 MPa peak, then softening. Lateral strain ν·ε
    (expansion positive) on the linear branch, offset seating and dilatant growth after it;
    ``nu_sign = -1`` gives the contracting lateral strain of a tension test."""
    s_seat, s_lin = 0.05 * PEAK, 0.6 * PEAK
    e_seat = s_seat / (E / 3)
    e_lin = e_seat + (s_lin - s_seat) / E
    dp = 2.0 * (PEAK - s_lin) / E  # hardening branch length: s_lin + E·dp/2 = PEAK
    e_pk = e_lin + dp
    e1 = np.linspace(0.0, e_seat, 40, endpoint=False)
    e2 = np.linspace(e_seat, e_lin, 300, endpoint=False)
    e3 = np.linspace(e_lin, e_pk, 200)  # ends exactly at the peak
    e4 = np.linspace(e_pk, e_pk + 3e-3, 150)[1:]
    sig = np.concatenate([
        E / 3 * e1,
        s_seat + E * (e2 - e_seat),
        s_lin + E * (e3 - e_lin) - E / (2 * dp) * (e3 - e_lin) ** 2,
        PEAK * np.exp(-(((e4 - e_pk) / 1.5e-3) ** 2)),
    ])
    ea = np.concatenate([e1, e2, e3, e4])
    lat = np.concatenate([
        0.1 * NU * e1,
        0.1 * NU * e_seat + NU * (e2 - e_seat),
        0.1 * NU * e_seat + NU * (e3 - e_seat) + 40.0 * (e3 - e_lin) ** 2,
        0.1 * NU * e_seat + NU * (e4 - e_seat) + 40.0 * (e4 - e_lin) ** 2,
    ])
    return ea, nu_sign * lat, sig, 40 + 300 + 199


def test_peak_index_and_value():
    ea, lat, sig, i_pk = synthetic_curve()
    i, v = elastic.peak(sig)
    assert i == i_pk
    assert v == sig[i_pk] and v == pytest.approx(PEAK, rel=1e-12)
    assert elastic.peak(np.array([1.0, 3.0, 3.0, 2.0])) == (1, 3.0)


def test_elastic_constants_compression():
    ea, lat, sig, i_pk = synthetic_curve()
    r = elastic.elastic_constants(ea, lat, sig)
    assert r["young_modulus"] == pytest.approx(E, rel=1e-2)
    assert r["poisson_ratio"] == pytest.approx(NU, rel=1e-2)
    assert r["peak_index"] == i_pk and r["peak_stress"] == sig[i_pk]
    assert r["strain_at_peak"] == ea[i_pk]
    assert "10-50 %" in r["method"]
    # the window matters: including the seating (lo = 0) or the hardening (hi = 0.9) biases E
    assert elastic.elastic_constants(ea, lat, sig, lo=0.0)["young_modulus"] < 0.97 * E
    assert elastic.elastic_constants(ea, lat, sig, hi=0.9)["young_modulus"] < 0.97 * E


def test_elastic_constants_tension_sign():
    ea, lat, sig, _ = synthetic_curve(nu_sign=-1.0)
    r = elastic.elastic_constants(ea, lat, sig, mode="tension")
    assert r["poisson_ratio"] == pytest.approx(NU, rel=1e-2)
    assert r["young_modulus"] == pytest.approx(E, rel=1e-2)
    wrong = elastic.elastic_constants(ea, lat, sig, mode="compression")
    assert wrong["poisson_ratio"] == pytest.approx(-NU, rel=1e-2)


def test_elastic_constants_errors():
    ea, lat, sig, _ = synthetic_curve()
    with pytest.raises(ValueError, match="lengths differ"):
        elastic.elastic_constants(ea[:-1], lat, sig)
    for lo, hi in [(-0.1, 0.5), (0.5, 0.5), (0.6, 0.4), (0.1, 1.2)]:
        with pytest.raises(ValueError, match="lo, hi"):
            elastic.elastic_constants(ea, lat, sig, lo=lo, hi=hi)
    with pytest.raises(ValueError, match="mode"):
        elastic.elastic_constants(ea, lat, sig, mode="shear")
    coarse = np.array([0.0, 1.0, 2.0, 3.0, 2.0]) * 1e-3
    with pytest.raises(ValueError, match="need at least 3"):
        elastic.elastic_constants(coarse, 0.25 * coarse, E * coarse)


SC, M, S = 93.5e6, 12.0, 1.0  # [Pa], [-], [-]
SIGMA3 = np.linspace(-5e6, 60e6, 14)  # [Pa]; σt(SC, M, S) ≈ 7.7 MPa > 5 MPa


def test_hoek_brown_eq12_and_cutoff():
    s1 = hoek_brown.hoek_brown(SIGMA3, SC, M, S)
    np.testing.assert_allclose(s1, SIGMA3 + SC * np.sqrt(M * SIGMA3 / SC + S), rtol=1e-14)
    assert hoek_brown.hoek_brown(0.0, SC, M, S) == pytest.approx(SC * np.sqrt(S))
    st = hoek_brown.hb_tensile_strength(SC, M, S)
    assert hoek_brown.hoek_brown(-st, SC, M, S) == pytest.approx(0.0, abs=1e-6 * SC)  # UTS
    s3_min = -S * SC / M  # bracket = 0: the equal-biaxial tension point σ1 = σ3
    assert hoek_brown.hoek_brown(s3_min, SC, M, S) == pytest.approx(s3_min)
    assert np.isnan(hoek_brown.hoek_brown(1.001 * s3_min, SC, M, S))


def test_fit_hoek_brown_exact_data():
    s1 = hoek_brown.hoek_brown(SIGMA3, SC, M, S)
    r = hoek_brown.fit_hoek_brown(SIGMA3, s1, sigma_c=SC)  # Table 2.4 style
    assert r["m"] == pytest.approx(M, rel=1e-2) and r["s"] == pytest.approx(S, rel=1e-2)
    assert r["sigma_c"] == SC and r["rms"] < 1e-3 * SC
    r = hoek_brown.fit_hoek_brown(SIGMA3, s1, s=1.0)  # Tables 2.8/2.10 style
    assert r["m"] == pytest.approx(M, rel=1e-2)
    assert r["sigma_c"] == pytest.approx(SC, rel=1e-2) and r["s"] == 1.0


def test_fit_hoek_brown_noisy_matches_scipy():
    """Noisy points: the linearised initial guess is not the σ1 least-squares optimum, so the
    iterations must move to it (reference: scipy least_squares on the same residual)."""
    rng = np.random.default_rng(3)
    s1 = hoek_brown.hoek_brown(SIGMA3, SC, M, S) + rng.normal(0.0, 3e6, SIGMA3.size)
    r = hoek_brown.fit_hoek_brown(SIGMA3, s1, s=1.0)

    def res(p):
        return hoek_brown.hoek_brown(SIGMA3, p[1] * 1e6, p[0], 1.0) / 1e6 - s1 / 1e6

    ref = least_squares(res, x0=[M, SC / 1e6]).x
    assert r["m"] == pytest.approx(ref[0], rel=2e-3)
    assert r["sigma_c"] == pytest.approx(ref[1] * 1e6, rel=2e-3)
    assert r["rms"] == pytest.approx(np.sqrt(np.mean(res(ref) ** 2)) * 1e6, rel=1e-3)
    a, b = np.polyfit(SIGMA3 / 1e6, (s1 / 1e6 - SIGMA3 / 1e6) ** 2, 1)
    assert abs(a / np.sqrt(b) / ref[0] - 1) > 0.02  # the guess alone would fail the m check


def test_fit_hoek_brown_standard_errors_and_evaluations():
    """m_se, s_se: ~0 on exact data, growing with the noise, equal to (JᵀJ)⁻¹ Σr²/(n − p) of
    scipy's own finite-difference fit on (m, s); a few residual evaluations (no 3,000-step
    loop)."""
    s1 = hoek_brown.hoek_brown(SIGMA3, SC, M, S)
    z = np.random.default_rng(5).normal(0.0, 1.0, SIGMA3.size)
    fits = [hoek_brown.fit_hoek_brown(SIGMA3, s1 + k * z, sigma_c=SC) for k in (0, 1e6, 3e6)]
    exact, low, high = fits
    assert exact["m_se"] < 1e-4 and exact["s_se"] < 1e-5 and exact["sigma_c_se"] == 0.0
    assert 0.01 < low["m_se"] < high["m_se"] < 1.0 and 1e-3 < low["s_se"] < high["s_se"] < 0.2
    assert all(f["nfev"] < 1000 for f in fits)
    y = (s1 + 3e6 * z) / 1e6

    def res(p):
        return hoek_brown.hoek_brown(SIGMA3, SC, p[0], p[1]) / 1e6 - y

    ref = least_squares(res, x0=[M, S])
    cov = np.linalg.inv(ref.jac.T @ ref.jac) * np.sum(ref.fun**2) / (SIGMA3.size - 2)
    assert high["m"] == pytest.approx(ref.x[0], rel=1e-4)
    assert high["s"] == pytest.approx(ref.x[1], rel=1e-4)
    assert high["m_se"] == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-3)
    assert high["s_se"] == pytest.approx(np.sqrt(cov[1, 1]), rel=1e-3)
    r = hoek_brown.fit_hoek_brown(SIGMA3, s1 + 3e6 * z, s=1.0)  # σc free: its error, s fixed
    assert r["s_se"] == 0.0 and 0.0 < r["sigma_c_se"] < 0.05 * SC and r["nfev"] < 1000


def test_fit_hoek_brown_errors():
    with pytest.raises(ValueError, match="need at least 3"):
        hoek_brown.fit_hoek_brown(SIGMA3[:2], SIGMA3[:2] + SC, s=1.0)
    with pytest.raises(ValueError, match="lengths differ"):
        hoek_brown.fit_hoek_brown(SIGMA3, SIGMA3[:-1], s=1.0)


# ch2_table_2_8_ldb_hoek_brown (seed_reference.yaml): (m, σc [Pa], σt [Pa], σc/σt, φ [deg]),
# s = 1; σ3max from derived_checks.phi_Hoek2002_inferred_sigma3max
TABLE_2_8 = {"2D": (24.25, 229.28e6, 9.44e6, 24.29, 51.41, 60e6),
             "3D": (18.14, 211.90e6, 11.65e6, 18.19, 50.83, 40e6)}


@pytest.mark.parametrize("case", sorted(TABLE_2_8))
def test_hb_tensile_strength_and_ratio_table_2_8(case):
    m, sc, st, ratio, _, _ = TABLE_2_8[case]
    assert hoek_brown.hb_tensile_strength(sc, m, 1.0) == pytest.approx(st, abs=0.006e6)
    assert hoek_brown.hb_strength_ratio(m, 1.0) == pytest.approx(ratio, abs=0.006)


def test_hb_tensile_strength_closed_form():
    st = hoek_brown.hb_tensile_strength(SC, M, 0.8)
    assert st == pytest.approx(SC * (np.sqrt(M**2 + 3.2) - M) / 2)
    assert hoek_brown.hoek_brown(0.0, SC, M, 0.8) > 0  # σ3 = 0 inside the envelope
    # σ1 = 0 at σ3 = −σt (Eq. 12), and σc/σt from the ratio helper
    assert -st + SC * np.sqrt(-M * st / SC + 0.8) == pytest.approx(0.0, abs=1e-6 * SC)
    assert hoek_brown.hb_strength_ratio(M, 0.8) == pytest.approx(SC / st, rel=1e-12)


@pytest.mark.parametrize("case", sorted(TABLE_2_8))
def test_mohr_coulomb_equivalent_table_2_8(case):
    m, sc, _, _, phi, s3max = TABLE_2_8[case]
    r = hoek_brown.mohr_coulomb_equivalent(sc, m, 1.0, s3max)
    assert r["friction_angle_deg"] == pytest.approx(phi, abs=0.05)


def test_mohr_coulomb_cohesion_rock_mass_strength():
    """Hoek et al. (2002): with σ3max = σc/4 the MC uniaxial strength 2c cosφ/(1 − sinφ)
    equals σc[m + 4s − a(m − 8s)](m/4 + s)^(a−1) / [2(1+a)(2+a)]."""
    a = 0.5
    r = hoek_brown.mohr_coulomb_equivalent(SC, M, 0.8, SC / 4, a=a)
    phi = np.radians(r["friction_angle_deg"])
    ucs_mc = 2 * r["cohesion"] * np.cos(phi) / (1 - np.sin(phi))
    ref = SC * (M + 4 * 0.8 - a * (M - 8 * 0.8)) * (M / 4 + 0.8) ** (a - 1) / (
        2 * (1 + a) * (2 + a))
    assert ucs_mc == pytest.approx(ref, rel=1e-12)


def _cracks(dim: int):
    rng = np.random.default_rng(3)
    c = 25
    pos = rng.uniform(0.0, 0.06, (c, dim))
    nrm = rng.normal(size=(c, dim))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    rbar = rng.uniform(0.8e-3, 1.6e-3, c)
    step = rng.permutation(np.arange(100, 100 + 7 * c, 7))
    return pos, nrm, rbar, step


@pytest.mark.parametrize("dim", [2, 3])
def test_crack_map_segments_and_colours(dim):
    pos, nrm, rbar, step = _cracks(dim)
    ax = plots.crack_map(pos, nrm, rbar, step, dim=dim, outline=(0, 0.06, 0, 0.06))
    (lc,) = ax.collections
    seg = np.asarray(lc.get_segments())
    assert seg.shape == (len(step), 2, 2)
    p2, n2 = (pos, nrm) if dim == 2 else (pos[:, [0, 2]], nrm[:, [0, 2]])
    d = seg[:, 1] - seg[:, 0]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 2 * rbar, rtol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", d, n2), 0.0, atol=1e-15)
    np.testing.assert_allclose(seg.mean(axis=1), p2, rtol=1e-12)
    t = np.asarray(lc.get_array())
    order = np.argsort(step)
    assert t[order][0] == 0.0 and t[order][-1] == 1.0 and np.all(np.diff(t[order]) > 0)
    np.testing.assert_allclose(lc.get_cmap()(t), plt.get_cmap("jet")(t))
    assert len(ax.patches) == 1 and ax.get_aspect() == 1.0
    assert ax.figure.axes[-1].get_ylabel() == "normalised time of breaking"
    plt.close(ax.figure)


def test_stress_strain_two_lines():
    ea, lat, sig, _ = synthetic_curve()
    ax = plots.stress_strain({"axial_strain": ea, "lateral_strain": lat, "axial_stress": sig})
    assert len(ax.lines) == 2
    ax_line, lat_line = ax.lines
    np.testing.assert_allclose(ax_line.get_xdata(), 100 * ea)
    np.testing.assert_allclose(lat_line.get_xdata(), -100 * lat)
    np.testing.assert_allclose(ax_line.get_ydata(), sig / 1e6)
    assert lat_line.get_linestyle() == "--"
    plt.close(ax.figure)


def test_save_figure_atomic(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    out = tmp_path / "fig.png"
    plots.save_figure(fig, out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]
    plt.close(fig)
