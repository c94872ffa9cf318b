"""The one writer of a test's result Dataset: the records over ``record`` (with ``step`` and
``time`` as coordinates), the bond counts, the crack catalog over ``crack``, and the attributes
every result carries (set-up, loading knobs, run statistics, micro-parameters, provenance)."""

from __future__ import annotations

import dataclasses

import numpy as np

from jaxdem.common.provenance import provenance
from jaxdem.engine.loop import RunResult
from jaxdem.engine.records import crack_catalog, crack_variables
from jaxdem.labtests.protocol import LabTest, loading_of
from jaxdem.labtests.setup import Setup
from jaxdem.physics.materials import Material
from jaxdem.specimens.assembly import Assembly


def provenance_attrs(material: Material, a: Assembly) -> dict:
    """Result attributes naming every micro-parameter (``material_*``) and how the assembly
    was made (``assembly_*``), in types netCDF stores.

    Args:
        material: the micro-parameters.
        a: the specimen.

    Returns:
        A dict of netCDF attributes.
    """
    return {**{f"material_{key}": val for key, val in dataclasses.asdict(material).items()},
            **{f"assembly_{key}": (repr(val) if isinstance(val, (list, dict, tuple))
                                   else int(val) if isinstance(val, bool) else val)
               for key, val in a.info.items()}}


def _stage_attrs(stages: dict[str, RunResult]) -> dict:
    out = {}
    for name, r in stages.items():
        out.update({f"{name}_steps": r.steps, f"{name}_stepping_time_s": r.wall_time_s,
                    f"{name}_compile_s": r.compile_s, f"{name}_stopped_by": r.stopped_by})
    return out


def result_dataset(test: LabTest, setup: Setup, res: RunResult, geo,
                   stages: dict[str, RunResult], wall_time: float, call: str | None = None):
    """The result Dataset of one run of ``test``.

    Args:
        test: the laboratory test.
        setup: its set-up (a padded batch member's ghosts carry no load and never break, so
            its records and catalog are the specimen's; the counts exclude the padding).
        res: the loading stage's run.
        geo: the geometry after the first stages.
        stages: the first stages' runs by name (``{'confinement': RunResult}``): their steps,
            stepping and compile times are written as ``<name>_steps`` and so on.
        wall_time: seconds from set-up to the end of the run [s].
        call: the Python call, for ``history`` when not run from the command line.

    Returns:
        An xarray Dataset: the test's variables, ``n_softening``, ``n_damaged`` (N_d),
        ``n_broken`` (N_b), ``kinetic_energy`` over ``record`` (coordinates ``step``,
        ``time`` [s]); the crack catalog over ``crack``; the test's read-outs and every
        set-up, loading and provenance attribute (``incomplete`` 1 for a run cut short: gone
        unstable, or stopped by a time limit).
    """
    import xarray as xr

    a = setup.specimen
    loading = loading_of(test, setup)
    rec = res.records
    dt = float(res.scene.params.dt)
    curves = test.curves(rec, geo)
    counts = rec["bond_counts"]
    step = rec["step"].astype(np.int64)
    data = dict(test.variables(curves, geo))
    data.update({
        "n_softening": ("record", counts[:, 0], {"long_name": "bonds softening now"}),
        "n_damaged": ("record", counts[:, 1], {"long_name": "bonds ever softened, N_d"}),
        "n_broken": ("record", counts[:, 2], {"long_name": "broken bonds, N_b"}),
        "kinetic_energy": ("record", rec["kinetic_energy"], {"units": "J"}),
    })
    cat = crack_catalog(res.scene.params, res.state)
    data.update(crack_variables(cat))
    out = test.readouts(curves, rec, cat, geo, setup)
    k = int(out["peak_index"])
    normal, shear = setup.strengths
    attrs = dict(
        test=test.name, dim=a.dim, beta=setup.beta, seed=setup.seed, dtype=setup.dtype,
        **out,
        n_particles=a.n_particles - setup.ghosts, n_bonds=a.n_bonds - setup.padded_bonds,
        n_broken_at_peak=int(counts[k, 2]) if len(counts) else 0,
        n_damaged_at_peak=int(counts[k, 1]) if len(counts) else 0,
        steps=res.steps, **_stage_attrs(stages),
        wall_time_s=wall_time, stepping_time_s=res.wall_time_s, compile_s=res.compile_s,
        stopped_by=res.stopped_by, unstable=int(res.stopped_by.startswith("unstable")),
        incomplete=int(res.stopped_by.startswith(("unstable", "time limit"))),
        dt_s=dt, dt_crit_s=res.scene.dt_crit,
        damping=float(res.scene.params.damping),
        **{test.velocity_attr: loading.velocity}, **loading.attrs(),
        normal_strength=repr(dataclasses.asdict(normal)),
        shear_strength=repr(dataclasses.asdict(shear)),
        **provenance(call), **provenance_attrs(setup.material, a))
    coords = {"step": ("record", step), "time": ("record", step * dt, {"units": "s"}),
              "axis": list("xyz"[: a.dim])}
    return xr.Dataset(data, coords=coords, attrs=attrs)
