"""Running (book ch. 9) from Python: `walker.simulate` of a running gait is the run of
`walker simulate --gait run-*.json` and `walker simulate --scenario FILE` (both call
`walker_sim::running::run_scenario`), its report equal to the command line's `--json` bit for
bit, and its arrays the run's samples: stance and flight, and in flight the centre of mass
falls freely."""

import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import walker

ROOT = pathlib.Path(__file__).resolve().parents[2]
GAIT = "assets/gaits/run-1.0.json"
G = 9.81


def cli_json(walker_bin, *args):
    out = subprocess.run([walker_bin, *args, "--json"], cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def bits(value):
    """`value` with every float as its exact bits (`float.hex` tells -0.0 from 0.0, and a
    float from an integer of the same value), so `==` is equality bit for bit."""
    if isinstance(value, dict):
        return {k: bits(v) for k, v in value.items()}
    if isinstance(value, list):
        return [bits(v) for v in value]
    if isinstance(value, float):
        return ("float", value.hex())
    return (type(value).__name__, value)


def same_bits(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


ARRAYS = ("t", "phase", "leg", "q", "dq", "base", "com", "com_velocity", "u", "grf", "push", "stride")


@pytest.fixture(scope="module")
def run():
    return walker.simulate(gait=GAIT, steps=10)


def test_the_gait_of_the_command_line_gives_its_report(walker_bin, run):
    assert isinstance(run, walker.RunningRunResult)
    theirs = cli_json(walker_bin, "simulate", "--gait", GAIT, "--steps", "10")
    assert bits(run.report) == bits(theirs)
    assert run.outcome == "ran" and run.report["outcome"] == "ran 10 strides"
    assert run.report["gait"] == "run-1.0" and len(run.report["rows"]) == run.report["strides"] - 1 > 0
    assert repr(run).startswith("walker.RunningRunResult(gait=run-1.0, outcome=ran 10 strides, strides=")


@pytest.mark.parametrize("force", [20.0, -5.0])
def test_a_pushed_scenario_equals_its_toml_file(walker_bin, tmp_path, force):
    spec = {"gait": GAIT, "steps": 4, "push": [{"force": force, "step": 1}]}
    ours = walker.simulate(spec)
    path = tmp_path / "run-push.toml"
    # A scenario file's relative paths resolve from its folder: the gait by its absolute path.
    path.write_text(f'gait = "{ROOT / GAIT}"\nsteps = 4\n\n[[push]]\nforce = {force!r}\nstep = 1\n')
    theirs = cli_json(walker_bin, "simulate", "--scenario", str(path))
    assert bits(ours.report) == bits(theirs)
    # The push acts during stride 1 (counted in landings), along x, and nowhere else.
    during = ours.stride == 1
    assert during.any() and (ours.push[during] == [force, 0.0]).all()
    assert (ours.push[~during] == 0.0).all()
    calm = walker.simulate(spec, push=[])
    assert not calm.push.any() and bits(calm.report) != bits(ours.report)
    # Before the push (stride 0) the two are the same run, bit for bit.
    k = int((calm.stride == 0).sum())
    assert (ours.stride == 0).sum() == k > 50 and (ours.stride[:k] == 0).all()
    for name in ARRAYS:
        if name != "push":
            assert same_bits(getattr(ours, name)[:k], getattr(calm, name)[:k]), name


def test_two_runs_are_the_same_bits(run):
    again = walker.simulate(walker.Scenario(gait=GAIT, steps=10))
    for name in ARRAYS:
        assert same_bits(getattr(run, name), getattr(again, name)), name
    assert bits(run.report) == bits(again.report)


@pytest.mark.parametrize(
    "field, value",
    [("controller", "mpc"), ("noise_percent", 3.0), ("[[event]]", [{"t": 1.0, "lean": True}])],
)
def test_a_field_the_run_does_not_use_is_refused_by_name(field, value):
    key = "event" if field == "[[event]]" else field
    with pytest.raises(ValueError) as err:
        walker.simulate(gait=GAIT, steps=3, **{key: value})
    assert str(err.value) == f"scenario `nominal`: {field} not yet for a running gait (gait, steps and [[push]] are)"


def test_the_command_line_refuses_the_same_field(walker_bin, tmp_path):
    path = tmp_path / "run-noise.toml"
    path.write_text(f'gait = "{ROOT / GAIT}"\nsteps = 3\nnoise_percent = 3.0\n')
    tail = "noise_percent not yet for a running gait (gait, steps and [[push]] are)"
    with pytest.raises(ValueError) as err:
        walker.simulate(str(path))
    assert str(err.value).endswith(f": {tail}") and "\n" not in str(err.value)
    cli = subprocess.run([walker_bin, "simulate", "--scenario", str(path), "--json"], capture_output=True, text=True)
    assert cli.returncode != 0 and cli.stdout == "" and tail in cli.stderr


def test_strides_out_of_range_are_refused():
    with pytest.raises(ValueError, match=r"steps must be in 1\.\.=1000 for a running gait \(got 5000\)"):
        walker.simulate(gait=GAIT, steps=5000)


def test_the_arrays_are_the_samples(run):
    n = len(run.t)
    assert n > 1000
    assert run.t.shape == run.phase.shape == run.leg.shape == run.stride.shape == (n,)
    assert run.q.shape == run.dq.shape == (n, 5) and run.u.shape == (n, 4)
    for name in ("base", "com", "com_velocity", "grf", "push"):
        assert getattr(run, name).shape == (n, 2), name
    assert run.phase.dtype == np.int8 and run.stride.dtype == np.int64
    assert np.all(np.diff(run.t) > 0) and np.isfinite(run.q).all() and np.isfinite(run.dq).all()
    # Both phases, alternating, on both legs; strides counted up to the last landing.
    assert set(np.unique(run.phase)) == {0, 1} and set(np.unique(run.leg)) == {1, 2}
    assert np.all(np.diff(run.stride) >= 0) and run.stride[0] == 0
    changes = np.flatnonzero(np.diff(run.phase))
    assert len(changes) >= 2 * (run.report["strides"] - 1)
    # The report is of these samples: peak torques, the share of the time in flight, the
    # stance's peak normal force.
    assert np.abs(run.u).max(axis=0).tolist() == run.report["max_torque"]
    assert np.mean(run.phase == 1) == run.report["flight_share"]
    assert run.grf[run.phase == 0, 1].max() == run.report["peak_normal_force"]
    # In stance the stance leg end is on the ground.
    assert (run.base[run.phase == 0, 1] == 0.0).all()


def flights(phase):
    """(start, end) of every run of flight samples."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], (phase == 1).astype(np.int8), [0]])))
    return list(zip(edges[::2], edges[1::2]))


def test_in_flight_the_ground_pushes_nothing_and_the_centre_of_mass_falls_freely(run):
    flight = run.phase == 1
    assert (run.grf[flight] == 0.0).all()
    # The run starts at a take-off and ends at its tenth landing: ten flights.
    spans = flights(run.phase)
    assert len(spans) == 10 and spans[0][0] == 0 and spans[-1][1] == len(run.t)
    for a, b in spans:
        # Away from the take-off and the landing (their ticks may be shortened).
        i = np.arange(a + 3, b - 3)
        assert len(i) > 20
        dt = run.t[i + 1] - run.t[i]
        accel = (run.com_velocity[i + 1] - run.com_velocity[i]) / dt[:, None]
        assert np.abs(accel[:, 1] + G).max() < 1e-6
        assert np.abs(accel[:, 0]).max() < 1e-6
        # And its path is the parabola of that velocity.
        t0, c0, v0 = run.t[i[0]], run.com[i[0]], run.com_velocity[i[0]]
        s = run.t[i] - t0
        assert np.abs(run.com[i, 1] - (c0[1] + v0[1] * s - 0.5 * G * s * s)).max() < 1e-9
    assert not math.isnan(run.report["flight_share"]) and 0.0 < run.report["flight_share"] < 1.0
