"""The protocol every laboratory test speaks: a test defines its geometry, the fixtures of
each stage (walls, prescribed particles, probes, records), its read-outs and its stop rule;
:mod:`jaxdem.labtests.runner` builds, runs and writes the rest for every test alike."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from jaxdem.engine.scene import Scene
from jaxdem.labtests.loading import Loading
from jaxdem.labtests.setup import Setup
from jaxdem.physics.walls import Wall

StopRule = Callable[[dict[str, np.ndarray]], bool]


@dataclasses.dataclass(frozen=True, eq=False)
class Stage:
    """The fixtures of one stage of a test (a first stage brings the specimen to a state,
    e.g. confinement or seating; the last stage loads it).

    Args:
        name: 'confinement', 'seating' or 'load'.
        walls: the rigid walls.
        records: what the scene records every ``record_every`` steps.
        probes: [g, n, d] weights of linear read-outs (records ``probe_disp``/``probe_force``).
        prescribed: (mask [n] bool, velocity [d] m/s, NaN: free) pairs held on particles.
        ramp: whether the loading ramp (``Loading.ramp_steps``) applies.
        uses_dt: the walls depend on the time step (servo gains): built again once it is
            known.
        tune: applied to the built scene (e.g. a servo gain from its stiffness and step).
        settle: (tolerance, records) of a first stage's servo-settled stop rule.
        chunk_records: records per jitted chunk (the stop rule is checked between chunks).
        must_settle: a first stage that ends unsettled is an error.
        restrain: (translation axes, spin about z) of the rigid-body motion removed after
            every step (:func:`jaxdem.physics.integrator.remove_rigid_motion`).
        unbreakable: [m] bool, bonds that never break (a rebar, an elastic zone).
        edit: ``edit(scene, state) -> state`` applied between the loading stage's chunks
            (:func:`jaxdem.engine.loop.run`; the scratch test's debris removal), to each
            member of a batch with its own stage's edit (:func:`jaxdem.engine.loop.run_batch`).
        stiffness_factor: [n] factor on each particle's E_c and Ē_c (a layer of another
            material; None: all 1; :func:`jaxdem.engine.scene.build_scene`).
        strength_zones: ((mask [m] bool, normal law, shear law), ...), bonds with their own
            strength laws (:func:`jaxdem.engine.scene.build_scene`).
    """

    name: str
    walls: tuple[Wall, ...]
    records: tuple[str, ...]
    probes: np.ndarray | None = None
    prescribed: tuple[tuple[np.ndarray, tuple[float, ...]], ...] = ()
    ramp: bool = True
    uses_dt: bool = False
    tune: Callable[[Scene], Scene] | None = None
    settle: tuple[float, int] = (0.01, 1)
    chunk_records: int = 50
    must_settle: bool = False
    restrain: tuple[tuple[int, ...], bool] = ((), False)
    unbreakable: np.ndarray | None = None
    edit: Callable | None = None
    stiffness_factor: np.ndarray | None = None
    strength_zones: tuple = ()


class LabTest(Protocol):
    """A laboratory test: a frozen object holding the test's own options (mode, confining
    stress, ...). ``name`` is the result's ``test`` attribute and ``velocity_attr`` the name of
    the attribute holding the loading speed."""

    name: str
    velocity_attr: str

    def default_loading(self) -> Loading:
        """The loading used when the set-up gives none."""

    def check(self, setup: Setup) -> None:
        """Refuse a set-up this test cannot run, before any compute."""

    def geometry(self, setup: Setup) -> Any:
        """The specimen's geometry read from its particles (SI)."""

    def stages(self, setup: Setup) -> tuple[str, ...]:
        """The stage names in order; the last one loads the specimen."""

    def stage(self, setup: Setup, geo: Any, name: str, dt: float | None) -> Stage:
        """The fixtures of stage ``name`` (``dt`` [s], None before it is known)."""

    def seated(self, geo: Any, state) -> Any:
        """The geometry after a first stage (e.g. the seated wall positions)."""

    def stop(self, setup: Setup, geo: Any) -> StopRule:
        """The loading stage's stop rule over the records so far."""

    def curves(self, rec: dict[str, np.ndarray], geo: Any) -> dict[str, np.ndarray]:
        """The test's read-outs over the records (SI)."""

    def peak_curve(self, curves: dict[str, np.ndarray]) -> np.ndarray:
        """The load in the loading sense, whose largest record is the test's peak
        (``peak_index``); optional: a test without it has no peak checkpoint
        (:mod:`jaxdem.labtests.watch`)."""

    def work(self, curves: dict[str, np.ndarray], geo: Any) -> np.ndarray:
        """The work the loading has done on the specimen up to each record [J; 2D J/m];
        optional: a test without it has no energy cause read from its records
        (:func:`jaxdem.labtests.energy.energy_guard`)."""

    def variables(self, curves: dict[str, np.ndarray], geo: Any) -> dict[str, tuple]:
        """The result Dataset's test variables over ``record``: name → (values, attrs)."""

    def readouts(self, curves: dict[str, np.ndarray], rec: dict[str, np.ndarray],
                 catalog: dict[str, np.ndarray], geo: Any, setup: Setup) -> dict:
        """The test's scalar results (peak, moduli, scenario, ...) as attributes."""


def loading_of(test: LabTest, setup: Setup) -> Loading:
    """The set-up's loading, else the test's default."""
    return test.default_loading() if setup.loading is None else setup.loading
