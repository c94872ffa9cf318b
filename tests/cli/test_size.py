"""A specimen too large for this machine is refused with its estimate before any compute; a
large one gets a warning line (issue 17 §1, size and cost)."""

from __future__ import annotations

import pytest

from jaxdem.cli import checks
from jaxdem.cli.main import main


@pytest.fixture
def machine_24gb(monkeypatch):
    monkeypatch.setattr(checks, "memory_bytes", lambda: 24 * 2**30)

    def no_compute(*a, **k):
        raise AssertionError("computed")

    monkeypatch.setattr("jaxdem.specimens.genesis.make_assembly", no_compute)
    monkeypatch.setattr("jaxdem.specimens.disks.disk_specimen", no_compute)
    monkeypatch.setattr("jaxdem.studies.maps.sweep", no_compute)


@pytest.mark.parametrize("argv, flag", [
    (["brazilian", "--diameter-mm", "10000"], "--diameter-mm"),
    (["genesis", "--width-mm", "5000", "--height-mm", "5000"], "--width-mm"),
    (["uniaxial", "--dim", "3", "--diameter-mm", "2000", "--height-mm", "4000"],
     "--diameter-mm"),
    (["sweep", "brazilian", "--diameter-mm", "40,9000", "--beta", "0.1"], "--diameter-mm"),
])
def test_a_specimen_too_large_for_the_machine_is_refused_with_its_estimate(
        argv, flag, machine_24gb, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv + ["--out", str(tmp_path / "x.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag in err[0] and "particles" in err[0] and "GB" in err[0]
    assert not list(tmp_path.iterdir())


def test_a_large_specimen_is_warned_about(machine_24gb, tmp_path, capsys):
    """About 400,000 particles (1.8 GB) fits but takes hours: one warning line, then the run
    (here stopped at its first compute)."""
    with pytest.raises(AssertionError, match="computed"):
        main(["genesis", "--width-mm", "1400", "--height-mm", "1400",
              "--out", str(tmp_path / "g.nc")])
    err = capsys.readouterr().err
    assert "warning" in err and "a large specimen" in err and "hours" in err
