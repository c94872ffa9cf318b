"""What sets ν′ of a bonded packing (issue 16): the static solve's E′ and ν′
(jaxdem.analysis.stiffness, frictionless platens, sliding contacts as the calibration uses)
of one 60 × 120 mm packing as the bond network is made denser, the stiffness ratio changed or
the point contacts' share of the stiffness changed (``Material.contact_2d``: ``series``, the
default, E_c t per contact; ``v4``, 2E_c t, twice as stiff; ``literal``, 2E_c(R_A + R_B) t/m,
about 1/200 of ``series`` at these radii, the bonds nearly alone; the platens' springs kept at
``series``'s), and of the packing of the previous genesis.

    taskset -c 0 python sweeps/poisson_packing.py NEW.nc [OLD.nc]

Prints one JSON line per case: bond coordination, bonds per particle with three bonds or
fewer, the share of bonded pairs whose point contact the solve left closed and the median
angle of the closed and the open ones from the loading axis, E′ [GPa] and ν′. One case holds
every bonded pair's contact closed and sticking (bilateral); three deepen the bonded pairs'
locked-in overlaps by 0.1, 0.3 and 1 µm.
"""

from __future__ import annotations

import dataclasses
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


def case(label: str, a: Assembly, ratio: float = 4.0, contact_2d: str = "series",
         bilateral: bool = False, pre_overlap: float = 0.0) -> None:
    """One static solve; ``bilateral``: every bonded pair's point contact held closed and
    sticking (it then acts in tension too), the free contacts as the closed set has them;
    ``pre_overlap`` [m]: every bonded pair's locked-in overlap deepened by this (a packing
    whose bonds were installed under a higher isotropic stress; the bonds then hold the
    extra overlap in a self-equilibrated prestress)."""
    mat = Material(contact_stiffness_ratio=ratio, bond_stiffness_ratio=ratio,
                   contact_2d=contact_2d)
    model = static_model(Setup(a, material=mat))
    if contact_2d != "series":
        # the platens' springs are a factor of the particles' contact (physics.walls): keep
        # them at the default convention's, so that only the particle contacts change
        ref = static_model(Setup(a, material=dataclasses.replace(mat, contact_2d="series")))
        model = dataclasses.replace(model, top_k=ref.top_k, bottom_k=ref.bottom_k)
    if pre_overlap:
        g0 = model.g0.copy()
        g0[:model.n_bonds] = np.minimum(g0[:model.n_bonds], 0.0) - pre_overlap
        model = dataclasses.replace(model, g0=g0)
    active = closed_set(model, STRAIN, ratio=ratio)
    nb = model.n_bonds
    closed = active.contacts[:nb].copy()
    if bilateral:
        contacts = active.contacts.copy()
        contacts[:nb] = True
        active = dataclasses.replace(active, contacts=contacts,
                                     stick=np.ones_like(contacts))
    e, nu = tangent_moduli(model, active, jnp.asarray(50e9), jnp.asarray(ratio))
    deg = np.bincount(a.bonds.ravel(), minlength=a.n_particles)
    d = a.position[a.bonds[:, 1]] - a.position[a.bonds[:, 0]]
    axial = np.degrees(np.arccos(np.abs(d[:, -1]) / np.linalg.norm(d, axis=1)))
    print(json.dumps(dict(case=label, ratio=ratio, contact_2d=contact_2d, bilateral=bilateral,
                          pre_overlap_m=pre_overlap,
                          bond_coordination=round(a.coordination(), 3),
                          three_or_fewer=round(float(np.mean(deg <= 3)), 3),
                          bonded_contacts_closed=round(float(closed.mean()), 3),
                          closed_angle_from_axis_median_deg=round(float(
                              np.median(axial[closed])), 1),
                          open_angle_from_axis_median_deg=round(float(
                              np.median(axial[~closed])), 1) if (~closed).any() else None,
                          e_gpa=round(float(e) / 1e9, 2), nu=round(float(nu), 3))), flush=True)


def main() -> None:
    new = load(sys.argv[1])
    rbar = float(new.radius.mean())
    case("new genesis, bonds at contacts", new)
    for ratio in (1.0, 2.0):
        case("new genesis, bonds at contacts", new, ratio)
    for contact in ("v4", "literal"):
        case("new genesis, bonds at contacts", new, contact_2d=contact)
    case("new genesis, bonds at contacts", new, bilateral=True)
    for pre in (1e-7, 3e-7, 1e-6):
        case("new genesis, bonds at contacts", new, pre_overlap=pre)
    for gap in (1e-3, 1e-2, 5e-2):
        bonds = contact_pairs(new.position, new.radius, gap * rbar)
        case(f"new genesis, bonds across gaps up to {gap} R", Assembly(
            new.position, new.radius, bonds, new.density, new.info))
    if len(sys.argv) > 2:
        case("previous genesis (shipped before issue 16)", load(sys.argv[2]))


if __name__ == "__main__":
    main()
