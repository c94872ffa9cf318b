"""What a jaxdem netCDF file is, decided in one place for ``jaxdem plot``, ``jaxdem
export-vtk``, the command line's refusals and :func:`jaxdem.plots.vtk.export_vtk`.

The kinds, tried in this order:

* ``'assembly'``: ``position``, ``radius`` and ``bonds`` (``jaxdem genesis``);
* ``'map'``: ``beta`` and ``diameter`` dimensions (``jaxdem sweep``, ``jaxdem merge``);
* ``'beta-sweep'``: ``peak_stress`` over ``mode``, ``beta`` and ``seed`` (``jaxdem
  beta-sweep``);
* ``'envelope'``: ``sigma3``, ``sigma1`` and the Hoek–Brown attributes ``hb_m``, ``hb_s``,
  ``hb_sigma_c_pa`` (``jaxdem envelope``);
* ``'result'``: one test's result (a ``test`` attribute, the full crack catalog, or the
  curves of a compression/tension or Brazilian test);
* ``'other'``: none of these.
"""

from __future__ import annotations

ASSEMBLY_VARIABLES = ("position", "radius", "bonds")
CRACK_VARIABLES = ("crack_position", "crack_normal", "crack_step", "crack_mode", "crack_rbar",
                   "crack_damage", "crack_energy")
CURVE_VARIABLES = {"brazilian": ("displacement", "nominal_stress"),
                   "uniaxial": ("axial_strain", "axial_stress"),
                   "notched three-point bending": ("cmod", "load"),
                   "scratch": ("distance", "force_h", "force_v")}
KINDS = ("assembly", "map", "beta-sweep", "envelope", "result", "other")
HB_ATTRS = ("hb_m", "hb_s", "hb_sigma_c_pa")


def file_kind(ds) -> str:
    """The kind of a jaxdem file's Dataset (the module's list, first match wins).

    Args:
        ds: an xarray Dataset read from a netCDF file.

    Returns:
        One of :data:`KINDS`.
    """
    names = set(map(str, ds.variables))
    attrs = getattr(ds, "attrs", {})
    if set(ASSEMBLY_VARIABLES) <= names:
        return "assembly"
    if "beta" in ds.dims and "diameter" in ds.dims:
        return "map"
    if "peak_stress" in names and {"mode", "beta", "seed"} <= set(ds["peak_stress"].dims):
        return "beta-sweep"
    if {"sigma3", "sigma1"} <= names and set(HB_ATTRS) <= set(attrs):
        return "envelope"
    if attrs.get("test") or set(CRACK_VARIABLES) <= names \
            or any(set(v) <= names for v in CURVE_VARIABLES.values()):
        return "result"
    return "other"


def describe_kind(ds) -> str:
    """A phrase for messages naming what a file is ("a map file (jaxdem sweep)"; for
    ``'other'`` its variables).

    Args:
        ds: an xarray Dataset.

    Returns:
        The phrase.
    """
    kind = file_kind(ds)
    test = getattr(ds, "attrs", {}).get("test")
    return {"assembly": "an assembly (jaxdem genesis)",
            "map": "a map file (jaxdem sweep)",
            "beta-sweep": "a beta-sweep file (jaxdem beta-sweep)",
            "envelope": "an envelope file (jaxdem envelope)",
            "result": f"a result file of a {test} test" if test else "a test's result file",
            }.get(kind, "variables: " + (", ".join(sorted(map(str, ds.data_vars))) or "none"))
