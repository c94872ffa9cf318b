"""Tables A.3–A.6 of the thesis (Section A.3: the 3D centre-notched beam, 104 × 30 × 25 mm,
Table A.1's material) read from datasets of `jaxdem sweep notched-beam --dim 3`, side by side
with the thesis' figures (reference/seed_reference.yaml, ``appA_table_A_3_fpz_stages`` to
``appA_table_A_6_notch_geometry``).

The runs (each on one core; the beam is made by the genesis once and kept in the directory):

    D="--dim 3 --beta 0.1 --seeds 0, --assembly-dir specimens"
    jaxdem sweep notched-beam $D --notch-depth-mm 10 --notch-width-mm 0 \\
        --normal-strength-mpa 10 --strength-ratio 10,5,2,1,0.5 --out a4.nc
    jaxdem sweep notched-beam $D --notch-depth-mm 10 --notch-width-mm 0 \\
        --normal-strength-mpa 20,50 --strength-ratio 10 --out a5.nc
    jaxdem sweep notched-beam $D --notch-depth-mm 4,6,8,10 --notch-width-mm 4 \\
        --normal-strength-mpa 10 --strength-ratio 10 --out a6_w4.nc
    jaxdem sweep notched-beam $D --notch-depth-mm 8 --notch-width-mm 3,5,6 \\
        --normal-strength-mpa 10 --strength-ratio 10 --out a6_d8.nc
    python sweeps/appendix_a_3d.py a4.nc a5.nc a6_w4.nc a6_d8.nc \
        --beam specimens/beam3d_L104xD30xT25mm_seed0.nc --json appendix_a_3d.json

The thesis states neither β nor, for Tables A.5 and A.6, the strength ratio; β = 0.1 (Section
A.2: 0.1 or ∞, and softening bonds are shown) and Table A.1's ratio 10 are used. Table A.3's
stages are the thesis' own (A–D before the crack, E its initiation, F the peak, G–H after);
the sweep's are the load at 50/70/80/90 % of the peak on the way up, the first broken bond,
the peak and 90/80 % after it (:data:`jaxdem.studies.notched_beam_sweep.STAGES`), so the
stage rows compare shapes, not the same instants. Each cell is the mean over the seeds found.

Two read-outs of the FPZ are given, both stored by the sweep: of every AE event of the beam
(Section A.4.2's bucket rule), and of the zone grown from the notch tip
(:func:`jaxdem.labtests.notched_beam.notch_zone`: the events within two grain diameters of the
tip line in the x-y plane, and every event chained to them by links of at most two grains),
which leaves out isolated events under the loading cylinder or at the supports. For datasets
written before the sweep stored the zone, ``--beam`` (the beam the sweep cut its notches in)
lets it be read from their AE catalogs.

Prints the tables and writes them as JSON (atomically).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

MM = 1e-3
# Table A.3: stage -> (crack tip, FPZ length, FPZ width, CMOD) [mm]
TABLE_A3 = {"A": (math.nan, 2.30, 3.36, 0.044), "B": (math.nan, 3.70, 5.92, 0.074),
            "C": (math.nan, 5.07, 8.99, 0.109), "D": (math.nan, 5.30, 11.40, 0.130),
            "E": (12.95, 7.55, 14.60, 0.199), "F": (14.00, 7.74, 15.20, 0.227),
            "G": (14.98, 7.84, 14.24, 0.252), "H": (14.98, 7.78, 13.60, 0.287)}
# Table A.4: shear / normal strength ratio -> FPZ width at the peak [mm] (sigma_n 10 MPa)
TABLE_A4 = {10: 14.90, 5: 14.20, 2: 13.30, 1: 7.90, 0.5: 6.66}
# Table A.5: normal strength [MPa] -> FPZ width at the peak [mm] (ratio held)
TABLE_A5 = {10: 14.30, 20: 14.40, 50: 14.85}
# Table A.6: (notch width, notch length) [mm] -> FPZ width at the peak [mm]
TABLE_A6 = {(0, 10): 14.90, (4, 10): 15.20, (4, 8): 15.36, (4, 6): 16.30, (4, 4): 16.80,
            (3, 8): 15.20, (5, 8): 14.90, (6, 8): 15.20}
BETA, SIGMA_N, RATIO = 0.1, 10.0, 10.0  # the cells the thesis' tables hold fixed (see above)


def zone_readout(one, step: int, x_c: float, y_tip: float, y_mouth: float, grain: float
                 ) -> dict:
    """The FPZ grown from the notch tip (x_c, y_tip) [m] of one member (seed) at ``step``, for
    datasets written before the sweep stored it: its AE catalog at the end cut at ``step``,
    read by :func:`jaxdem.labtests.notched_beam.notch_zone`; length and width [mm]."""
    from jaxdem.labtests.notched_beam import notch_zone

    st = np.asarray(one.ae_step.values)
    brk = np.asarray(one.ae_break_step.values)
    pos = np.asarray(one.ae_position.values, float).reshape(len(st), -1)
    ok = (st >= 0) & (st <= step)
    z = notch_zone(pos[ok], (brk[ok] >= 0) & (brk[ok] <= step), x_c, y_mouth,
                   y_tip - y_mouth, grain)
    return _mm(z)


def _mm(z: dict) -> dict:
    return dict(n=z["zone_n_events"], length_mm=z["zone_length_m"] / MM,
                width_mm=z["zone_width_m"] / MM, crack_tip_mm=z["zone_crack_tip_m"] / MM)


def stored_zone(one, stages) -> dict:
    """The zone read-outs the sweep stored (``peak_zone_*``, ``stage_zone_*``), seed means."""
    m = one.mean("seed")
    zone = {"peak": dict(n=float(m.peak_zone_n_events),
                         length_mm=float(m.peak_zone_length) / MM,
                         width_mm=float(m.peak_zone_width) / MM,
                         crack_tip_mm=float(m.peak_zone_crack_tip) / MM)}
    for i, st in enumerate(stages):
        zone[str(st)] = dict(n=float(m.stage_zone_n_events[i]),
                             length_mm=float(m.stage_zone_length[i]) / MM,
                             width_mm=float(m.stage_zone_width[i]) / MM,
                             crack_tip_mm=math.nan)
    return zone


def members(paths: list[str], beam: str | None = None) -> list[dict]:
    """Every member of the datasets with the seed mean of its read-outs: key (notch depth,
    width [mm], beta, sigma_n [MPa], ratio) -> peak FPZ width, length, load, CMOD [mm, N] and
    the stage table."""
    import xarray as xr

    bounds = None
    if beam is not None:
        from jaxdem.specimens.assembly import load

        lo, hi = load(beam).bounds()
        bounds = (np.asarray(lo, float), np.asarray(hi, float))
    rows = {}
    for p in paths:
        ds = xr.open_dataset(p, engine="netcdf4").load()
        if int(ds.attrs["dim"]) != 3:
            raise ValueError(f"{p}: a {ds.attrs['dim']}D sweep; Tables A.3-A.6 are 3D")
        flat = ds.stack(cell=("notch_depth", "notch_width", "beta", "normal_strength",
                              "strength_ratio"))
        for k in range(flat.sizes["cell"]):
            one = flat.isel(cell=k)
            key = (round(float(one.notch_depth) / MM, 3), round(float(one.notch_width) / MM, 3),
                   float(one.beta), round(float(one.normal_strength) / 1e6, 3),
                   float(one.strength_ratio))
            m = one.mean("seed")
            stages = {str(s): dict(
                cmod_mm=float(m.stage_cmod[i]) / MM, crack_tip_mm=float(m.stage_crack_tip[i]) / MM,
                fpz_length_mm=float(m.stage_fpz_length[i]) / MM,
                fpz_length_ahead_mm=float(m.stage_fpz_length_ahead[i]) / MM,
                fpz_width_mm=float(m.stage_fpz_width[i]) / MM,
                n_events=float(m.stage_n_events[i])) for i, s in enumerate(ds.stage.values)}
            zone = {}
            if "peak_zone_width" in ds:
                zone = stored_zone(one, ds.stage.values)
            elif bounds is not None:
                lo, hi = bounds
                g = float(one.grain.mean())
                steps = {"peak": [int(v) for v in np.atleast_1d(one.peak_catalog_step.values)]}
                steps.update({str(s): [int(v) for v in np.atleast_1d(
                    one.stage_step.values[..., i])] for i, s in enumerate(ds.stage.values)})
                for name, per_seed in steps.items():
                    reads = [zone_readout(one.isel(seed=k), st, 0.5 * (lo[0] + hi[0]),
                                          lo[1] + float(one.notch_depth), lo[1], g)
                             for k, st in enumerate(per_seed) if st >= 0]
                    zone[name] = {c: float(np.mean([r[c] for r in reads])) if reads else
                                  math.nan for c in ("n", "length_mm", "width_mm",
                                                     "crack_tip_mm")}
            rows[key] = dict(zone=zone,
                seeds=[int(s) for s in one.seed.values], file=p,
                peak_load_n=float(m.peak_load), cmod_at_peak_mm=float(m.cmod_at_peak) / MM,
                fpz_width_mm=float(m.peak_fpz_width) / MM,
                fpz_width_sd_mm=float(one.peak_fpz_width.std("seed")) / MM,
                fpz_length_mm=float(m.peak_fpz_length) / MM,
                crack_tip_mm=float(m.peak_crack_tip) / MM,
                n_events=float(m.peak_n_events), n_tensile=float(m.n_tensile),
                n_shear=float(m.n_shear), stages=stages)
    return [dict(key=k, **v) for k, v in rows.items()]


def find(rows: list[dict], depth: float, width: float, sigma: float, ratio: float):
    for r in rows:
        d, w, b, s, q = r["key"]
        if (math.isclose(d, depth) and math.isclose(w, width) and math.isclose(b, BETA)
                and math.isclose(s, sigma) and math.isclose(q, ratio)):
            return r
    return None


def tables(rows: list[dict]) -> dict:
    """Tables A.3–A.6 as lists of {thesis, jaxdem} rows (None where no member matches)."""
    out = {"a3": [], "a4": [], "a5": [], "a6": []}
    base = find(rows, 10, 0, SIGMA_N, RATIO)
    for st, (tip, length, width, cmod) in TABLE_A3.items():
        mine = None if base is None else base["stages"].get(st)
        out["a3"].append(dict(stage=st, thesis=dict(crack_tip_mm=tip, fpz_length_mm=length,
                                                    fpz_width_mm=width, cmod_mm=cmod),
                              jaxdem=mine, zone=None if base is None else
                              base["zone"].get(st)))
    for q, w in TABLE_A4.items():
        r = find(rows, 10, 0, SIGMA_N, q)
        out["a4"].append(dict(ratio=q, thesis_fpz_width_mm=w, jaxdem=_peak(r)))
    for s, w in TABLE_A5.items():
        r = find(rows, 10, 0, s, RATIO)
        out["a5"].append(dict(normal_strength_mpa=s, thesis_fpz_width_mm=w, jaxdem=_peak(r)))
    for (nw, nd), w in TABLE_A6.items():
        r = find(rows, nd, nw, SIGMA_N, RATIO)
        out["a6"].append(dict(notch_width_mm=nw, notch_length_mm=nd, thesis_fpz_width_mm=w,
                              jaxdem=_peak(r)))
    return out


def _peak(r):
    if r is None:
        return None
    out = {k: r[k] for k in ("fpz_width_mm", "fpz_width_sd_mm", "fpz_length_mm",
                             "crack_tip_mm", "peak_load_n", "cmod_at_peak_mm", "n_events",
                             "n_tensile", "n_shear", "seeds")}
    out["zone"] = r["zone"].get("peak")
    return out


def _f(v, fmt=".2f") -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def show(t: dict) -> None:
    print("Table A.3 (a = 10 mm, w = 0): stage | thesis CMOD, tip, FPZ length, width (mm) | "
          "jaxdem CMOD, tip, FPZ length (ahead), width (mm), events | zone from the notch: "
          "length, width (mm), events")
    for r in t["a3"]:
        th, m, z = r["thesis"], r["jaxdem"] or {}, r["zone"] or {}
        print(f"  {r['stage']} | {_f(th['cmod_mm'], '.3f')} {_f(th['crack_tip_mm'])} "
              f"{_f(th['fpz_length_mm'])} {_f(th['fpz_width_mm'])} | "
              f"{_f(m.get('cmod_mm'), '.4f')} {_f(m.get('crack_tip_mm'))} "
              f"{_f(m.get('fpz_length_mm'))} ({_f(m.get('fpz_length_ahead_mm'))}) "
              f"{_f(m.get('fpz_width_mm'))} {_f(m.get('n_events'), '.0f')} | "
              f"{_f(z.get('length_mm'))} {_f(z.get('width_mm'))} {_f(z.get('n'), '.0f')}")
    for name, col in (("a4", "ratio"), ("a5", "normal_strength_mpa")):
        print(f"Table {name.upper().replace('A', 'A.')}: {col} | thesis FPZ width | jaxdem FPZ "
              "width, length, peak N, CMOD at peak mm, events (tensile/shear at the end) | "
              "zone from the notch: width, length, events")
        for r in t[name]:
            _peak_row(f"{r[col]:g}", r)
    print("Table A.6: notch width, length (mm) | thesis FPZ width | jaxdem (as above)")
    for r in t["a6"]:
        _peak_row(f"{r['notch_width_mm']:g}, {r['notch_length_mm']:g}", r)


def _peak_row(label: str, r: dict) -> None:
    m = r["jaxdem"] or {}
    z = m.get("zone") or {}
    print(f"  {label} | {r['thesis_fpz_width_mm']:.2f} | {_f(m.get('fpz_width_mm'))} "
          f"{_f(m.get('fpz_length_mm'))} {_f(m.get('peak_load_n'), '.1f')} "
          f"{_f(m.get('cmod_at_peak_mm'), '.4f')} {_f(m.get('n_events'), '.0f')} "
          f"({_f(m.get('n_tensile'), '.0f')}/{_f(m.get('n_shear'), '.0f')}) | "
          f"{_f(z.get('width_mm'))} {_f(z.get('length_mm'))} {_f(z.get('n'), '.0f')}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", help="datasets of jaxdem sweep notched-beam --dim 3")
    ap.add_argument("--beam", default=None, help="the beam file the sweeps cut (for the zone "
                                                 "grown from the notch tip)")
    ap.add_argument("--json", default=None, help="write the tables here (atomically)")
    args = ap.parse_args()
    rows = members(args.sweeps, args.beam)
    t = tables(rows)
    show(t)
    if args.json:
        from jaxdem.bench.throughput import write_json

        write_json(dict(tables=t, members=[{**r, "key": list(r["key"])} for r in rows],
                        spread=_spread(t)), args.json)


def _spread(t: dict) -> dict:
    """The range of the FPZ widths at the peak over each table's rows (the thesis' and ours)."""
    out = {}
    for name in ("a4", "a5", "a6"):
        mine = [r["jaxdem"]["fpz_width_mm"] for r in t[name] if r["jaxdem"]]
        th = [r["thesis_fpz_width_mm"] for r in t[name]]
        zone = [r["jaxdem"]["zone"]["width_mm"] for r in t[name]
                if r["jaxdem"] and r["jaxdem"]["zone"]]
        out[name] = dict(thesis=[min(th), max(th)],
                         jaxdem=[float(np.min(mine)), float(np.max(mine))] if mine else None,
                         zone=[float(np.nanmin(zone)), float(np.nanmax(zone))] if zone
                         else None)
    return out


if __name__ == "__main__":
    main()
