"""Robots as data against two engines: ``walker.RobotTree`` (one formulation for any robot
file, ``physics/src/robot/tree.rs``) against MuJoCo and Pinocchio models built from the same
file by ``robot_engines.py``, pinned at a contact, at 1000 random states: D, C q' + G, G, and
every contact's position and Jacobian, to 1e-9 (book Table 10.1's ``feet7``, RABBIT's file,
``feet7`` with its ankles above the sole, so that the pinned toe is off its link's axis, and
§11.4's ``rabbit-feet``, whose massless feet the engines must accept)."""

import pathlib

import numpy as np
import pytest
import walker
from robot_engines import MujocoRobot, PinocchioRobot, RobotFile

ROBOTS = pathlib.Path(__file__).resolve().parents[2] / "assets" / "robots"
TOL = 1e-9


@pytest.fixture(scope="module")
def raised_ankles(tmp_path_factory):
    """feet7 with its ankles 5 cm above the sole: heel and toe across the foot's axis."""
    text = (ROBOTS / "feet7.toml").read_text()
    text = text.replace("at = [0.10, 0.0]", "at = [0.10, -0.05]")
    text = text.replace("at = [-0.06, 0.0]", "at = [-0.06, -0.05]")
    path = tmp_path_factory.mktemp("robots") / "ankles.toml"
    path.write_text(text)
    return path


def cases(raised):
    return [
        (ROBOTS / "feet7.toml", "toe-1"),
        (ROBOTS / "feet7.toml", "heel-2"),
        (ROBOTS / "rabbit.toml", "foot-1"),
        (raised, "toe-1"),
        (ROBOTS / "rabbit-feet.toml", "toe-1"),
        (ROBOTS / "rabbit-feet.toml", "heel-2"),
    ]


@pytest.mark.parametrize("case", range(6))
def test_any_robot_file_agrees_with_mujoco_and_pinocchio(case, raised_ankles):
    path, pinned = cases(raised_ankles)[case]
    ours = walker.RobotTree(str(path), pinned=pinned)
    mj, pin = MujocoRobot(path, pinned), PinocchioRobot(path, pinned)
    # The engines' coordinate order, written out independently, is ours.
    assert ours.coordinates == mj.file.coordinates
    assert ours.pinned == pinned
    n = len(ours.coordinates)
    contacts = list(mj.file.contacts)
    rng = np.random.default_rng(27 + case)
    worst = {"D": 0.0, "bias": 0.0, "G": 0.0, "p": 0.0, "J": 0.0}
    states = 1000
    for _ in range(states):
        q = rng.uniform(-np.pi, np.pi, n)
        dq = rng.uniform(-4.0, 4.0, n)
        d = ours.mass_matrix(q)
        bias = ours.coriolis(q, dq) + ours.gravity(q)
        for engine in (mj, pin):
            worst["D"] = max(worst["D"], np.abs(d - engine.mass_matrix(q)).max())
            worst["bias"] = max(worst["bias"], np.abs(bias - engine.bias(q, dq)).max())
        worst["G"] = max(worst["G"], np.abs(ours.gravity(q) - pin.gravity(q)).max())
        for c in contacts:
            for engine in (mj, pin):
                worst["p"] = max(worst["p"], np.abs(ours.contact(c, q) - engine.contact(c, q)).max())
                worst["J"] = max(
                    worst["J"], np.abs(ours.contact_jacobian(c, q) - engine.contact_jacobian(c, q)).max()
                )
        assert np.abs(ours.contact(pinned, q)).max() < 1e-14
    print(f"{path.name} pinned at {pinned}, {states} states: worst differences {worst}")
    for what, value in worst.items():
        assert value < TOL, (what, value)


@pytest.mark.parametrize("name", ["feet7", "rabbit-feet", "rabbit"])
def test_forward_dynamics_of_any_robot_agrees_with_mujoco(name):
    """``RobotTree.forward_dynamics`` (the fixed-size path for 5 and 7 coordinates) against
    MuJoCo's ``mj_forward`` at 1000 random states, relative to the accelerations' size
    (``rabbit-feet``'s massless feet turn fast under any ankle torque); one state and a batch
    give the same bits."""
    path = ROBOTS / f"{name}.toml"
    ours = walker.RobotTree(name)
    mj = MujocoRobot(path, ours.pinned)
    n, b = len(ours.coordinates), ours.input_matrix()
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, (1000, n))
    dq = rng.uniform(-4.0, 4.0, (1000, n))
    u = rng.uniform(-50.0, 50.0, (1000, b.shape[1]))
    batch = ours.forward_dynamics(q, dq, u)
    assert batch.shape == (1000, n)
    worst = 0.0
    for i in range(1000):
        one = ours.forward_dynamics(q[i], dq[i], u[i])
        assert np.array_equal(one, batch[i])
        theirs = mj.forward_dynamics(q[i], dq[i], b @ u[i] - ours.friction(dq[i]))
        worst = max(worst, np.abs(one - theirs).max() / max(1.0, np.abs(theirs).max()))
    print(f"{name}: worst relative difference {worst:.2e}")
    assert worst < 1e-9
    with pytest.raises(ValueError, match=r"u: expected shape"):
        ours.forward_dynamics(q[0], dq[0], np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        ours.forward_dynamics(np.full(n, np.nan), dq[0], u[0])


def test_feet7_is_book_table_10_1():
    tree = walker.RobotTree("feet7")
    assert tree.pinned == "toe-1"
    assert tree.coordinates == [
        "hip-1", "hip-2", "knee-1", "knee-2", "ankle-1", "ankle-2", "torso-angle",
    ]
    assert tree.torque_limits == [150.0] * 6
    assert tree.input_matrix().shape == (7, 6)
    # Stretched straight up above the toe (every joint at 0), nothing has a moment about it;
    # D is symmetric positive definite.
    q = np.zeros(7)
    assert np.abs(tree.gravity(q)).max() < 1e-12
    d = tree.mass_matrix(q)
    assert np.allclose(d, d.T, atol=0, rtol=0)
    assert np.linalg.eigvalsh(d).min() > 0
    files = RobotFile(ROBOTS / "feet7.toml", "toe-1")
    assert sum(l["mass"] for l in files.links.values()) == pytest.approx(60.742, abs=1e-12)


def test_bad_robots_raise_naming_the_file_and_field(tmp_path):
    with pytest.raises(ValueError, match="unknown robot `zzz`"):
        walker.RobotTree("zzz")
    bad = tmp_path / "bad.toml"
    bad.write_text((ROBOTS / "feet7.toml").read_text().replace("mass = 9.149", "mass = -9.149", 1))
    with pytest.raises(ValueError, match=r"bad.toml: `link\[1\].mass`"):
        walker.RobotTree(str(bad))
    with pytest.raises(ValueError, match="no contact `ankle`"):
        walker.RobotTree("feet7", pinned="ankle")
    tree = walker.RobotTree("feet7")
    with pytest.raises(ValueError, match="q must have 7 entries"):
        tree.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        tree.gravity(np.full(7, np.nan))
    with pytest.raises(KeyError, match="no contact"):
        tree.contact("nose", np.zeros(7))
