"""--save-state and --from-state: a run saved and continued from the command line gives the
records of the uninterrupted run; a file that is not a checkpoint is refused in one line."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from jaxdem.cli.main import main
from jaxdem.specimens.shipped import shipped_path

SPEC = str(shipped_path("rect2d_25x50mm_seed0.nc"))
BASE = ["uniaxial", "--assembly", SPEC, "--mode", "compression", "--beta", "0.1",
        "--stop-fraction", "0"]


def test_save_and_continue_from_the_command_line(tmp_path):
    state = tmp_path / "run.state.nc"
    assert main(BASE + ["--max-steps", "10000", "--out", str(tmp_path / "whole.nc")]) == 0
    assert main(BASE + ["--max-steps", "5000", "--save-state", str(state),
                        "--out", str(tmp_path / "first.nc")]) == 0
    assert main(BASE + ["--max-steps", "5000", "--from-state", str(state),
                        "--out", str(tmp_path / "rest.nc")]) == 0
    with xr.open_dataset(tmp_path / "whole.nc") as whole, \
            xr.open_dataset(tmp_path / "rest.nc") as rest:
        np.testing.assert_array_equal(rest.axial_stress.values, whole.axial_stress.values[50:])
        assert rest.attrs["from_state"] == "run.state.nc"
        assert "--from-state" in rest.attrs["history"]


def test_a_file_that_is_not_a_checkpoint_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(BASE + ["--from-state", SPEC, "--out", str(tmp_path / "x.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--from-state" in err[0] and "not a checkpoint" in err[0]
    assert not list(tmp_path.iterdir())


def test_checkpoint_flags_need_save_state(tmp_path, capsys):
    for extra in (["--save-state-every", "1000"], ["--save-state-at-peak"]):
        with pytest.raises(SystemExit) as e:
            main(BASE + extra + ["--out", str(tmp_path / "x.nc")])
        assert e.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and extra[0] in err[0] and "needs --save-state" in err[0]
    with pytest.raises(SystemExit):
        main(BASE + ["--save-state", str(tmp_path / "s.nc"), "--save-state-every", "150",
                     "--out", str(tmp_path / "x.nc")])
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--save-state-every 150 is not a multiple of --record-every" in err[0]
    assert not list(tmp_path.iterdir())


def test_a_run_over_its_time_limit_stops_with_the_estimate_and_keeps_its_records(tmp_path,
                                                                                   capsys):
    """--max-minutes far below what the first chunk measures: the loading stops after that
    chunk, the estimate line is printed, the one-line abort names the estimate and the
    limit, the exit status is 1, and --out holds the records so far, marked incomplete and
    stopped by the time limit; the final state is saved and continues the run."""
    out = tmp_path / "cut.nc"
    state = tmp_path / "cut.state.nc"
    assert main(BASE + ["--max-steps", "400000", "--max-minutes", "1e-6", "--save-state",
                        str(state), "--out", str(out)]) == 1
    cap = capsys.readouterr()
    said = [ln for ln in cap.out.splitlines() if "expected about" in ln]
    assert len(said) == 1 and "for 400000 steps (measured " in said[0]
    err = cap.err.strip().splitlines()
    assert "--max-minutes 1e-06" in err[-1] and "expected about" in err[-1]
    assert "incomplete = 1" in err[-1] and str(out) in err[-1]
    with xr.open_dataset(out) as ds:
        assert ds.attrs["incomplete"] == 1 and ds.attrs["unstable"] == 0
        assert ds.attrs["stopped_by"].startswith("time limit: expected about ")
        assert ds.sizes["record"] == 50 and int(ds.step[-1]) == 5000
    with xr.open_dataset(state) as f:
        assert int(f.attrs["step"]) == 5000


RECORDED = ("step", "axial_stress", "axial_strain", "lateral_strain", "n_broken",
            "kinetic_energy")


def _same_records(rest, whole, first: int) -> None:
    """``rest``'s records are ``whole``'s from record ``first`` on, bit for bit (the
    checkpoint's promise: jaxdem.engine.checkpoint)."""
    assert rest.sizes["record"] == whole.sizes["record"] - first
    for name in RECORDED:
        np.testing.assert_array_equal(rest[name].values, whole[name].values[first:],
                                      err_msg=name)


def test_checkpoints_every_n_steps_and_at_the_peak_from_the_command_line(tmp_path, capsys):
    """--save-state-every 2500 over 10,000 steps of the 25 × 50 mm compression writes
    <stem>.step2500.nc, .step5000.nc, .step7500.nc and .step10000.nc beside --save-state
    <stem>.nc (the loading's 5,000-step chunks are cut at each multiple of 2,500; k is the
    step counter), --save-state-at-peak <stem>.peak.nc, and nothing else; each is a
    checkpoint of its step (the file's own attributes), the peak file holding the arrays
    of the step file of its step. Continued with --from-state from the 2,500-step file, the
    run gives the records of the uninterrupted run after that step, bit for bit (the
    watched run's records are the plain run's: tests/labtests/test_watch.py). The same
    command again (another --out), without --force, is refused in one line before any
    compute."""
    state = tmp_path / "run.state.nc"
    whole_nc = tmp_path / "whole.nc"
    argv = BASE + ["--max-steps", "10000", "--save-state", str(state), "--save-state-every",
                   "2500", "--save-state-at-peak", "--out", str(whole_nc)]
    assert main(argv) == 0
    steps = (2500, 5000, 7500, 10000)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["whole.nc", "run.state.nc", "run.state.peak.nc"]
        + [f"run.state.step{k}.nc" for k in steps])
    for k in steps:
        with xr.open_dataset(tmp_path / f"run.state.step{k}.nc") as f:
            assert int(f.attrs["jaxdem_checkpoint"]) == 1 and int(f.attrs["step"]) == k
            assert int(f.attrs["bad_step"]) == -1
            assert f.attrs["test_name"] == "unconfined compression"
            assert f.attrs["stage"] == "load" and f.attrs["saved_at"] == "every 2500 steps"
            assert "geometry_json" in f.attrs and int(f.attrs["n_particles"]) == 212
    with xr.open_dataset(state) as f:
        assert int(f.attrs["step"]) == 10000 and "saved_at" not in f.attrs
    with xr.open_dataset(whole_nc) as ds:
        whole = ds.load()
    peak_step = int(whole.step[int(whole.attrs["peak_index"])])
    with xr.open_dataset(tmp_path / "run.state.peak.nc") as f:
        at = int(f.attrs["step"])
        assert int(f.attrs["jaxdem_checkpoint"]) == 1 and int(f.attrs["bad_step"]) == -1
        assert int(f.attrs["peak_step"]) == peak_step
        assert f.attrs["saved_at"] == "the end of the chunk holding the peak record"
    # the end of the chunk that holds the peak record (chunks end at multiples of 2,500)
    assert peak_step <= at < peak_step + 2500 and at % 2500 == 0
    # the peak file holds the state of its step: the step file's arrays, bit for bit
    with xr.open_dataset(tmp_path / "run.state.peak.nc") as peak, \
            xr.open_dataset(tmp_path / f"run.state.step{at}.nc") as same:
        assert set(peak.data_vars) == set(same.data_vars)
        for name in peak.data_vars:
            np.testing.assert_array_equal(peak[name].values, same[name].values, err_msg=name)
    capsys.readouterr()
    rest_nc = tmp_path / "rest.nc"
    assert main(BASE + ["--max-steps", "7500", "--from-state",
                        str(tmp_path / "run.state.step2500.nc"), "--out", str(rest_nc)]) == 0
    with xr.open_dataset(rest_nc) as rest:
        assert rest.attrs["from_state"] == "run.state.step2500.nc"
        _same_records(rest, whole, 25)
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(argv[:-1] + [str(tmp_path / "again.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--save-state-every" in err[0] and "exists" in err[0]
    assert not (tmp_path / "again.nc").exists()
