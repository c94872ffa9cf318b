"""What sets ν′ of a bonded packing (issue 16): the static solve's E′ and ν′
(jaxdem.analysis.stiffness, frictionless platens, sliding contacts as the calibration uses)
of one 60 × 120 mm packing as the bond network is made denser or the stiffness ratio changed,
and of the packing of the previous genesis.

    taskset -c 0 python sweeps/poisson_packing.py NEW.nc [OLD.nc]

Prints one JSON line per case: bond coordination, bonds per particle with three bonds or
fewer, E′ [GPa] and ν′.
"""

from __future__ import annotations

import json
import sys

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from jaxdem.analysis.stiffness import closed_set, static_model, tangent_moduli  # noqa: E402
from jaxdem.engine.scene import contact_pairs  # noqa: E402
from jaxdem.labtests.setup import Setup  # noqa: E402
from jaxdem.physics.materials import Material  # noqa: E402
from jaxdem.specimens.assembly import Assembly, load  # noqa: E402

STRAIN = 4e-4  # about 0.3 UCS/E′ at β = ∞ (the middle of the read-out window)


def case(label: str, a: Assembly, ratio: float = 4.0) -> None:
    mat = Material(contact_stiffness_ratio=ratio, bond_stiffness_ratio=ratio)
    model = static_model(Setup(a, material=mat))
    active = closed_set(model, STRAIN, ratio=ratio)
    e, nu = tangent_moduli(model, active, jnp.asarray(50e9), jnp.asarray(ratio))
    deg = np.bincount(a.bonds.ravel(), minlength=a.n_particles)
    print(json.dumps(dict(case=label, ratio=ratio, bond_coordination=round(a.coordination(), 3),
                          three_or_fewer=round(float(np.mean(deg <= 3)), 3),
                          e_gpa=round(float(e) / 1e9, 2), nu=round(float(nu), 3))), flush=True)


def main() -> None:
    new = load(sys.argv[1])
    rbar = float(new.radius.mean())
    case("new genesis, bonds at contacts", new)
    for ratio in (1.0, 2.0):
        case("new genesis, bonds at contacts", new, ratio)
    for gap in (1e-3, 1e-2, 5e-2):
        bonds = contact_pairs(new.position, new.radius, gap * rbar)
        case(f"new genesis, bonds across gaps up to {gap} R", Assembly(
            new.position, new.radius, bonds, new.density, new.info))
    if len(sys.argv) > 2:
        case("previous genesis (shipped before issue 16)", load(sys.argv[2]))


if __name__ == "__main__":
    main()
