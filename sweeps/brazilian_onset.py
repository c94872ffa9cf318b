"""Where and when a Brazilian disk's first cracks form (issue 18 §2): reads result files of
``jaxdem brazilian`` and prints, per file, one JSON line: the softening onset, N_d and the
nominal stress at the first broken bond, where the first 10 cracks lie (distance from the
centre and from the nearer wall contact, in D), the scenario's f_centre / f_wall and the
three strengths (docs/brazilian.md).

    python sweeps/brazilian_onset.py results/brazilian_D280_onset_*_v0.6.nc
"""

from __future__ import annotations

import json
import sys

import numpy as np
import xarray as xr


def first_cracks(path: str, first: int = 10) -> dict:
    ds = xr.open_dataset(path)
    at = ds.attrs
    d = float(at["diameter_m"])
    c = np.asarray(at["centre_m"], float)[:2]
    nb = ds.n_broken.values
    k = int(np.argmax(nb >= 1)) if nb.max() >= 1 else -1
    pos = ds.crack_position.values[:first, :2] if ds.sizes.get("crack", 0) else np.zeros((0, 2))
    r = np.linalg.norm(pos - c, axis=1) / d
    e = np.array([0.0, 0.5 * d])
    wall = np.minimum(np.linalg.norm(pos - (c - e), axis=1),
                      np.linalg.norm(pos - (c + e), axis=1)) / d
    out = dict(file=path, onset=at.get("material_softening_onset", "centre"),
               beta=float(at["beta"]), diameter_mm=d * 1e3,
               wall_speed_m_per_s=float(at.get("wall_velocity_m_s", np.nan)),
               nd_at_first_crack=int(ds.n_damaged.values[k]) if k >= 0 else None,
               stress_at_first_crack_mpa=float(ds.nominal_stress.values[k]) / 1e6
               if k >= 0 else None,
               first_cracks_from_centre_d=[round(float(v), 3) for v in r],
               first_cracks_from_wall_d=[round(float(v), 3) for v in wall],
               f_centre=float(at["scenario_f_centre"]), f_wall=float(at["scenario_f_wall"]),
               scenario=at["scenario"], nd_at_peak=int(at["n_damaged_at_peak"]),
               nb_at_peak=int(at["n_broken_at_peak"]),
               bts_initiation_mpa=float(at["bts_initiation_pa"]) / 1e6,
               bts_nominal_mpa=float(at["bts_nominal_pa"]) / 1e6,
               bts_peak_mpa=float(at["bts_peak_pa"]) / 1e6,
               steps=int(at["steps"]), wall_time_s=round(float(at["wall_time_s"]), 1))
    ds.close()
    return out


if __name__ == "__main__":
    for p in sys.argv[1:]:
        print(json.dumps(first_cracks(p)), flush=True)
