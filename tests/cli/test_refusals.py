"""The command line's doors (issue 17): every bad input refused before any compute, as one
line on stderr naming the flag in its own unit, with exit status 2; --out checked first;
flags that do not apply refused; --seeds as a count or a list; --version; --help without
os.sched_getaffinity; plot of a file without a suffix."""

from __future__ import annotations

import os
import pathlib
import shutil
import sys
import time

import numpy as np
import pytest
import xarray as xr

from jaxdem.cli.main import main, parser
from jaxdem.specimens.shipped import shipped_dir

REPO = pathlib.Path(__file__).resolve().parents[2]
MAP = REPO / "results" / "brazilian_map_small.nc"
RECT = shipped_dir() / "rect2d_25x50mm_seed0.nc"
DISK = shipped_dir() / "disks" / "disk2d_D40mm_seed0.nc"
PRISM = shipped_dir() / "prism3d_24x12x12mm_seed0.nc"


class Computed(AssertionError):
    """Raised by a compute entry point the refusals must never reach."""


COMPUTE = [("jaxdem.labtests.runner", "run_staged"), ("jaxdem.engine.loop", "run"),
           ("jaxdem.specimens.genesis", "make_assembly"), ("jaxdem.specimens.genesis",
                                                          "pack_box"),
           ("jaxdem.specimens.disks", "cached_disk"), ("jaxdem.specimens.disks",
                                                      "disk_specimen"),
           ("jaxdem.studies.maps", "sweep"), ("jaxdem.studies.maps", "merge_maps"),
           ("jaxdem.studies.beta_sweep", "beta_sweep"),
           ("jaxdem.studies.envelope", "failure_envelope"),
           ("jaxdem.studies.calibrate", "calibrate"),
           ("jaxdem.bench.throughput", "run_bench"), ("jaxdem.plots.figures", "save_figure"),
           ("jaxdem.specimens.beams", "cached_beam"),
           ("jaxdem.studies.bending_sweep", "sweep"),
           ("jaxdem.studies.notched_beam_sweep", "sweep"),
           ("jaxdem.studies.weibull_tension", "sweep"),
           ("jaxdem.studies.weibull_tension", "cached_parent"),
           ("jaxdem.studies.scratch_sweep", "sweep"), ("jaxdem.specimens.prism", "cached_prism")]


@pytest.fixture
def no_compute(monkeypatch):
    """Every compute (and write) entry point of the commands raises :class:`Computed`."""
    import importlib

    for mod, name in COMPUTE:
        def boom(*a, _name=f"{mod}.{name}", **k):
            raise Computed(f"{_name} was called: the refusal came after compute")

        monkeypatch.setattr(importlib.import_module(mod), name, boom)


def make_files(tmp_path: pathlib.Path) -> pathlib.Path:
    """Bad inputs on disk: a truncated netCDF, a text file, an empty file, a result file (no
    assembly variables), a folder, existing output files, a file beside its .png."""
    (tmp_path / "truncated.nc").write_bytes(RECT.read_bytes()[:3000])
    (tmp_path / "notnetcdf.nc").write_text("not a netCDF file\n")
    (tmp_path / "empty.nc").write_bytes(b"")
    xr.Dataset({"axial_strain": ("record", np.zeros(3)),
                "axial_stress": ("record", np.zeros(3))},
               attrs={"test": "uniaxial"}).to_netcdf(tmp_path / "result.nc", engine="netcdf4")
    (tmp_path / "adir").mkdir()
    (tmp_path / "exists.nc").write_bytes(b"keep me")
    (tmp_path / "exists.json").write_text("{}")
    shutil.copy(MAP, tmp_path / "map.nc")
    (tmp_path / "map.png").write_bytes(b"an earlier figure")
    (tmp_path / "afile").write_text("a file where a folder is wanted")
    with xr.open_dataset(DISK, engine="netcdf4") as ds:  # a genesis that failed
        ds.load().assign_attrs(equilibrium_reached=0).to_netcdf(tmp_path / "failed.nc",
                                                                engine="netcdf4")
    return tmp_path


@pytest.fixture
def files(tmp_path):
    return make_files(tmp_path)


def _tree(root: pathlib.Path) -> dict:
    return {str(p.relative_to(root)): p.stat().st_size if p.is_file() else -1
            for p in root.rglob("*")}


T = "{tmp}"  # the test's folder
CAL = ["--e-gpa", "51.18", "--nu", "0.29", "--ucs-mpa", "93.53", "--uts-mpa", "8.37"]

