"""The test protocol: a new laboratory test is one small module (here a direct tension along x
written in this file) and gets the shared set-up, staged run, batch and result file; the set-up
refuses bad input; shipped specimens are found by name."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import triangular_lattice

from jaxdem.labtests import Loading, Setup, Stage, run_test, run_tests
from jaxdem.physics.materials import Material
from jaxdem.specimens.assembly import Assembly
from jaxdem.specimens.disks import cached_disk
from jaxdem.specimens.shipped import shipped_names, shipped_path

RECORDS = ("step", "probe_disp", "probe_force", "bond_counts", "kinetic_energy")


@dataclasses.dataclass(frozen=True)
class SideGeometry:
    lo: np.ndarray
    hi: np.ndarray
    gauge: float


@dataclasses.dataclass(frozen=True)
class SidePull:
    """Direct tension along x: the particles within two diameters of the left and right faces
    are pulled apart at ±V; stress = reaction / height (2D, t = 1 m)."""

    name = "side pull"
    velocity_attr = "grip_velocity_m_s"

    def default_loading(self) -> Loading:
        return Loading(max_steps=6000)

    def check(self, setup: Setup) -> None:
        if setup.specimen.dim != 2:
            raise ValueError("specimen: the side pull is a 2D test")

    def _grips(self, a: Assembly):
        lo, hi = a.bounds()
        depth = 4.0 * float(a.radius.mean())
        return a.position[:, 0] <= lo[0] + depth, a.position[:, 0] >= hi[0] - depth

    def geometry(self, setup: Setup) -> SideGeometry:
        a = setup.specimen
        left, right = self._grips(a)
        lo, hi = a.bounds()
        return SideGeometry(lo, hi, float(a.position[right, 0].mean()
                                          - a.position[left, 0].mean()))

    def stages(self, setup: Setup) -> tuple[str, ...]:
        return ("load",)

    def stage(self, setup: Setup, geo: SideGeometry, name: str, dt) -> Stage:
        a = setup.specimen
        v = (setup.loading or self.default_loading()).velocity
        left, right = self._grips(a)
        force = np.zeros_like(a.position)
        force[left, 0], force[right, 0] = 0.5, -0.5
        disp = np.zeros_like(a.position)
        disp[right, 0], disp[left, 0] = 1.0 / right.sum(), -1.0 / left.sum()
        return Stage(name, (), RECORDS, probes=np.stack([force, disp]),
                     prescribed=((left, (-v, math.nan)), (right, (v, math.nan))))

    def seated(self, geo, state):
        return geo

    def stop(self, setup: Setup, geo: SideGeometry):
        return lambda rec: False  # runs its max_steps

    def curves(self, rec: dict, geo: SideGeometry) -> dict:
        height = float(geo.hi[1] - geo.lo[1])
        return {"stress": rec["probe_force"][:, 0] / height,
                "strain": rec["probe_disp"][:, 1] / geo.gauge}

    def variables(self, c: dict, geo: SideGeometry) -> dict:
        return {"stress": ("record", c["stress"], {"units": "Pa"}),
                "strain": ("record", c["strain"], {"units": "1"})}

    def readouts(self, c: dict, rec: dict, catalog: dict, geo, setup: Setup) -> dict:
        k = int(np.argmax(c["stress"]))
        half = slice(len(c["strain"]) // 4, len(c["strain"]) // 2)
        young = (float(np.polyfit(c["strain"][half], c["stress"][half], 1)[0])
                 if len(c["strain"][half]) >= 3 else math.nan)
        return {"peak_index": k, "peak_stress_pa": float(c["stress"][k]),
                "young_modulus_pa": young}


def _lattice(nx: int = 30, ny: int = 16, r: float = 1.2e-3) -> Assembly:
    return triangular_lattice(nx, ny, r)


@pytest.fixture(scope="module")
def side_pulls():
    mat = Material(contact_modulus=1e3, friction=0.0, bond_stiffness_ratio=1.0)
    setups = [Setup(_lattice(), beta=math.inf, material=mat, seed=s) for s in (0, 1)]
    one = run_test(SidePull(), setups[0])
    batch = run_tests(SidePull(), setups)
    return mat, one, batch


def test_a_new_test_module_runs_and_measures_the_closed_form_modulus(side_pulls):
    """The triangular lattice is isotropic: pulled along x it has E = 2√3 k (1 + α)/(3 + α)
    (α = k̄_s/k̄_n = 1, k = Ē_c t), as along y (tests/labtests/test_uniaxial.py)."""
    mat, one, _ = side_pulls
    e = 2 * math.sqrt(3) * mat.bond_modulus * (1 + 1.0) / (3 + 1.0)
    assert one.attrs["young_modulus_pa"] == pytest.approx(e, rel=0.05)
    assert one.attrs["test"] == "side pull" and one.attrs["steps"] == 6000


def test_the_new_test_gets_the_common_result_file(side_pulls):
    _, one, _ = side_pulls
    assert "step" in one.coords and "time" in one.coords
    assert one.step.values[0] == 100 and one.step.values[-1] == 6000
    np.testing.assert_allclose(one.time.values, one.step.values * one.attrs["dt_s"])
    assert {"stress", "strain", "n_damaged", "n_broken", "kinetic_energy"} <= set(one.data_vars)
    for knob in ("grip_velocity_m_s", "ramp_steps", "stop_fraction", "max_steps",
                 "record_every", "safety", "wall_friction", "seating_stress_pa",
                 "density_scale", "neighbor_skin_radii", "rebuild_at"):
        assert knob in one.attrs, knob
    assert one.attrs["Conventions"].startswith("CF-")
    assert "run_test(SidePull()" in one.attrs["history"]
    assert one.attrs["jaxdem_commit"] and one.attrs["stopped_by"] == "steps"
    assert one.attrs["material_contact_modulus"] == 1e3


def test_a_batch_of_the_new_test_matches_its_single_run(side_pulls):
    """Members of one batch compile once together; member 0 steps as it does alone."""
    _, one, batch = side_pulls
    np.testing.assert_allclose(batch[0].stress.values, one.stress.values, rtol=1e-9, atol=1.0)
    assert batch[1].attrs["seed"] == 1 and batch[0].attrs["batch_size"] == 2
    # elastic: the seeds' strength draws do not change the modulus
    assert batch[1].attrs["young_modulus_pa"] == pytest.approx(
        batch[0].attrs["young_modulus_pa"], rel=1e-9)


@pytest.mark.parametrize("kw, name", [(dict(beta=0.0), "beta"), (dict(beta=-1.0), "beta"),
                                      (dict(seed=-1), "seed"), (dict(dtype="float16"), "dtype"),
                                      (dict(dt=0.0), "dt")])
def test_a_setup_refuses_bad_input_naming_it(kw, name):
    with pytest.raises(ValueError, match=name):
        Setup(_lattice(4, 4), **kw)


def test_a_setup_refuses_a_specimen_without_bonds():
    a = _lattice(4, 4)
    with pytest.raises(ValueError, match="no bonds"):
        Setup(Assembly(a.position, a.radius, np.zeros((0, 2), np.int64)))


def test_shipped_specimens_are_found_by_name(tmp_path):
    """Package data: found without a checkout; a disk asked for is read from the shipped ones
    before any is made."""
    assert "disks/disk2d_D80mm_seed0.nc" in shipped_names()
    assert shipped_path("rect2d_60x120mm_seed0.nc").is_file()
    with pytest.raises(FileNotFoundError, match="rect2d_25x50mm_seed0.nc"):
        shipped_path("no_such_specimen.nc")
    disk = cached_disk(tmp_path, 2, 0.08, 0)
    assert disk.n_particles == 854 and not list(tmp_path.iterdir())


@dataclasses.dataclass(frozen=True)
class OverSteppedPull(SidePull):
    """The side pull with its time step raised to 3 × the stable one after the build, and its
    recorded critical step with it (a scene that hides its time step from the loops' check,
    :func:`jaxdem.engine.loop.check_time_step`): it must go unstable."""

    def stage(self, setup: Setup, geo: SideGeometry, name: str, dt) -> Stage:
        def over(sc):
            return dataclasses.replace(sc, params=sc.params.set(dt=3.0 * sc.params.dt),
                                       dt_crit=3.0 * sc.dt_crit)

        return dataclasses.replace(super().stage(setup, geo, name, dt), tune=over)


def test_an_unstable_run_keeps_what_it_recorded_in_a_result_marked_unstable():
    from jaxdem.engine.loop import SimulationUnstable

    mat = Material(contact_modulus=1e3, friction=0.0, bond_stiffness_ratio=1.0)
    setup = Setup(_lattice(), beta=math.inf, material=mat,
                  loading=Loading(max_steps=6000, record_every=10))
    with pytest.raises(SimulationUnstable) as info:
        run_test(OverSteppedPull(), setup)
    e = info.value
    ds = e.result
    assert ds is not None and ds.attrs["unstable"] == 1
    assert ds.attrs["stopped_by"].startswith(f"unstable at step {e.step}")
    assert 0 < ds.sizes["record"] <= e.step // 10
    assert int(ds.step[-1]) < e.step and np.all(np.isfinite(ds.stress.values))
    assert ds.attrs["Conventions"].startswith("CF-")


def test_a_test_continued_from_its_saved_state_gives_the_uninterrupted_records(tmp_path):
    """Compression of the shipped 25 × 50 mm specimen: 10,000 steps in one go, against 5,000
    steps saved to a checkpoint and 5,000 more continued from it (the step counter goes on):
    the second half's records are the same, bitwise."""
    from helpers import SMALL_2D

    from jaxdem.labtests import Uniaxial
    from jaxdem.specimens.assembly import load

    a = load(SMALL_2D)
    whole = run_test(Uniaxial("compression"), Setup(a, beta=0.1, loading=Loading(
        max_steps=10_000, stop_fraction=0.0, density_scale=2.0)))
    half = Setup(a, beta=0.1, loading=Loading(max_steps=5_000, stop_fraction=0.0,
                                              density_scale=2.0))
    first = run_test(Uniaxial("compression"), half, save_state=tmp_path / "ucs.state.nc")
    rest = run_test(Uniaxial("compression"), half, from_state=tmp_path / "ucs.state.nc")
    assert rest.attrs["from_state"] == "ucs.state.nc"
    assert int(first.step[-1]) == 5_000 and int(rest.step[0]) == 5_100
    for name in ("axial_stress", "axial_strain", "lateral_strain", "n_broken", "step"):
        np.testing.assert_array_equal(rest[name].values, whole[name].values[50:])
    with pytest.raises(ValueError, match="not of a brazilian"):
        from jaxdem.labtests import Brazilian
        from jaxdem.specimens.shipped import shipped_path

        run_test(Brazilian(), Setup(load(shipped_path("disks/disk2d_D40mm_seed0.nc"))),
                 from_state=tmp_path / "ucs.state.nc")


@pytest.mark.slow  # the two-stage case; a one-stage continuation is tested by default
def test_a_seated_brazilian_disk_continued_from_its_state_gives_the_uninterrupted_records(
        tmp_path):
    """The seated 40 mm disk: the continued loading is built as the uninterrupted run built
    it, and measures from the seated walls the checkpoint keeps (displacement, force and N_b
    of the second half bitwise those of one run straight through)."""
    from jaxdem.labtests import Brazilian
    from jaxdem.labtests.brazilian import default_loading
    from jaxdem.specimens.assembly import load
    from jaxdem.specimens.shipped import shipped_path

    a = load(shipped_path("disks/disk2d_D40mm_seed0.nc"))

    def setup(steps):
        return Setup(a, beta=0.1, loading=dataclasses.replace(
            default_loading(), max_steps=steps, stop_fraction=0.0))

    whole = run_test(Brazilian(), setup(10_000))
    run_test(Brazilian(), setup(5_000), save_state=tmp_path / "bz.state.nc")
    rest = run_test(Brazilian(), setup(5_000), from_state=tmp_path / "bz.state.nc")
    for name in ("displacement", "force", "n_broken"):
        np.testing.assert_array_equal(rest[name].values, whole[name].values[50:])
