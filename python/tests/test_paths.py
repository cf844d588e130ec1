"""Paths inside files resolve from the file (issue #25), from Python as on the command line:
a scenario file's gait and params, a sweep spec file's base. Run from a temporary folder."""

import pathlib
import re

import pytest

import walker

ROOT = pathlib.Path(__file__).resolve().parents[2]
TIMING = "controller_tick_us"


def report(run):
    r = dict(run.report)
    r.pop(TIMING)
    r.pop("scenario")
    return r


def test_a_scenario_file_names_its_gait_from_its_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shipped = ROOT / "assets" / "scenarios" / "book-7.4.2.toml"
    s = walker.Scenario(shipped, steps=2)
    assert pathlib.Path(s.gait).resolve() == (ROOT / "assets" / "gaits" / "hzd-0.5.json").resolve()
    run = walker.simulate(str(shipped), steps=2)
    assert report(run) == report(walker.simulate(s))
    # Written elsewhere, with its paths for where it is written: the same run from there.
    (tmp_path / "runs").mkdir()
    path = tmp_path / "runs" / "s.toml"
    path.write_text(s.to_toml(path))
    assert report(walker.simulate(str(path))) == report(run)
    anywhere = tmp_path / "anywhere.toml"
    anywhere.write_text(s.to_toml())
    assert pathlib.Path(walker.Scenario(anywhere).gait).is_absolute()
    # A value no run can use names the file.
    bad = tmp_path / "bad.toml"
    bad.write_text("steps = 0\n")
    with pytest.raises(ValueError, match=re.escape(f"{bad}: steps (--steps)")):
        walker.Scenario(bad)


def test_a_sweep_spec_file_names_its_base_from_its_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "specs").mkdir()
    (tmp_path / "scenarios").mkdir()
    base = tmp_path / "scenarios" / "slow.toml"
    gait = (ROOT / "assets" / "gaits" / "hzd-0.5.json").resolve()
    base.write_text(f'gait = "{gait}"\nsteps = 2\n')
    spec = tmp_path / "specs" / "spec.toml"
    spec.write_text('base = "../scenarios/slow.toml"\n[[axis]]\nfield = "seed"\nvalues = [1, 2]\n')
    table = walker.sweep(spec, tmp_path / "out")
    assert len(table) == 2 and (table["outcome"] == "walked").all()
    kept = (tmp_path / "out" / "_spec.toml").read_text()
    assert kept.startswith(f'paths_from = "{tmp_path / "specs"}"')
    # The same spec as text resolves from the current directory.
    with pytest.raises(ValueError, match="base"):
        walker.sweep(spec.read_text(), tmp_path / "out2")
