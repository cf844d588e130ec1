"""The Gymnasium environment `walker/PushRecovery-v0`: Gymnasium's own checker passes,
seeded episodes repeat exactly, it vectorises, and the residual environment with a zero
action is `mpc-plus`'s own run, bit for bit."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import walker
from walker.envs import PushRecoveryEnv

ID = "walker/PushRecovery-v0"


def rollout(env, seed, steps, policy):
    obs, info = env.reset(seed=seed)
    trace = [obs]
    rewards = []
    for k in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(k))
        trace.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(trace), np.array(rewards), info


def test_registered_on_import_and_checked_by_gymnasium():
    assert ID in gym.registry
    for action in ("torque", "residual"):
        env = gym.make(ID, action=action, controller="ctpd-sat").unwrapped
        check_env(env, skip_render_check=True)


def test_spaces_are_the_documented_ones():
    env = PushRecoveryEnv()
    assert env.observation_space.shape == (14,)
    np.testing.assert_array_equal(env.action_space.high, [75, 75, 50, 50])
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert obs[11] == 1.0 and 0.0 <= obs[10] <= 1.0  # stance leg 1, phase s


def test_the_same_seed_gives_the_same_episode_and_another_seed_another():
    env = PushRecoveryEnv(action="residual", controller="ctpd-sat")
    policy = lambda k: np.full(4, 3.0 * np.sin(0.1 * k))  # noqa: E731
    a = rollout(env, 7, 120, policy)
    b = rollout(env, 7, 120, policy)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]
    c = rollout(env, 8, 120, policy)
    assert a[2]["push"] != c[2]["push"]


@pytest.mark.parametrize("seed", [3, 1], ids=["walks", "falls"])
def test_zero_residual_is_mpc_plus_bit_for_bit(seed):
    env = PushRecoveryEnv(action="residual", controller="mpc-plus", frame_skip=10, max_time=3.0)
    obs, info = env.reset(seed=seed)
    observations = [obs]
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(4))
        observations.append(obs)
        if terminated or truncated:
            break
    # The same run by `walker.simulate`: the scenario with the drawn push, to that time (a
    # fall ends both runs by itself).
    scenario = env.scenario if terminated else env.scenario.replace(duration=info["time"])
    run = walker.simulate(scenario)
    assert run.report["controller"] == "mpc-plus"
    assert (run.outcome == "fell") == terminated
    if terminated:
        assert run.report["fall"]["reason"] == info["fall_reason"]
        assert run.report["fall"]["time"] == info["time"]
    # Observation k follows 10 k ticks, which are samples 10 k of the run (an impact shortens
    # a tick, it does not add one); the last observation may follow the run's last sample.
    states = np.concatenate([run.q, run.dq], axis=1)
    ticks = np.arange(len(observations)) * 10
    kept = ticks < len(states)
    assert kept.sum() >= len(observations) - 1
    np.testing.assert_array_equal(np.array(observations)[kept, :10], states[ticks[kept]])


def test_a_hard_enough_pull_ends_the_episode_with_a_fall():
    env = PushRecoveryEnv(action="residual", controller="ctpd-sat")
    env.reset(seed=0, options={"push": {"force": -300.0, "vertical": 0.0, "start": 0.1, "end": 0.6}})
    for _ in range(400):
        _, _, terminated, truncated, info = env.step(np.zeros(4))
        if terminated or truncated:
            break
    assert terminated and info["fall_reason"]


def test_the_reward_charges_the_torques():
    # Torques alone from a "policy" that holds nothing fall quickly (the walker is
    # underactuated and unstable), and the reward counts torque.
    env = PushRecoveryEnv(action="torque", torque_cost=1.0)
    env.reset(seed=1)
    _, reward, _, _, _ = env.step(np.array([75.0, -75.0, 50.0, -50.0]))
    assert reward < -0.5 * (75**2 * 2 + 50**2 * 2) * 0.01


def test_vectorised_environments_step_together():
    envs = gym.vector.SyncVectorEnv([lambda: gym.make(ID, action="residual", controller="ctpd-sat")] * 3)
    obs, info = envs.reset(seed=[1, 2, 3])
    assert obs.shape == (3, 14)
    for _ in range(5):
        obs, reward, terminated, truncated, info = envs.step(np.zeros((3, 4)))
    assert obs.shape == (3, 14) and reward.shape == (3,)
    single = gym.make(ID, action="residual", controller="ctpd-sat")
    o, _ = single.reset(seed=2)
    for _ in range(5):
        o, *_ = single.step(np.zeros(4))
    np.testing.assert_array_equal(obs[1], o)
    envs.close()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"action": "telepathy"},
        {"frame_skip": 0},
        {"max_time": -1.0},
        {"push_force": (10.0, 5.0)},
        {"torque_cost": float("nan")},
        {"controller": "no-such-controller"},
        {"render_mode": "human"},
    ],
)
def test_bad_constructor_arguments_raise_naming_them(kwargs):
    with pytest.raises(ValueError, match=list(kwargs)[0] if list(kwargs)[0] != "controller" else "controller"):
        PushRecoveryEnv(**kwargs)


def test_an_episode_is_a_scenario_the_command_line_replays(tmp_path, walker_bin):
    import subprocess

    env = PushRecoveryEnv(action="residual", controller="ctpd-sat")
    env.reset(seed=4)
    for k in range(150):
        *_, terminated, truncated, info = env.step(np.array([4.0 * np.sin(k / 7), -2.0, 1.0, 0.0]))
        if terminated or truncated:
            break
    final = env.episode.observation()[:10]
    recording = env.recording()
    run = walker.simulate(recording)
    assert run.outcome == ("fell" if terminated else "walked")
    assert run.t[-1] <= info["time"]
    path = tmp_path / "episode.toml"
    path.write_text(recording.to_toml())
    csv = tmp_path / "episode.csv"
    subprocess.run([walker_bin, "simulate", "--scenario", str(path), "--csv", str(csv)], check=True, capture_output=True)
    assert csv.read_text().count("\n") - 1 == len(run.t)
    # Replayed tick by tick, the recording ends in the episode's state, to the bit.
    episode = walker.Episode(recording, "controller")
    episode.step(None, 10**6)
    np.testing.assert_array_equal(episode.observation()[:10], final)
    assert episode.outcome == ("fell" if terminated else "walked")


@pytest.mark.parametrize(
    "kwargs, options, end",
    [
        # A hard pull fells it: terminated.
        ({}, {"push": {"force": -300.0, "vertical": 0.0, "start": 0.1, "end": 0.6}}, "fell"),
        # The scenario's own end (duration 1 s) before max_time (3 s): truncated there.
        ({"scenario": {"duration": 1.0}, "max_time": 3.0}, {"push": {"force": 0.0, "start": 0.0, "end": 0.1}}, "scenario"),
        # max_time first: truncated.
        ({"max_time": 0.5}, {"push": {"force": 0.0, "start": 0.0, "end": 0.1}}, "max_time"),
    ],
    ids=["fell", "scenario-duration", "max-time"],
)
def test_every_end_of_the_run_ends_the_episode(kwargs, options, end):
    env = PushRecoveryEnv(action="residual", controller="ctpd-sat", **kwargs)
    env.reset(seed=0, options=options)
    for k in range(400):
        _, reward, terminated, truncated, info = env.step(np.zeros(4))
        if terminated or truncated:
            break
    assert terminated or truncated, f"no end after {k + 1} steps, time {info['time']}"
    assert (terminated, truncated) == (end == "fell", end != "fell")
    assert info["end"] == end
    if end == "fell":
        assert info["fall_reason"] and info["time"] < 1.0
    elif end == "scenario":
        assert env.episode.outcome == "walked"
        assert info["time"] == pytest.approx(1.0, abs=2e-3) and k + 1 in (100, 101)
    else:
        assert env.episode.outcome is None
        assert info["time"] == pytest.approx(0.5, abs=2e-3) and k + 1 in (50, 51)


def test_reset_seeds_the_input_noise_too():
    env = PushRecoveryEnv(action="residual", controller="ctpd-sat", scenario={"noise_percent": 5.0})
    push = {"push": {"force": 0.0, "start": 0.0, "end": 0.1}}  # the same push each time

    def trace(seed):
        obs, _ = env.reset(seed=seed, options=push)
        out = [obs]
        for _ in range(20):
            obs, *_ = env.step(np.zeros(4))
            out.append(obs)
        return np.array(out)

    a, b, c = trace(1), trace(1), trace(2)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-6, "seeds 1 and 2 gave the same noisy run"
    # Without noise the seed has nothing to change.
    quiet = PushRecoveryEnv(action="residual", controller="ctpd-sat")
    o1, _ = quiet.reset(seed=1, options=push)
    o2, _ = quiet.reset(seed=2, options=push)
    np.testing.assert_array_equal(o1, o2)
