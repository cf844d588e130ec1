"""Frames drawn in this process (`walker.render`, `Episode.render`, the environment's
`rgb_array`): no `walker` binary is needed, the pixels match goldens drawn by the same code
(with the screenshot goldens' tolerance), an episode's frame is its recording's, and
Gymnasium's `RecordVideo` records an episode.

`UPDATE_GOLDENS=1 pytest python/tests/test_render.py` rewrites the goldens in
`python/tests/data/` after an intended visual change."""

import os
import pathlib

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image

import walker
from walker.envs import PushRecoveryEnv

DATA = pathlib.Path(__file__).resolve().parent / "data"
# The screenshot goldens' tolerance (screenshots/README.md): a pixel differs when a channel
# differs by more than 24/255; at most 0.3 % of the pixels may, and the mean difference is at
# most 0.6/255. Frames are byte-identical run to run; this absorbs another build's rounding of
# anti-aliased edges, not a moved link or another colour.
PIXEL_THRESHOLD = 24
MAX_DIFFERING = 0.003
MAX_MEAN = 0.6

# (golden, scenario, time): a push arrow at the torso, a push at the hip, the fall banner.
GOLDENS = [
    ("render-push-40", "assets/scenarios/push-40.toml", 0.2),
    ("render-fall", "assets/scenarios/fall.toml", 0.5),
    ("render-hip-push", {"controller": "ctpd", "push": [{"force": 60.0, "step": 0, "at": "hip"}]}, 0.25),
]


@pytest.fixture
def no_walker_binary(monkeypatch, tmp_path):
    """A PATH without any `walker` executable, and no WALKER_BIN."""
    monkeypatch.delenv("WALKER_BIN", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))


def differences(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    d = np.abs(a.astype(np.int16) - b.astype(np.int16))
    differing = float((d > PIXEL_THRESHOLD).any(axis=2).mean())
    return differing, float(d.mean())


@pytest.mark.parametrize("name, scenario, t", GOLDENS, ids=[g[0] for g in GOLDENS])
def test_frames_are_drawn_in_process_and_match_their_golden(no_walker_binary, name, scenario, t):
    frame = walker.render(scenario, t, width=640, height=480)
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    path = DATA / f"{name}.png"
    if os.environ.get("UPDATE_GOLDENS"):
        Image.fromarray(frame).save(path)
    golden = np.asarray(Image.open(path).convert("RGB"))
    differing, mean = differences(frame, golden)
    if differing > MAX_DIFFERING or mean > MAX_MEAN:
        failures = DATA / "failures"
        failures.mkdir(exist_ok=True)
        Image.fromarray(frame).save(failures / f"{name}.new.png")
        pytest.fail(
            f"{name}: {differing:.3%} of pixels differ (max {MAX_DIFFERING:.1%}), mean "
            f"{mean:.3f} (max {MAX_MEAN}); the frame is in {failures}/{name}.new.png"
        )


def test_the_window_colours_are_where_the_window_puts_them(no_walker_binary):
    # The window's sky, earth and fall-banner colours (walker_sim::picture::palette, which
    # the window imports): 0.93, 0.95, 0.97 -> (237, 242, 247); earth 0.86, 0.82, 0.74.
    frame = walker.render("assets/scenarios/fall.toml", 0.5)
    assert tuple(frame[120, 600]) == (237, 242, 247)
    assert tuple(frame[470, 5]) == (219, 209, 189)
    assert tuple(frame[24, 24]) == (27, 27, 27)  # the banner's box, egui's dark popup
    banner = frame[17:50, 17:390].reshape(-1, 3).astype(int)
    red = (banner[:, 0] > 150) & (banner[:, 1] < 110) & (banner[:, 2] < 110)
    assert red.sum() > 200  # its text, in the fall's (220, 70, 70)


def test_an_episode_frame_is_its_recordings_frame(no_walker_binary):
    episode = walker.Episode("assets/scenarios/push-40.toml", "residual")
    for k in range(30):
        episode.step(np.array([2.0 * np.sin(k / 5), 0.0, -1.0, 0.0]), 10)
    frame = episode.render(320, 240)
    assert frame.shape == (240, 320, 3)
    np.testing.assert_array_equal(frame, walker.render(episode.recording(), episode.time, 320, 240))


def test_many_times_are_one_run_drawn_at_each(no_walker_binary):
    times = [0.4, 0.0, 0.2]
    frames = walker.render("assets/scenarios/push-40.toml", times, width=160, height=120)
    assert frames.shape == (3, 120, 160, 3)
    for t, f in zip(times, frames):
        np.testing.assert_array_equal(f, walker.render("assets/scenarios/push-40.toml", t, 160, 120))
    assert not np.array_equal(frames[0], frames[1])


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"width": 0}, ValueError, "width: must be 16 to 8192 pixels (got 0)"),
        ({"height": 9000}, ValueError, "height: must be 16 to 8192 pixels (got 9000)"),
        ({"t": -1.0}, ValueError, "t: must be a finite time >= 0 s (got -1)"),
        ({"t": [0.1, float("nan")]}, ValueError, "t: must be a finite time >= 0 s (got NaN)"),
        ({"t": "soon"}, TypeError, "t: expected a time in s or a sequence of times"),
    ],
)
def test_bad_render_arguments_raise_naming_them(kwargs, error, words):
    with pytest.raises(error) as e:
        walker.render("assets/scenarios/push-40.toml", **kwargs)
    assert words in str(e.value)


def test_the_environment_renders_without_the_command_line(no_walker_binary):
    from gymnasium.utils.env_checker import check_env

    env = PushRecoveryEnv(action="residual", controller="ctpd-sat", render_mode="rgb_array", render_size=(320, 180))
    assert env.metadata["render_fps"] == 100.0  # 10 ms per step: videos play in real time
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.zeros(4))
    frame = env.render()
    assert frame.shape == (180, 320, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame, walker.render(env.recording(), env.episode.time, width=320, height=180))
    check_env(env)  # with its render check
    with pytest.raises(ValueError, match="render_size"):
        PushRecoveryEnv(render_size=(0, 10))


def test_record_video_records_an_episode(no_walker_binary, tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = gym.make("walker/PushRecovery-v0", action="residual", controller="ctpd-sat", render_mode="rgb_array", max_time=1.0, render_size=(320, 240))
    env = RecordVideo(env, str(tmp_path), episode_trigger=lambda k: True, disable_logger=True)
    env.reset(seed=3)
    steps = 0
    while True:
        *_, terminated, truncated, _ = env.step(np.zeros(4))
        steps += 1
        if terminated or truncated:
            break
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert steps in (100, 101) and len(videos) == 1  # 1 s of 10 ms steps (time sums in floating point)
    from moviepy import VideoFileClip

    with VideoFileClip(str(videos[0])) as clip:
        assert clip.size == [320, 240]
        assert abs(clip.duration - 1.0) < 0.05  # 101 frames at 100 fps: real time
        middle = clip.get_frame(0.5)
    assert tuple(middle[5, 5]) == pytest.approx((237, 242, 247), abs=6)  # the sky, through H.264
