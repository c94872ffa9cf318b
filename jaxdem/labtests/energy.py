"""The energy cause read from a lab test's records: kinetic energy against the loading's work.

A scene that keeps the energy ledger stops itself when its kinetic energy exceeds
:data:`jaxdem.engine.state.ENERGY_FACTOR` × (the work of the walls and drivers + the initial
stored energy + a floor) (:func:`jaxdem.engine.step.make_step`). Lab tests do not keep the
ledger (it costs work in every step), so the same test is made on the host after every chunk,
from what they record anyway: the kinetic energy and the load–displacement curve of the
loading (``LabTest.work``). It costs nothing per step and acts at the end of the chunk in
which the run blew up, keeping the records up to the first record over the bound.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from jaxdem.engine.scene import Scene, energy_allowance
from jaxdem.engine.state import ENERGY_FACTOR

Guard = Callable[[dict[str, np.ndarray]], "int | None"]


def cumulative_work(force: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """W_r = Σ_{k ≤ r} ½(F_{k−1} + F_k)(u_k − u_{k−1}) [J; 2D J/m], the trapezoid rule over
    the records, from F = F_0 at u = 0 (the stage's start).

    Args:
        force: [r] load in the loading sense [N; 2D N/m].
        displacement: [r] its work-conjugate displacement from the stage's start [m].

    Returns:
        [r] the work done on the specimen up to each record.
    """
    f = np.asarray(force, float)
    u = np.asarray(displacement, float)
    if f.size == 0:
        return f
    f_prev = np.concatenate([f[:1], f[:-1]])
    u_prev = np.concatenate([[0.0], u[:-1]])
    return np.cumsum(0.5 * (f_prev + f) * (u - u_prev))


def energy_guard(test, geo, scene: Scene, state=None) -> Guard | None:
    """The records' energy cause of a lab test's loading stage, or None when the test gives
    no ``work(curves, geo)``.

    Args:
        test: the lab test (:class:`jaxdem.labtests.protocol.LabTest`).
        geo: its geometry.
        scene: the loading stage's scene.
        state: the state the stage starts from (default the scene's own).

    Returns:
        ``guard(records) -> step | None``: the step of the first record whose kinetic energy
        exceeds ENERGY_FACTOR × (max(W, 0) + E_0 + floor), E_0 + floor from
        :func:`jaxdem.engine.scene.energy_allowance` at the stage's start.
    """
    work = getattr(test, "work", None)
    if work is None:
        return None
    allowance = energy_allowance(scene.config, scene.params,
                                 scene.state if state is None else state)

    def guard(rec: dict[str, np.ndarray]) -> int | None:
        ke = np.asarray(rec.get("kinetic_energy", ()), float)
        if ke.size == 0:
            return None
        w = np.maximum.accumulate(np.maximum(work(test.curves(rec, geo), geo), 0.0))
        over = np.flatnonzero(ke > ENERGY_FACTOR * (w + allowance))
        return None if over.size == 0 else int(rec["step"][over[0]])

    return guard
