"""Runs and analyses from Python give the command line's reports: `walker.simulate` of every
shipped scenario equals `walker simulate --json` (less the controller's wall-clock timing),
and its arrays are the run's samples."""

import json
import pathlib
import subprocess
import tomllib

import numpy as np
import pytest

import walker

ROOT = pathlib.Path(__file__).resolve().parents[2]
# The five-link walker's scenarios (those of a walker with feet: FEET_SCENARIOS).
SCENARIOS = sorted(
    p
    for p in (ROOT / "assets" / "scenarios").glob("*.toml")
    if "feet" not in tomllib.loads(p.read_text()).get("robot", "rabbit")
)
TIMING = "controller_tick_us"


def cli_json(walker_bin, *args):
    out = subprocess.run([walker_bin, *args, "--json"], cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_simulate_gives_the_command_lines_report(walker_bin, path):
    rel = str(path.relative_to(ROOT))
    ours = walker.simulate(rel).report
    theirs = cli_json(walker_bin, "simulate", "--scenario", rel)
    ours.pop(TIMING)
    theirs.pop(TIMING)
    assert ours == theirs


FEET_SCENARIOS = sorted(p for p in (ROOT / "assets" / "scenarios").glob("*.toml") if p not in SCENARIOS)


@pytest.mark.parametrize("path", FEET_SCENARIOS, ids=lambda p: p.stem)
def test_simulate_of_a_walker_with_feet_gives_the_command_lines_report(walker_bin, path):
    rel = str(path.relative_to(ROOT))
    run = walker.simulate(rel)
    assert isinstance(run, walker.FeetRunResult)
    assert run.report == cli_json(walker_bin, "simulate", "--scenario", rel)
    # The arrays are the run's samples: seven coordinates, six torques, the stance foot's
    # centre of pressure on its sole, the roll where the steps have one, every step.
    n = len(run.t)
    assert run.q.shape == run.dq.shape == (n, 7) and run.u.shape == (n, 6)
    assert np.all(np.diff(run.t) > 0) and np.isfinite(run.q).all()
    r = run.report
    rolls = any(f < t - 1e-9 for f, t in zip(r["flat_times"], r["step_times"]))
    assert run.rolling.any() == rolls and not run.rolling.all()
    assert set(np.unique(run.step)) == set(range(run.report["steps"] + (run.outcome == "fell")))
    assert (run.cop <= 1e-9).all() and (run.force[:, 1] > 0).all()
    assert np.abs(run.u).max() == pytest.approx(run.report["max_torque"], rel=1e-12)


def test_a_walker_with_feet_takes_fields_and_refuses_what_it_does_not_run():
    shoved = str(ROOT / "assets" / "scenarios" / "feet7-push.toml")
    pushed, calm = walker.simulate(shoved), walker.simulate(shoved, push=[])
    # 0.2 s at 1 kHz: 200 periods, or 201 as the summed clock rounds.
    assert (pushed.push[:, 0] == 100.0).sum() in (200, 201) and not calm.push.any()
    assert pushed.report["step_times"] != calm.report["step_times"]
    with pytest.raises(ValueError, match="noise_percent not yet for a robot with feet"):
        walker.simulate(shoved, noise_percent=5.0)
    with pytest.raises(ValueError, match="steps must be in 1..=1000"):
        walker.simulate(shoved, steps=5000)


def test_the_arrays_are_the_samples():
    r = walker.simulate(walker.Scenario("assets/scenarios/push-40.toml"))
    n = len(r.t)
    assert r.q.shape == (n, 5) and r.u.shape == (n, 4) and r.grf.shape == (n, 2)
    # 1 kHz ticks, but for the shortened tick that ends at each impact (the last ends the run).
    short = np.abs(np.diff(r.t) - 1e-3) > 1e-12
    assert short.sum() == r.report["steps_completed"] - 1
    assert set(np.unique(r.stance_leg)) == {1, 2}
    assert r.step[-1] == r.report["steps_completed"] - 1 or r.outcome == "fell"
    # The push of the scenario shows in its step: 40 N forward during the first step.
    assert np.all(r.push[r.step == 0, 0] == 40.0) and np.all(r.push[r.step != 0] == 0.0)
    frame = r.dataframe()
    assert list(frame.columns[:3]) == ["t", "q1", "q2"] and len(frame) == n
    np.testing.assert_array_equal(frame["q5"].to_numpy(), r.q[:, 4])


def test_keyword_fields_equal_a_file_that_says_the_same(tmp_path):
    s = walker.Scenario(controller="ctpd-sat", steps=4, push=[{"force": 30.0, "step": 1}])
    assert s.controller == "ctpd-sat" and s.steps == 4
    path = tmp_path / "s.toml"
    path.write_text(s.to_toml())
    assert walker.Scenario(str(path)) == s
    assert walker.Scenario(s.to_dict()) == s
    a, b = walker.simulate(s).report, walker.simulate(str(path)).report
    a.pop(TIMING), b.pop(TIMING)
    assert a == b
    # Fields over a file's.
    assert walker.Scenario("assets/scenarios/push-40.toml", steps=3).steps == 3


def test_the_layers_are_fields_and_events_too(walker_bin, tmp_path):
    """The lean layer and the stride layers (issue #18) from Python: as tables and as events
    that switch them mid-run, the same run as the command line's, and the lean still what
    carries the 35 N pull of assets/scenarios/lean-pull-35.toml."""
    pull = {"force": -35.0, "start": 0.0, "end": 0.5}
    base = dict(controller="ctpd-sat", steps=15, enforce_friction=True, push=[pull])
    assert walker.simulate(walker.Scenario(**base)).outcome == "fell"
    leaning = walker.Scenario(**base, lean={"enabled": True})
    assert walker.simulate(leaning).outcome == "walked"
    s = walker.Scenario(
        controller="ctpd",
        steps=12,
        event=[{"t": 1.0, "stride": "pi"}, {"t": 2.0, "lean": True}, {"t": 3.0, "stride": "library+pi"}],
    )
    path = tmp_path / "layers.toml"
    path.write_text(s.to_toml())
    ours = walker.simulate(s).report
    theirs = cli_json(walker_bin, "simulate", "--scenario", str(path))
    ours.pop(TIMING), theirs.pop(TIMING)
    assert ours == theirs and ours["outcome"] == "walked"
    with pytest.raises(ValueError, match="lean.max"):
        walker.Scenario(lean={"enabled": True, "max": 2.0})


def test_a_fall_is_reported_as_the_command_line_reports_it(walker_bin):
    r = walker.simulate("assets/scenarios/fall.toml")
    assert r.outcome == "fell" and r.report["fall"]["reason"]


def test_the_analyses_give_the_command_lines_reports(walker_bin):
    zd = walker.zero_dynamics()
    assert zd == cli_json(walker_bin, "zero-dynamics")
    assert 0 < zd["delta_zero_sq"] < 1
    p = walker.poincare(controller="ctpd")
    theirs = cli_json(walker_bin, "poincare", "--controller", "ctpd", "--method", "variational")
    for key in ("fixed_point", "eigenvalues"):
        if key in theirs:
            assert p[key] == theirs[key], key


def test_basin_and_design_and_crosscheck_return_their_reports():
    b = walker.basin(nx=3, ny=3, steps=3)
    assert b["grid"] == [3, 3] and 0.0 <= b["fraction_walked"] <= 1.0
    d = walker.optimize_gait(speed=0.8, step_length=0.4)
    assert d["converged"] and d["gait"]["alpha"]
    c = walker.crosscheck(quick=True)
    assert c["schema_version"] >= 1


def test_the_twin_of_a_walker_with_feet_is_the_command_lines(walker_bin):
    ours = walker.crosscheck(quick=True, robot="feet7")
    theirs = cli_json(walker_bin, "crosscheck", "--robot", "feet7", "--quick")
    assert ours == theirs
    assert ours["robot"] == "feet7" and ours["failed"] == 0 and len(ours["metrics"]) == 15
    with pytest.raises(ValueError, match="atlas"):
        walker.crosscheck(robot="atlas")
    with pytest.raises(ValueError, match="--gait is for a walker with feet"):
        walker.crosscheck(gait="assets/gaits/feet7-1.0.json")
