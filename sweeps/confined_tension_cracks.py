"""The cracks before the peak of confined tension (issue 16; docs/validation.md): the 25 x 50
mm cylinder of the scratch index tests, Table 2.7's 3D granite, frictionless particles, grips
free during the confinement, σ_1 = 0 and 60 MPa. Prints the peak, the bonds broken before
it, the axial tension when the 1st, 10th and 50th broke, and the angle of their normals
from the axis.

    taskset -c 0 python sweeps/confined_tension_cracks.py \\
        specimens/cyl3d_25x50mm_r0.8-1.33mm_seed0.nc
"""

import dataclasses
import sys

import jax
import numpy as np

jax.config.update("jax_enable_x64", True)

from jaxdem.labtests.runner import run_test  # noqa: E402
from jaxdem.labtests.setup import Setup  # noqa: E402
from jaxdem.labtests.uniaxial import Uniaxial  # noqa: E402
from jaxdem.specimens.assembly import load  # noqa: E402
from jaxdem.studies.calibrate import Micro  # noqa: E402

a = load(sys.argv[1])
micro = Micro(e_c=78.79e9, ratio=4.0, sigma_c=15e6, tau_c=320e6, beta=0.045)
mat = dataclasses.replace(micro.material(), friction=0.0)
for lat in (0.0, 60e6):
    ds = run_test(Uniaxial("tension", lat, hold_grips=False),
                  Setup(a, beta=micro.beta, material=mat, strengths=micro.strengths()))
    k = ds.attrs["peak_index"]
    step_pk = int(ds.step.values[k])
    cs = ds.crack_step.values
    st, s = ds.step.values, -ds.axial_stress.values
    pre = (cs >= 0) & (cs <= step_pk)
    print(f"sigma_1 = {lat / 1e6:g} MPa: peak {ds.attrs['peak_stress_pa'] / 1e6:.2f} MPa, "
          f"{int(pre.sum())} bonds broken before it ({int((cs >= 0).sum())} in all)")
    order = np.sort(cs[cs >= 0])
    for q in (1, 10, 50):
        if len(order) >= q:
            kq = min(int(np.searchsorted(st, order[q - 1])), len(s) - 1)
            print(f"  axial tension when bond {q} broke: {s[kq] / 1e6:.2f} MPa")
    ang = np.degrees(np.arccos(np.clip(np.abs(ds.crack_normal.values[pre][:, 2]), 0, 1)))
    print(f"  their normals from the axis: median {np.median(ang):.1f} deg, 90th percentile "
          f"{np.percentile(ang, 90):.1f} deg; modes {np.unique(ds.crack_mode.values[pre])}")