# (id, argv, the flag the line names, the unit it must show ('' none))
CASES = [
    # numbers out of range, in the flag's own unit
    ("diameter-small", ["brazilian", "--diameter-mm", "5"], "--diameter-mm", "mm"),
    ("diameter-huge", ["brazilian", "--diameter-mm", "20000"], "--diameter-mm", "mm"),
    ("diameter-nan", ["brazilian", "--diameter-mm", "nan"], "--diameter-mm", "mm"),
    ("diameter-text", ["brazilian", "--diameter-mm", "abc"], "--diameter-mm", "mm"),
    ("width-zero", ["uniaxial", "--width-mm", "0"], "--width-mm", "mm"),
    ("height-negative", ["uniaxial", "--height-mm", "-10"], "--height-mm", "mm"),
    ("genesis-diameter", ["genesis", "--dim", "3", "--diameter-mm", "1", "--out",
                          f"{T}/g.nc"], "--diameter-mm", "mm"),
    ("demo-width", ["demo", "--width-mm", "1e9"], "--width-mm", "mm"),
    ("platen-speed-zero", ["uniaxial", "--platen-speed-m-per-s", "0"],
     "--platen-speed-m-per-s", "m/s"),
    ("wall-speed-huge", ["brazilian", "--wall-speed-m-per-s", "100"], "--wall-speed-m-per-s",
     "m/s"),
    ("max-steps-zero", ["uniaxial", "--max-steps", "0"], "--max-steps", "steps"),
    ("max-steps-fraction", ["uniaxial", "--max-steps", "1.5"], "--max-steps", "steps"),
    ("record-every-zero", ["brazilian", "--record-every", "0"], "--record-every", "steps"),
    ("ramp-negative", ["uniaxial", "--ramp-steps", "-1"], "--ramp-steps", "steps"),
    ("stop-fraction-one", ["uniaxial", "--stop-fraction", "1"], "--stop-fraction", ""),
    ("seating-stress-huge", ["brazilian", "--seating-stress-mpa", "500"],
     "--seating-stress-mpa", "MPa"),
    ("wall-friction-negative", ["brazilian", "--wall-friction", "-0.1"], "--wall-friction",
     ""),
    ("triaxial-unconfined", ["triaxial", "--confining-mpa", "0"], "--confining-mpa", "MPa"),
    ("confining-huge", ["uniaxial", "--confining-mpa", "2000"], "--confining-mpa", "MPa"),
    ("beta-zero", ["uniaxial", "--beta", "0"], "--beta", ""),
    ("seed-negative", ["uniaxial", "--seed", "-1"], "--seed", ""),
    ("workers-negative", ["sweep", "brazilian", "--workers", "-1", "--out", f"{T}/m.nc"],
     "--workers", ""),
    ("batch-size-zero", ["sweep", "brazilian", "--batch-size", "0", "--out", f"{T}/m.nc"],
     "--batch-size", ""),
    ("cpu-devices-zero", ["sweep", "brazilian", "--cpu-devices", "0", "--out", f"{T}/m.nc"],
     "--cpu-devices", ""),
    ("mode-unknown", ["uniaxial", "--mode", "shear"], "--mode", ""),
    ("dim-unknown", ["sweep", "brazilian", "--dim", "4", "--out", f"{T}/m.nc"], "--dim", ""),
    # lists: bad members, duplicates, the envelope's zero
    ("beta-list-text", ["sweep", "brazilian", "--beta", "0.1,x", "--out", f"{T}/m.nc"],
     "--beta", ""),
    ("beta-duplicate", ["sweep", "brazilian", "--beta", "0.1,0.1", "--out", f"{T}/m.nc"],
     "--beta", ""),
    ("beta-sweep-duplicate", ["beta-sweep", "--beta", "inf,1,inf"], "--beta", ""),
    ("diameter-duplicate", ["sweep", "brazilian", "--diameter-mm", "40,40", "--out",
                            f"{T}/m.nc"], "--diameter-mm", "mm"),
    ("diameter-list-small", ["sweep", "brazilian", "--diameter-mm", "40,5", "--out",
                             f"{T}/m.nc"], "--diameter-mm", "mm"),
    ("envelope-no-zero", ["envelope", "--compression-confining-mpa", "10,20"],
     "--compression-confining-mpa", "MPa"),
    ("envelope-negative", ["envelope", "--tension-confining-mpa", "0,-5"],
     "--tension-confining-mpa", "MPa"),
    ("seeds-negative", ["sweep", "brazilian", "--seeds", "-1", "--out", f"{T}/m.nc"],
     "--seeds", ""),
    ("seeds-duplicate", ["sweep", "brazilian", "--seeds", "3,3", "--out", f"{T}/m.nc"],
     "--seeds", ""),
    ("seeds-zero-count", ["beta-sweep", "--seeds", "0"], "--seeds", ""),
    ("seeds-negative-in-list", ["beta-sweep", "--seeds", "2,-1"], "--seeds", ""),
    ("bench-part-unknown", ["bench", "--parts", "foo"], "--parts", ""),
    ("bench-part-duplicate", ["bench", "--parts", "batch,batch"], "--parts", ""),
    # step counts a run cannot honour
    ("max-steps-not-multiple", ["uniaxial", "--max-steps", "50"], "--max-steps", "steps"),
    ("seating-steps-not-multiple", ["brazilian", "--seating-max-steps", "150"],
     "--seating-max-steps", "steps"),
    ("demo-max-steps", ["demo", "--max-steps", "50"], "--max-steps", "steps"),
    # flags that do not apply
    ("dim-beside-assembly", ["uniaxial", "--assembly", str(RECT), "--dim", "3"], "--dim", ""),
    ("width-beside-assembly", ["uniaxial", "--assembly", str(RECT), "--width-mm", "30"],
     "--width-mm", ""),
    ("height-beside-assembly", ["triaxial", "--assembly", str(RECT), "--height-mm", "50"],
     "--height-mm", ""),
    ("diameter-beside-assembly", ["envelope", "--assembly", str(RECT), "--diameter-mm", "40"],
     "--diameter-mm", ""),
    ("save-beside-assembly", ["beta-sweep", "--assembly", str(RECT), "--save-assembly",
                              f"{T}/s.nc"], "--save-assembly", ""),
    ("disk-diameter-beside-assembly", ["brazilian", "--assembly", str(DISK), "--diameter-mm",
                                       "40"], "--diameter-mm", ""),
    ("brazilian-dim-beside-assembly", ["brazilian", "--assembly", str(DISK), "--dim", "3"],
     "--dim", ""),
    ("diameter-with-2d", ["uniaxial", "--dim", "2", "--diameter-mm", "40"], "--diameter-mm",
     ""),
    ("width-with-3d", ["triaxial", "--dim", "3", "--width-mm", "40"], "--width-mm", ""),
    ("genesis-diameter-2d", ["genesis", "--diameter-mm", "40", "--out", f"{T}/g.nc"],
     "--diameter-mm", ""),
    ("thickness-with-2d", ["brazilian", "--dim", "2", "--thickness-mm", "10"],
     "--thickness-mm", ""),
    ("thickness-over-diameter", ["brazilian", "--dim", "3", "--diameter-mm", "40",
                                 "--thickness-mm", "50"], "--thickness-mm", "mm"),
    ("thickness-in-sweep", ["sweep", "brazilian", "--dim", "3", "--thickness-mm", "10",
                            "--out", f"{T}/m.nc"], "--thickness-mm", ""),
    ("workers-beside-scheduler", ["sweep", "brazilian", "--scheduler", "tcp://h:8786",
                                  "--workers", "2", "--out", f"{T}/m.nc"], "--workers", ""),
    ("cpu-devices-with-workers", ["sweep", "brazilian", "--workers", "2", "--cpu-devices",
                                  "2", "--out", f"{T}/m.nc"], "--cpu-devices", ""),
    ("seating-steps-unseated", ["brazilian", "--seating-stress-mpa", "0",
                                "--seating-max-steps", "1000"], "--seating-max-steps", ""),
    ("peer-full-alone", ["bench", "--peer-full"], "--peer-full", ""),
    ("map-out-without-map", ["bench", "--map-out", f"{T}/m.nc"], "--map-out", ""),
    ("assembly-dir-without-map", ["bench", "--parts", "blocks", "--assembly-dir", f"{T}/d"],
     "--assembly-dir", ""),
    ("scheduler-empty", ["sweep", "brazilian", "--scheduler", "", "--out", f"{T}/m.nc"],
     "--scheduler", ""),
    # files read: missing, truncated, not netCDF, not an assembly, a folder, not a disk
    ("assembly-missing", ["uniaxial", "--assembly", f"{T}/missing.nc"], "--assembly", ""),
    ("assembly-truncated", ["uniaxial", "--assembly", f"{T}/truncated.nc"], "--assembly", ""),
    ("assembly-not-netcdf", ["triaxial", "--assembly", f"{T}/notnetcdf.nc"], "--assembly",
     ""),
    ("assembly-empty-file", ["beta-sweep", "--assembly", f"{T}/empty.nc"], "--assembly", ""),
    ("assembly-is-result", ["uniaxial", "--assembly", f"{T}/result.nc"], "--assembly", ""),
    ("assembly-is-map", ["envelope", "--assembly", f"{T}/map.nc"], "--assembly", ""),
    ("assembly-is-folder", ["uniaxial", "--assembly", f"{T}/adir"], "--assembly", ""),
    ("assembly-not-a-disk", ["brazilian", "--assembly", str(RECT)], "--assembly", ""),
    ("assembly-failed-genesis", ["brazilian", "--assembly", f"{T}/failed.nc"], "--assembly", ""),
    ("assembly-dir-is-file", ["brazilian", "--assembly-dir", f"{T}/afile"],
     "--assembly-dir", ""),
    ("merge-missing", ["merge", f"{T}/missing.nc", "--out", f"{T}/m.nc"], "no such map file",
     ""),
    ("merge-not-a-map", ["merge", str(RECT), "--out", f"{T}/m.nc"], "MAP", ""),
    ("merge-twice", ["merge", f"{T}/map.nc", f"{T}/map.nc", "--out", f"{T}/m.nc"], "MAP", ""),
    ("merge-truncated", ["merge", f"{T}/truncated.nc", "--out", f"{T}/m.nc"], "MAP", ""),
    ("plot-missing", ["plot", f"{T}/missing.nc"], "FILE", ""),
    ("plot-folder", ["plot", f"{T}/adir"], "FILE", ""),
    ("plot-not-netcdf", ["plot", f"{T}/notnetcdf.nc"], "FILE", ""),
    # files written: checked first, before any compute
    ("out-folder", ["uniaxial", "--assembly", str(RECT), "--out", f"{T}/adir"], "--out", ""),
    ("out-empty", ["genesis", "--out", ""], "--out", ""),
    ("out-no-folder", ["brazilian", "--assembly", str(DISK), "--out", f"{T}/nowhere/x.nc"],
     "--out", ""),
    ("out-folder-is-file", ["envelope", "--out", f"{T}/afile/x.nc"], "--out", ""),
    ("out-exists-sweep", ["sweep", "brazilian", "--out", f"{T}/exists.nc"], "--force", ""),
    ("out-exists-merge", ["merge", f"{T}/map.nc", "--out", f"{T}/exists.nc"], "--force", ""),
    ("out-exists-genesis", ["genesis", "--out", f"{T}/exists.nc"], "--force", ""),
    ("out-exists-beta-sweep", ["beta-sweep", "--out", f"{T}/exists.nc"], "--force", ""),
    ("out-is-input", ["plot", f"{T}/map.nc", "--out", f"{T}/map.nc", "--force"], "--out", ""),
    ("merge-out-is-input", ["merge", f"{T}/map.nc", "--out", f"{T}/map.nc", "--force"],
     "--out", ""),
    ("plot-default-exists", ["plot", f"{T}/map.nc"], "--out", ""),
    ("plot-format", ["plot", f"{T}/map.nc", "--out", f"{T}/fig.xyz"], "--out", ""),
    ("out-is-save-assembly", ["uniaxial", "--out", f"{T}/x.nc", "--save-assembly",
                              f"{T}/x.nc"], "--save-assembly", ""),
    ("save-assembly-folder", ["uniaxial", "--save-assembly", f"{T}/adir"], "--save-assembly",
     ""),
    ("bench-json-exists", ["bench", "--json", f"{T}/exists.json"], "--json", ""),
    ("bench-map-out-exists", ["bench", "--parts", "map", "--map-out", f"{T}/exists.json"],
     "--map-out", ""),
    ("bench-same-files", ["bench", "--json", f"{T}/b.json", "--markdown", f"{T}/b.json"],
     "--markdown", ""),
    # calibrate: targets in their units, missing targets, UTS above UCS, its own flags
    ("calibrate-e-zero", ["calibrate", *CAL[2:], "--e-gpa", "0"], "--e-gpa", "GPa"),
    ("calibrate-nu-one", ["calibrate", *CAL[:2], *CAL[4:], "--nu", "1"], "--nu", ""),
    ("calibrate-ucs-negative", ["calibrate", *CAL[:4], *CAL[6:], "--ucs-mpa", "-5"],
     "--ucs-mpa", "MPa"),
    ("calibrate-uts-nan", ["calibrate", *CAL[:6], "--uts-mpa", "nan"], "--uts-mpa", "MPa"),
    ("calibrate-no-target", ["calibrate", *CAL[:6], "--out", f"{T}/c.nc"], "--uts-mpa", ""),
    ("calibrate-stiffness-ratio", ["calibrate", *CAL, "--stiffness-ratio", "0.1"],
     "--stiffness-ratio", ""),
    ("calibrate-shear-ratio", ["calibrate", *CAL, "--shear-ratio", "0.5"], "--shear-ratio",
     ""),
    ("calibrate-uts-above-ucs", ["calibrate", *CAL[:4], "--ucs-mpa", "5", "--uts-mpa", "8",
                                 "--out", f"{T}/c.nc"], "--uts-mpa", "MPa"),
    ("calibrate-beta-text", ["calibrate", *CAL, "--beta", "soft"], "--beta", ""),
    ("calibrate-beta-zero", ["calibrate", *CAL, "--beta", "0"], "--beta", ""),
    ("calibrate-tolerance-zero", ["calibrate", *CAL, "--tolerance", "0"], "--tolerance",
     "relative"),
    ("calibrate-max-simulations", ["calibrate", *CAL, "--max-simulations", "4"],
     "--max-simulations", "simulations"),
    ("calibrate-seeds-duplicate", ["calibrate", *CAL, "--seeds", "1,1"], "--seeds", ""),
    ("calibrate-dim-beside-assembly", ["calibrate", *CAL, "--assembly", str(RECT), "--dim",
                                       "3", "--out", f"{T}/c.nc"], "--dim", ""),
    ("calibrate-assembly-is-result", ["calibrate", *CAL, "--assembly", f"{T}/result.nc",
                                      "--out", f"{T}/c.nc"], "--assembly", ""),
    ("calibrate-no-out", ["calibrate", *CAL], "--out", ""),
    ("calibrate-out-exists", ["calibrate", *CAL, "--out", f"{T}/exists.nc"], "--force", ""),
    ("speed-beside-loading", ["brazilian", "--loading", "thesis", "--wall-speed-m-per-s",
                              "0.1"], "--wall-speed-m-per-s", ""),
    ("speed-beside-loading-sweep", ["sweep", "brazilian", "--loading", "thesis-strain-rate",
                                    "--wall-speed-m-per-s", "0.1", "--out", f"{T}/m.nc"],
     "--wall-speed-m-per-s", ""),
    ("onset-brittle", ["brazilian", "--beta", "inf", "--softening-onset", "edge"],
     "--softening-onset", ""),
    ("onset-unknown", ["uniaxial", "--beta", "0.1", "--softening-onset", "middle"],
     "--softening-onset", ""),
    ("bending-depth-small", ["bending", "--depth-mm", "5"], "--depth-mm", "mm"),
    ("bending-lambda-4pb", ["bending", "--kind", "4pb", "--lambda", "0.8"], "--lambda", ""),
    ("bending-lambda-beside-span", ["bending", "--span-mm", "50", "--lambda", "1"], "--lambda",
     ""),
    ("bending-notch-3pb", ["bending", "--notch-mm", "5"], "--notch-mm", ""),
    ("bending-notch-deep", ["bending", "--kind", "4pb-notched", "--depth-mm", "60",
                            "--notch-mm", "30"], "--notch-mm", "mm"),
    ("bending-outer-3pb", ["bending", "--no-outer-supports"], "--no-outer-supports", ""),
    ("bending-overhang-3pb", ["bending", "--overhang-mm", "10"], "--overhang-mm", ""),
    ("bending-no-outer-narrow", ["bending", "--kind", "4pb", "--depth-mm", "100",
                                 "--load-width-mm", "20", "--no-outer-supports"],
     "--no-outer-supports", "mm"),
    ("sweep-bending-mixed-stop", ["sweep", "bending", "--kind", "3pb-rebar,4pb", "--out",
                                  f"{T}/m.nc"], "--stop-fraction", ""),
    ("sweep-bending-no-outer-deep", ["sweep", "bending", "--kind", "4pb", "--depth-mm",
                                     "100,160", "--load-width-mm", "70",
                                     "--no-outer-supports", "--out", f"{T}/m.nc"],
     "--no-outer-supports", "mm"),
    ("bending-overhang-no-outer", ["bending", "--kind", "4pb", "--no-outer-supports",
                                   "--overhang-mm", "10"], "--overhang-mm", ""),
    ("sweep-bending-overhang-3pb", ["sweep", "bending", "--kind", "3pb-rebar",
                                    "--overhang-mm", "10", "--out", f"{T}/m.nc"],
     "--overhang-mm", ""),
    ("sweep-brazilian-overhang", ["sweep", "brazilian", "--overhang-mm", "10", "--out",
                                  f"{T}/m.nc"], "--overhang-mm", ""),
    ("bending-span-off-beam", ["bending", "--assembly", str(RECT), "--lambda", "1.6"],
     "--assembly", ""),
    ("bending-depth-beside-assembly", ["bending", "--assembly", str(RECT), "--depth-mm", "30"],
     "--depth-mm", ""),
    ("scratch-depth-zero", ["scratch", "--depth-mm", "0"], "--depth-mm", "mm"),
    ("scratch-depth-below-height", ["scratch", "--depth-mm", "60"], "--depth-mm", "mm"),
    ("scratch-width-past-prism", ["scratch", "--width-mm", "30"], "--width-mm", "mm"),
    ("scratch-speed-high", ["scratch", "--speed-m-per-s", "60"], "--speed-m-per-s", "m/s"),
    ("scratch-distance-past-end", ["scratch", "--distance-mm", "150"], "--distance-mm", "mm"),
    ("scratch-cutter-unknown", ["scratch", "--cutter", "round"], "--cutter", ""),
    ("scratch-2d-assembly", ["scratch", "--assembly", str(RECT)], "--assembly", ""),
    ("scratch-height-beside-assembly", ["scratch", "--assembly", str(PRISM), "--height-mm",
                                        "30"], "--height-mm", ""),
    ("scratch-layer-thickness-alone", ["scratch", "--layer-thickness-mm", "8"],
     "--layer-thickness-mm", ""),
    ("scratch-layer-past-prism", ["scratch", "--layer-material", "soft", "--layer-centre-mm",
                                  "95"], "--layer-centre-mm", "mm"),
    ("scratch-layer-material-unknown", ["scratch", "--layer-material", "granite"],
     "--layer-material", ""),
    ("scratch-layer-thickness-zero", ["scratch", "--layer-material", "hard",
                                      "--layer-thickness-mm", "0"], "--layer-thickness-mm", "mm"),
    ("notched-thickness-2d", ["notched-beam", "--thickness-mm", "20"], "--thickness-mm", ""),
    ("notched-refine-3d", ["notched-beam", "--dim", "3", "--refine-level", "1"],
     "--refine-level", ""),
    ("notched-phi-unrefined", ["notched-beam", "--refine-level", "0", "--phi", "0.5"],
     "--phi", ""),
    ("notched-dim-beside-assembly", ["notched-beam", "--assembly", str(RECT), "--dim", "3"],
     "--dim", ""),
    ("notched-crack-deep", ["notched-beam", "--depth-mm", "60", "--crack-mm", "60"],
     "--crack-mm", "mm"),
    ("notched-crack-zero", ["notched-beam", "--crack-mm", "0"], "--crack-mm", "mm"),
    ("notched-nose-wide", ["notched-beam", "--span-mm", "100", "--nose-radius-mm", "50"],
     "--nose-radius-mm", "mm"),
    ("notched-span-off-beam", ["notched-beam", "--length-mm", "160", "--span-mm", "170"],
     "--span-mm", ""),
    ("notched-refine-level", ["notched-beam", "--refine-level", "5"], "--refine-level",
     "levels"),
    ("notched-phi", ["notched-beam", "--phi", "1.5"], "--phi", ""),
    ("notched-offset-off-span", ["notched-beam", "--notch-offset-mm", "80"],
     "--notch-offset-mm", "mm"),
    ("notched-balance-zero", ["notched-beam", "--force-balance", "0"], "--force-balance", ""),
    ("notched-speed-zero", ["notched-beam", "--load-speed-m-per-s", "0"],
     "--load-speed-m-per-s", "m/s"),
    ("notched-depth-beside-assembly", ["notched-beam", "--assembly", str(RECT), "--depth-mm",
                                       "30"], "--depth-mm", ""),
    ("notched-assembly-narrow", ["notched-beam", "--assembly", str(RECT)], "--assembly", ""),
    # sweep bending (issue 20): its numbers in their units, its kinds, the other test's flags
    ("sweep-bending-depth-small", ["sweep", "bending", "--depth-mm", "25,5", "--out",
                                   f"{T}/m.nc"], "--depth-mm", "mm"),
    ("sweep-bending-depth-huge", ["sweep", "bending", "--depth-mm", "9000", "--out",
                                  f"{T}/m.nc"], "--depth-mm", ""),  # past the memory
    ("sweep-bending-depth-duplicate", ["sweep", "bending", "--depth-mm", "50,50", "--out",
                                       f"{T}/m.nc"], "--depth-mm", "mm"),
    ("sweep-bending-kind-unknown", ["sweep", "bending", "--kind", "3pb,4pb", "--out",
                                    f"{T}/m.nc"], "--kind", ""),
    ("sweep-bending-lambda-zero", ["sweep", "bending", "--lambda", "0", "--out", f"{T}/m.nc"],
     "--lambda", ""),
    ("sweep-bending-lambda-beside-4pb", ["sweep", "bending", "--kind", "4pb", "--lambda",
                                         "1.6", "--out", f"{T}/m.nc"], "--lambda", ""),
    ("sweep-bending-load-width-zero", ["sweep", "bending", "--kind", "4pb",
                                       "--load-width-mm", "0", "--out", f"{T}/m.nc"],
     "--load-width-mm", "mm"),
    ("sweep-bending-load-width-3pb", ["sweep", "bending", "--load-width-mm", "20", "--out",
                                      f"{T}/m.nc"], "--load-width-mm", ""),
    ("sweep-bending-speed-high", ["sweep", "bending", "--load-speed-m-per-s", "60", "--out",
                                  f"{T}/m.nc"], "--load-speed-m-per-s", "m/s"),
    ("sweep-bending-beta-zero", ["sweep", "bending", "--beta", "inf,0", "--out", f"{T}/m.nc"],
     "--beta", ""),
    ("sweep-bending-diameter", ["sweep", "bending", "--diameter-mm", "40", "--out",
                                f"{T}/m.nc"], "--diameter-mm", ""),
    ("sweep-bending-workers", ["sweep", "bending", "--workers", "2", "--out", f"{T}/m.nc"],
     "--workers", ""),
    ("sweep-bending-max-steps-off-record", ["sweep", "bending", "--max-steps", "150",
                                            "--out", f"{T}/m.nc"], "--max-steps", "steps"),
    ("sweep-bending-out-exists", ["sweep", "bending", "--out", f"{T}/exists.nc"], "--force",
     ""),
    # sweep notched-beam (issue 22): its numbers in their units, the other sweeps' flags
    ("sweep-notched-notch-at-depth", ["sweep", "notched-beam", "--notch-depth-mm", "4,60",
                                      "--out", f"{T}/m.nc"], "--notch-depth-mm", "mm"),
    ("sweep-notched-notch-zero", ["sweep", "notched-beam", "--notch-depth-mm", "0",
                                  "--out", f"{T}/m.nc"], "--notch-depth-mm", "mm"),
    ("sweep-notched-width-negative", ["sweep", "notched-beam", "--notch-width-mm", "0,-1",
                                      "--out", f"{T}/m.nc"], "--notch-width-mm", "mm"),
    ("sweep-notched-strength-zero", ["sweep", "notched-beam", "--normal-strength-mpa", "0",
                                     "--out", f"{T}/m.nc"], "--normal-strength-mpa", "MPa"),
    ("sweep-notched-ratio-duplicate", ["sweep", "notched-beam", "--strength-ratio", "2,2",
                                       "--out", f"{T}/m.nc"], "--strength-ratio", ""),
    ("sweep-notched-beta-zero", ["sweep", "notched-beam", "--beta", "0.1,0", "--out",
                                 f"{T}/m.nc"], "--beta", ""),
    ("sweep-notched-two-depths", ["sweep", "notched-beam", "--depth-mm", "30,60", "--out",
                                  f"{T}/m.nc"], "--depth-mm", ""),
    ("sweep-notched-refine-3d", ["sweep", "notched-beam", "--dim", "3", "--refine-level",
                                 "1", "--out", f"{T}/m.nc"], "--refine-level", ""),
    ("sweep-notched-nose-wide", ["sweep", "notched-beam", "--nose-radius-mm", "80", "--out",
                                 f"{T}/m.nc"], "--nose-radius-mm", "mm"),
    ("sweep-notched-kind", ["sweep", "notched-beam", "--kind", "4pb", "--out", f"{T}/m.nc"],
     "--kind", ""),
    ("sweep-notched-diameter", ["sweep", "notched-beam", "--diameter-mm", "40", "--out",
                                f"{T}/m.nc"], "--diameter-mm", ""),
    ("sweep-notched-depth-beside-assembly", ["sweep", "notched-beam", "--assembly",
                                             str(RECT), "--depth-mm", "30", "--out",
                                             f"{T}/m.nc"], "--depth-mm", ""),
    ("sweep-notched-out-exists", ["sweep", "notched-beam", "--out", f"{T}/exists.nc"],
     "--force", ""),
    ("sweep-bending-notch-depth", ["sweep", "bending", "--notch-depth-mm", "4", "--out",
                                   f"{T}/m.nc"], "--notch-depth-mm", ""),
    ("sweep-brazilian-strength-ratio", ["sweep", "brazilian", "--strength-ratio", "2",
                                        "--out", f"{T}/m.nc"], "--strength-ratio", ""),
    ("sweep-brazilian-depth", ["sweep", "brazilian", "--depth-mm", "40", "--out",
                               f"{T}/m.nc"], "--depth-mm", ""),
    ("sweep-brazilian-outer-supports", ["sweep", "brazilian", "--no-outer-supports",
                                        "--out", f"{T}/m.nc"], "--no-outer-supports", ""),
    # sweep weibull-tension (issue 18, Section 3.7.3): its numbers in their units, the
    # windows inside the parent, the other sweeps' flags
    ("weibull-widths-small", ["sweep", "weibull-tension", "--widths-mm", "40,5", "--out",
                              f"{T}/m.nc"], "--widths-mm", "mm"),
    ("weibull-widths-duplicate", ["sweep", "weibull-tension", "--widths-mm", "40,40",
                                  "--out", f"{T}/m.nc"], "--widths-mm", "mm"),
    ("weibull-width-beyond-parent", ["sweep", "weibull-tension", "--widths-mm", "40,199",
                                     "--out", f"{T}/m.nc"], "--widths-mm", "mm"),
    ("weibull-height-beyond-parent", ["sweep", "weibull-tension", "--widths-mm", "30",
                                      "--parent-width-mm", "60", "--parent-height-mm", "60",
                                      "--out", f"{T}/m.nc"], "--widths-mm", "mm"),
    ("weibull-samples-zero", ["sweep", "weibull-tension", "--samples", "0", "--out",
                              f"{T}/m.nc"], "--samples", "samples"),
    ("weibull-samples-fraction", ["sweep", "weibull-tension", "--samples", "2.5", "--out",
                                  f"{T}/m.nc"], "--samples", "samples"),
    ("weibull-scale-zero", ["sweep", "weibull-tension", "--weibull-scale-mpa", "0", "--out",
                            f"{T}/m.nc"], "--weibull-scale-mpa", "MPa"),
    ("weibull-shape-zero", ["sweep", "weibull-tension", "--weibull-shape", "0", "--out",
                            f"{T}/m.nc"], "--weibull-shape", ""),
    ("weibull-parent-small", ["sweep", "weibull-tension", "--parent-width-mm", "5", "--out",
                              f"{T}/m.nc"], "--parent-width-mm", "mm"),
    ("weibull-parent-seed-negative", ["sweep", "weibull-tension", "--parent-seed", "-1",
                                      "--out", f"{T}/m.nc"], "--parent-seed", ""),
    ("weibull-grip-speed-zero", ["sweep", "weibull-tension", "--grip-speed-m-per-s", "0",
                                 "--out", f"{T}/m.nc"], "--grip-speed-m-per-s", "m/s"),
    ("weibull-parent-huge", ["sweep", "weibull-tension", "--parent-width-mm", "9000",
                             "--parent-height-mm", "9000", "--out", f"{T}/m.nc"],
     "--parent-width-mm", ""),
    ("weibull-beta", ["sweep", "weibull-tension", "--beta", "0.1", "--out", f"{T}/m.nc"],
     "--beta", ""),
    ("weibull-seeds", ["sweep", "weibull-tension", "--seeds", "3", "--out", f"{T}/m.nc"],
     "--seeds", ""),
    ("weibull-diameter", ["sweep", "weibull-tension", "--diameter-mm", "40", "--out",
                          f"{T}/m.nc"], "--diameter-mm", ""),
    ("weibull-depth", ["sweep", "weibull-tension", "--depth-mm", "40", "--out", f"{T}/m.nc"],
     "--depth-mm", ""),
    ("weibull-max-steps-off-record", ["sweep", "weibull-tension", "--max-steps", "150",
                                      "--out", f"{T}/m.nc"], "--max-steps", "steps"),
    ("weibull-out-exists", ["sweep", "weibull-tension", "--out", f"{T}/exists.nc"],
     "--force", ""),
    ("sweep-brazilian-samples", ["sweep", "brazilian", "--samples", "3", "--out",
                                 f"{T}/m.nc"], "--samples", ""),
    ("sweep-bending-weibull-shape", ["sweep", "bending", "--weibull-shape", "2", "--out",
                                     f"{T}/m.nc"], "--weibull-shape", ""),
    # sweep scratch (issue 21): its numbers in their units, the cuts inside the prism, the
    # other tests' flags, and its own flags beside the other sweeps
    ("sweep-scratch-depth-zero", ["sweep", "scratch", "--depth-mm", "2,0", "--out",
                                  f"{T}/m.nc"], "--depth-mm", "mm"),
    ("sweep-scratch-depth-past-height", ["sweep", "scratch", "--assembly", str(PRISM),
                                         "--depth-mm", "12", "--width-mm", "6",
                                         "--window-mm", "1,2", "--out", f"{T}/m.nc"],
     "--depth-mm", "mm"),
    ("sweep-scratch-width-past-prism", ["sweep", "scratch", "--assembly", str(PRISM),
                                        "--depth-mm", "2", "--width-mm", "6,13",
                                        "--window-mm", "1,2", "--out", f"{T}/m.nc"],
     "--width-mm", "mm"),
    ("sweep-scratch-material-unknown", ["sweep", "scratch", "--material", "S1,S2", "--out",
                                        f"{T}/m.nc"], "--material", ""),
    ("scratch-cutter-stiffness-zero", ["scratch", "--cutter-stiffness-factor", "0", "--out",
                                       f"{T}/m.nc"], "--cutter-stiffness-factor", ""),
    ("sweep-scratch-layer-thickness-negative", ["sweep", "scratch", "--material",
                                                "S1,S1+soft:-2", "--out", f"{T}/m.nc"],
     "--material", "mm"),
    ("sweep-scratch-layer-unknown", ["sweep", "scratch", "--material", "S1+clay:8", "--out",
                                     f"{T}/m.nc"], "--material", ""),
    ("sweep-scratch-layer-past-prism", ["sweep", "scratch", "--assembly", str(PRISM),
                                        "--depth-mm", "2", "--width-mm", "6", "--material",
                                        "S1+hard:30", "--window-mm", "1,2", "--out",
                                        f"{T}/m.nc"], "--material", "mm"),
    ("sweep-scratch-window-reversed", ["sweep", "scratch", "--window-mm", "5,3", "--out",
                                       f"{T}/m.nc"], "--window-mm", "mm"),
    ("sweep-scratch-window-past-cut", ["sweep", "scratch", "--assembly", str(PRISM),
                                       "--depth-mm", "2", "--width-mm", "6", "--window-mm",
                                       "1,30", "--out", f"{T}/m.nc"], "--window-mm", "mm"),
    ("sweep-scratch-distance-past-prism", ["sweep", "scratch", "--assembly", str(PRISM),
                                           "--depth-mm", "2", "--width-mm", "6",
                                           "--distance-mm", "30", "--out", f"{T}/m.nc"],
     "--distance-mm", "mm"),
    ("sweep-scratch-speed-zero", ["sweep", "scratch", "--speed-m-per-s", "0", "--out",
                                  f"{T}/m.nc"], "--speed-m-per-s", "m/s"),
    ("sweep-scratch-max-steps-off-record", ["sweep", "scratch", "--max-steps", "75",
                                            "--out", f"{T}/m.nc"], "--max-steps", "steps"),
    ("sweep-scratch-assembly-2d", ["sweep", "scratch", "--assembly", str(RECT), "--out",
                                   f"{T}/m.nc"], "--assembly", ""),
    ("sweep-scratch-length-beside-assembly", ["sweep", "scratch", "--assembly", str(PRISM),
                                              "--length-mm", "30", "--out", f"{T}/m.nc"],
     "--length-mm", ""),
    ("sweep-scratch-beta", ["sweep", "scratch", "--beta", "0.1", "--out", f"{T}/m.nc"],
     "--beta", ""),
    ("sweep-scratch-kind", ["sweep", "scratch", "--kind", "4pb", "--out", f"{T}/m.nc"],
     "--kind", ""),
    ("sweep-scratch-diameter", ["sweep", "scratch", "--diameter-mm", "40", "--out",
                                f"{T}/m.nc"], "--diameter-mm", ""),
    ("sweep-scratch-out-exists", ["sweep", "scratch", "--out", f"{T}/exists.nc"], "--force",
     ""),
    ("sweep-bending-cutter", ["sweep", "bending", "--cutter", "box", "--out", f"{T}/m.nc"],
     "--cutter", ""),
    ("sweep-brazilian-material", ["sweep", "brazilian", "--material", "S1", "--out",
                                  f"{T}/m.nc"], "--material", ""),
    ("unknown-flag", ["uniaxial", "--no-such-flag"], "--no-such-flag", ""),
    ("no-command", [], "COMMAND", ""),
]


