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
