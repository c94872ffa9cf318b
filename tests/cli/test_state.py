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