assert len(CASES) >= 30 and len({c[0] for c in CASES}) == len(CASES)  # many kinds, named once
assert len({c[1][0] for c in CASES if c[1]}) == 15  # across every command


@pytest.fixture(scope="module", autouse=True)
def _warm():
    """Imports out of the timed calls."""
    assert parser() is not None
    import jaxdem.labtests.brazilian  # noqa: F401
    import jaxdem.specimens.assembly  # noqa: F401


@pytest.mark.parametrize("argv,flag,unit", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_refused_in_one_line_before_any_compute(argv, flag, unit, files,
                                                             no_compute, capsys, monkeypatch):
    monkeypatch.chdir(files)
    argv = [a.replace(T, str(files)) for a in argv]
    before = _tree(files)
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as e:
        main(argv)
    wall = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert e.value.code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("jaxdem"), err
    assert flag in lines[0], err
    if unit:
        assert f" {unit}" in lines[0], err
    assert wall < 2.0, f"{wall:.1f} s: something ran"
    assert _tree(files) == before  # nothing written, nothing removed


@pytest.mark.skipif(not sys.platform.startswith("linux") or not os.path.isdir("/sys"),
                    reason="needs a folder nobody may write in")
def test_out_in_a_folder_that_cannot_be_written_is_refused(tmp_path, no_compute, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    folder = "/sys" if os.geteuid() == 0 else str(ro)  # root writes anywhere but /sys
    with pytest.raises(SystemExit) as e:
        main(["plot", str(MAP), "--out", f"{folder}/fig.png"])
    err = capsys.readouterr().err
    assert e.value.code == 2 and len(err.strip().splitlines()) == 1
    assert "--out" in err and "not writable" in err
    ro.chmod(0o700)


def test_an_existing_out_is_kept_without_force_and_replaced_with_it(tmp_path, capsys):
    out = tmp_path / "merged.nc"
    out.write_bytes(b"an earlier map")
    with pytest.raises(SystemExit) as e:
        main(["merge", str(MAP), "--out", str(out)])
    assert e.value.code == 2 and "--force" in capsys.readouterr().err
    assert out.read_bytes() == b"an earlier map"
    assert main(["merge", str(MAP), "--out", str(out), "--force"]) == 0
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.sizes["beta"] == 3 and ds.sizes["diameter"] == 2
    fig = tmp_path / "map.png"
    fig.write_bytes(b"an earlier figure")
    assert main(["plot", str(out), "--out", str(fig), "--force"]) == 0
    assert fig.stat().st_size > 10_000


def test_plot_of_an_assembly_is_drawn_not_refused(tmp_path):
    """An assembly was refused by plot before issue 17; it is now drawn (particles, bonds)."""
    fig = tmp_path / "r.png"
    assert main(["plot", str(RECT), "--out", str(fig)]) == 0
    assert fig.stat().st_size > 10_000


def test_plot_of_a_file_without_a_suffix_writes_file_png(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(MAP, tmp_path / "mapfile")
    (tmp_path / "run.v1").mkdir()
    shutil.copy(MAP, tmp_path / "run.v1" / "mapfile")
    assert main(["plot", "./mapfile"]) == 0  # not ./.png
    assert main(["plot", "run.v1/mapfile"]) == 0  # not run.png
    assert (tmp_path / "mapfile.png").stat().st_size > 10_000
    assert (tmp_path / "run.v1" / "mapfile.png").stat().st_size > 10_000
    assert not (tmp_path / ".png").exists() and not (tmp_path / "run.png").exists()


def test_version_prints_version_and_commit(capsys):
    from jaxdem import __version__
    from jaxdem.common.provenance import commit

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out == f"jaxdem {__version__} ({commit()})\n"


def test_help_works_without_sched_getaffinity(monkeypatch, capsys):
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    for argv in (["--help"], ["sweep", "--help"], ["bench", "--help"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 0
    out = capsys.readouterr().out
    assert f"one per usable core, here {os.cpu_count()}" in out


def test_every_flag_has_help_and_shows_its_default():
    import argparse

    top = parser()
    subs = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    assert set(subs.choices) == {"demo", "uniaxial", "triaxial", "genesis", "beta-sweep",
                                 "envelope", "brazilian", "sweep", "merge", "plot", "export-vtk",
                                 "bench", "calibrate", "bending", "scratch", "notched-beam"}
    for name, q in subs.choices.items():
        for a in q._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            assert a.help and len(a.help) > 10, (name, a.dest)
            assert "(default: " in a.help or "(required)" in a.help, (name, a.dest, a.help)
    help_text = subs.choices["brazilian"].format_help()
    assert "(default: 80 mm; allowed (13.28, 10000] mm)" in " ".join(help_text.split())


def test_the_ranges_follow_the_library():
    """The CLI's floors are the library's: 8 r_max for a disk, 4 r_max for a slice."""
    import inspect

    from jaxdem.cli.options import RMAX_MM, SIDE, THICKNESS
    from jaxdem.specimens.disks import disk_specimen

    rmax = inspect.signature(disk_specimen).parameters["rmax"].default
    assert RMAX_MM == pytest.approx(rmax * 1e3)
    assert SIDE.lo == pytest.approx(8 * RMAX_MM) and SIDE.low_open
    assert SIDE.hi == 10_000 and THICKNESS.lo == pytest.approx(4 * RMAX_MM)


class Captured(Exception):  # noqa: N818 (a sentinel, not an error)
    """Stops a command at its compute, with what it was given."""


def test_seeds_take_a_count_or_a_list(tmp_path, monkeypatch):
    import jaxdem.studies.beta_sweep
    import jaxdem.studies.maps

    def fake_sweep(members, *a, **k):
        raise Captured(members)

    monkeypatch.setattr(jaxdem.studies.maps, "sweep", fake_sweep)
    out = str(tmp_path / "m.nc")
    base = ["sweep", "brazilian", "--beta", "0.1,inf", "--diameter-mm", "40",
            "--cpu-devices", "1", "--out", out]
    for seeds, want in (("3,4", [3, 4]), ("2", [0, 1]), ("5,", [5])):
        with pytest.raises(Captured) as e:
            main([*base, "--seeds", seeds])
        members = e.value.args[0]
        assert sorted({m.seed for m in members}) == want
        assert len(members) == 2 * len(want)  # two betas
        assert {m.diameter for m in members} == {0.04}

    def fake_beta_sweep(a, betas, seeds=(0,), **k):
        raise Captured(betas, seeds)

    monkeypatch.setattr(jaxdem.studies.beta_sweep, "beta_sweep", fake_beta_sweep)
    with pytest.raises(Captured) as e:
        main(["beta-sweep", "--assembly", str(RECT), "--beta", "0.1,1", "--seeds", "3,4"])
    assert e.value.args == ([0.1, 1.0], [3, 4])


def test_the_3d_notched_sweep_makes_the_thesis_beam_and_the_brazilian_sweep_its_slices(
        tmp_path, monkeypatch):
    """sweep notched-beam --dim 3 makes Section A.3's 104 x 30 x 25 mm beam, as jaxdem
    notched-beam does (it once took the Brazilian sweep's 10 mm slice thickness), or the
    --thickness-mm given; sweep brazilian --dim 3 still makes 10 mm slices."""
    import jaxdem.studies.maps
    import jaxdem.studies.notched_beam_sweep

    def fake(members, out, beams, *a, **k):
        raise Captured(beams.length, beams.depth, beams.thickness)

    monkeypatch.setattr(jaxdem.studies.notched_beam_sweep, "sweep", fake)
    base = ["sweep", "notched-beam", "--dim", "3", "--out", str(tmp_path / "m.nc")]
    for extra, want in (([], 0.025), (["--thickness-mm", "20"], 0.02)):
        with pytest.raises(Captured) as e:
            main([*base, *extra])
        assert e.value.args == pytest.approx((0.104, 0.03, want))

    def fake_map(members, *a, **k):
        raise Captured(k.get("thickness"), a)

    monkeypatch.setattr(jaxdem.studies.maps, "sweep", fake_map)
    with pytest.raises(Captured):
        main(["sweep", "brazilian", "--dim", "3", "--diameter-mm", "40", "--out",
              str(tmp_path / "b.nc")])


def test_dim_beside_assembly_must_be_the_files(monkeypatch, capsys):
    """--dim beside --assembly is taken when it says the file's dimension (README, the
    Brazilian test's CLI test) and refused when it does not."""
    import jaxdem.labtests.runner

    def fake(test, setups, *a, **k):
        raise Captured(setups[0].specimen.dim)

    monkeypatch.setattr(jaxdem.labtests.runner, "run_staged", fake)
    with pytest.raises(Captured) as e:
        main(["uniaxial", "--dim", "2", "--assembly", str(RECT), "--max-steps", "100"])
    assert e.value.args == (2,)
    with pytest.raises(SystemExit) as e:
        main(["uniaxial", "--dim", "3", "--assembly", str(RECT)])
    assert e.value.code == 2
    assert "--dim 3 does not apply beside --assembly" in capsys.readouterr().err


def test_a_library_error_during_the_run_is_one_line(monkeypatch, capsys):
    import jaxdem.labtests.runner

    def fake(*a, **k):
        raise ValueError("something the checks could not foresee")

    monkeypatch.setattr(jaxdem.labtests.runner, "run_staged", fake)
    monkeypatch.delenv("JAXDEM_TRACEBACK", raising=False)
    with pytest.raises(SystemExit) as e:
        main(["uniaxial", "--assembly", str(RECT), "--max-steps", "100"])
    err = capsys.readouterr().err
    assert e.value.code == 1 and len(err.strip().splitlines()) == 1
    assert "something the checks could not foresee" in err


def test_an_interrupted_run_says_so_in_one_line(tmp_path, monkeypatch, capsys):
    """Ctrl-C or SIGTERM: one line (a sweep's says how to resume) and 128 + the signal."""
    import jaxdem.studies.maps

    class Stopped(KeyboardInterrupt):
        exit_status = 143

    def fake_sweep(*a, **k):
        raise Stopped("terminated (SIGTERM): 3 of 6 members kept; run the same command again")

    monkeypatch.setattr(jaxdem.studies.maps, "sweep", fake_sweep)
    try:
        main(["sweep", "brazilian", "--cpu-devices", "1", "--out", str(tmp_path / "m.nc")])
    except KeyboardInterrupt:  # not to pytest, which would stop the session
        pytest.fail("the interrupt came out as a traceback")
    except SystemExit as e:
        code = e.code
    else:
        pytest.fail("no exit")
    err = capsys.readouterr().err
    assert code == 143 and len(err.strip().splitlines()) == 1
    assert err.startswith("jaxdem sweep: terminated (SIGTERM)")


def test_an_unstable_run_keeps_what_it_recorded(tmp_path, monkeypatch, capsys):
    """The records of a run that went unstable are written to --out, and the line says so."""
    import importlib

    from jaxdem.engine.loop import SimulationUnstable

    # by its module name: the package attribute jaxdem.labtests.uniaxial is the function
    module = importlib.import_module("jaxdem.labtests.uniaxial")

    def fake(*a, **k):
        e = SimulationUnstable(300, {"step": np.array([100, 200])}, "a particle left the box")
        e.result = xr.Dataset({"axial_stress": ("record", np.ones(2))},
                              attrs={"unstable": 1, "stopped_by": "unstable at step 300"})
        raise e

    monkeypatch.setattr(module, "uniaxial", fake)
    out = tmp_path / "u.nc"
    with pytest.raises(SystemExit) as e:
        main(["uniaxial", "--assembly", str(RECT), "--out", str(out)])
    err = capsys.readouterr().err
    assert e.value.code == 1 and len(err.strip().splitlines()) == 1
    assert "unstable at step 300" in err and str(out) in err
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.attrs["unstable"] == 1 and ds.sizes["record"] == 2
