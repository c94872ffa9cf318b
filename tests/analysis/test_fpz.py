"""FPZ length and width (Section A.4.2's bucket rule) on hand-made damage clouds with known
answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jaxdem.analysis.fpz import attached, crack_tip_along, fpz_size, principal_axis

G = 1e-3  # [m] mean grain size


def grid(width: float, length: float, step: float = 0.5e-3) -> np.ndarray:
    """Events on a grid: x across in [−width/2, width/2], y along in [0, length] [m]."""
    xs = np.arange(-0.5 * width, 0.5 * width + 1e-12, step)
    ys = np.arange(0.0, length + 1e-12, step)
    return np.array([(x, y) for y in ys for x in xs])


def test_rectangle_cloud():
    """A 6 × 20 mm block of events: width 6 + 1 = 7 mm in every bucket, length 21 mm, ten
    buckets of 2.1 mm (the default: two grains each), the tip at 20.5 mm."""
    r = fpz_size(grid(6e-3, 20e-3), G, axis=[0.0, 1.0])
    assert r["length"] == pytest.approx(21e-3)
    assert r["width"] == pytest.approx(7e-3)
    assert len(r["bucket_widths"]) == 10
    np.testing.assert_allclose(r["bucket_widths"], 7e-3)
    assert r["tip"] == pytest.approx(20.5e-3) and r["start"] == pytest.approx(-0.5e-3)
    assert r["fpz_length"] == pytest.approx(21e-3)


def test_single_event_is_one_grain():
    r = fpz_size(np.array([[0.01, 0.02]]), G, axis=[0.0, 1.0])
    assert r["length"] == pytest.approx(G) and r["width"] == pytest.approx(G)


def test_tapered_cloud_averages_bucket_widths():
    """Four 5 mm buckets whose events spread 8, 6, 4 and 2 mm across: widths 9, 7, 5, 3 mm,
    mean 6 mm; the principal axis finds the length direction."""
    pts = []
    for b, w in enumerate([8e-3, 6e-3, 4e-3, 2e-3]):
        for y in np.linspace(b * 5e-3 + 0.5e-3, b * 5e-3 + 4.5e-3, 5):
            pts += [(-0.5 * w, y), (0.5 * w, y), (0.0, y)]
    pts = np.array(pts)
    # events from 0.5 to 19.5 mm: the cloud is 0 to 20 mm with the half grains
    r = fpz_size(pts, G, axis=[0.0, 1.0], n_buckets=4)
    np.testing.assert_allclose(r["bucket_edges"], [0, 5e-3, 10e-3, 15e-3, 20e-3], atol=1e-15)
    np.testing.assert_allclose(r["bucket_widths"], [9e-3, 7e-3, 5e-3, 3e-3])
    assert r["width"] == pytest.approx(6e-3)
    assert abs(principal_axis(pts) @ np.array([0.0, 1.0])) == pytest.approx(1.0, abs=1e-9)


def test_rotated_cloud_with_principal_axis():
    """The 6 × 20 mm block turned by 30°: the principal axis gives the same length and
    width."""
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    rot = np.array([[c, -s], [s, c]])
    pts = grid(6e-3, 20e-3) @ rot.T + np.array([0.1, 0.03])
    r = fpz_size(pts, G)
    assert r["length"] == pytest.approx(21e-3, rel=1e-9)
    assert r["width"] == pytest.approx(7e-3, rel=1e-9)


def test_cover_leaves_out_gaps_and_empty_buckets():
    """Two events 5 mm apart across in one bucket: extent 6 mm, cover 2 mm; a bucket with no
    event is left out of the mean."""
    pts = np.array([[0.0, 0.0], [5e-3, 0.0], [0.0, 9e-3]])
    ext = fpz_size(pts, G, axis=[0.0, 1.0], n_buckets=3)
    cov = fpz_size(pts, G, axis=[0.0, 1.0], n_buckets=3, measure="cover")
    assert ext["bucket_widths"][0] == pytest.approx(6e-3)
    assert cov["bucket_widths"][0] == pytest.approx(2e-3)
    assert math.isnan(ext["bucket_widths"][1])
    assert ext["width"] == pytest.approx(0.5 * (6e-3 + G))


def test_process_zone_ahead_of_the_crack():
    """Damage from the notch tip (y = 0) to 20 mm, broken bonds up to 12 mm: the zone ahead
    of the crack is 20.5 − 12 = 8.5 mm long; a 20 mm thick 3D slab of it is 7 mm wide
    across the crack plane (given) and 21 mm through the thickness (the largest spread)."""
    cloud = grid(6e-3, 20e-3)
    crack = np.array([[0.0, y] for y in np.arange(0.0, 12e-3 + 1e-12, 1e-3)])
    tip = crack_tip_along(crack, [0.0, 1.0])
    assert tip == pytest.approx(12e-3)
    r = fpz_size(cloud, G, axis=[0.0, 1.0], crack_tip=tip)
    assert r["fpz_length"] == pytest.approx(8.5e-3)
    assert crack_tip_along(np.zeros((0, 2)), [0.0, 1.0]) is None
    z = np.tile([-10e-3, 0.0, 10e-3], len(cloud))
    slab = np.column_stack([np.repeat(cloud, 3, 0), z])  # 20 mm thick along z, 6 mm in x
    r3 = fpz_size(slab, G, axis=[0.0, 1.0, 0.0], across=[1.0, 0.0, 0.0])
    assert r3["width"] == pytest.approx(7e-3)
    assert r3["length"] == pytest.approx(21e-3)
    assert fpz_size(slab, G, axis=[0.0, 1.0, 0.0])["width"] == pytest.approx(21e-3)
    with pytest.raises(ValueError, match="measure"):
        fpz_size(cloud, G, measure="area")


def test_an_isolated_event_is_not_part_of_the_zone_grown_from_the_notch():
    """A 6 × 10 mm block of events above a notch tip at the origin plus one event 14 mm
    above it (as under a loading cylinder): the zone grown from the tip with links of two
    grains leaves the far event out, and with it the 21 → 11 mm length and the bucket of
    width one grain that halved the mean width; a link reaching it takes it back."""
    block = grid(6e-3, 10e-3)
    cloud = np.vstack([block, [[0.0, 24e-3]]])
    near_tip = np.hypot(cloud[:, 0], cloud[:, 1]) <= 2 * G
    keep = attached(cloud, near_tip, 2 * G)
    assert keep.sum() == len(block) and not keep[-1]
    whole = fpz_size(cloud, G, axis=[0.0, 1.0])
    zone = fpz_size(cloud[keep], G, axis=[0.0, 1.0])
    assert whole["length"] == pytest.approx(25e-3)
    assert zone["length"] == pytest.approx(11e-3) and zone["width"] == pytest.approx(7e-3)
    assert whole["width"] < zone["width"]
    assert attached(cloud, near_tip, 15e-3).all()
    assert not attached(cloud, np.zeros(len(cloud), bool), 2 * G).any()
    with pytest.raises(ValueError, match="link"):
        attached(cloud, near_tip, 0.0)
