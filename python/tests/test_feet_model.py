"""``walker.Model("feet7")``: the walker with feet of book ch. 10 from Python (the model of
``physics/src/feet``). The flat phase (10.3)-(10.4) holds the sole (``q_N'' = 0``); the roll
(10.1)-(10.2) is ``RobotTree``'s dynamics measured from the sole; the ground's force is the
momentum's rate less the weight and the push; while flat the FRI (10.24) is the centre of
pressure; the impact (10.5)-(10.7) stops the landing foot."""

import numpy as np
import pytest
import walker

FEET7 = walker.Model("feet7")


def states(n, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.6, 0.6, (n, 7))
    q[:, 6] = np.pi
    dq = rng.uniform(-2.0, 2.0, (n, 7))
    dq[:, 6] = 0.0
    u = rng.uniform(-100.0, 100.0, (n, 6))
    return q, dq, u


def test_feet7_is_a_model_with_feet():
    m = FEET7
    assert m.coordinates == ["hip-1", "hip-2", "knee-1", "knee-2", "ankle-1", "ankle-2", "foot-1-angle"]
    assert m.total_mass == pytest.approx(60.742, abs=1e-12)
    assert set(m.points) == {"hip", "toe-1", "heel-1", "toe-2", "heel-2"}
    assert "feet7" in repr(m) and "with feet" in repr(m)
    assert walker.Model("rabbit-feet").total_mass == pytest.approx(32.0, abs=1e-12)
    # RABBIT by name is still the five-link model.
    assert walker.Model("rabbit").coordinates == ["q1", "q2", "q3", "q4", "q5"]


def test_the_phases_forces_and_the_fri_of_feet7():
    m = FEET7
    q, dq, u = states(200, 3)
    push = np.tile([30.0, -10.0], (200, 1))
    flat = m.forward_dynamics(q, dq, u, push, phase="flat")
    assert flat.shape == (200, 7) and np.all(flat[:, 6] == 0.0)
    roll = m.forward_dynamics(q, dq, u, push, phase="roll")
    assert not np.allclose(roll, m.forward_dynamics(q, dq, u, phase="roll"))
    # Rolling on the toe (no friction in feet7, a pivot that does no work) the motors' power
    # is the rate of K + V: finite differences along the motion.
    unpushed = m.forward_dynamics(q, dq, u, phase="roll")
    h = 1e-6
    for i in range(0, 200, 10):
        def energy(s):
            qs, vs = q[i] + dq[i] * s, dq[i] + unpushed[i] * s
            return m.kinetic_energy(qs, vs) + m.potential_energy(qs)
        rate = (energy(h) - energy(-h)) / (2 * h)
        power = u[i] @ dq[i, :6]
        assert rate == pytest.approx(power, rel=1e-5, abs=1e-4)
        j = m.jacobian("hip", q[i])
        assert np.allclose(m.velocity("hip", q[i], dq[i]), j @ dq[i], rtol=0, atol=1e-12)
    # Held still on a flat foot by torques equal to gravity's, nothing accelerates and the
    # ground carries the weight, plus any push.
    hold = m.gravity(q[0])[:6]
    assert np.abs(m.forward_dynamics(q[0], np.zeros(7), hold)).max() < 1e-9
    stand = m.ground_reaction(q[0], np.zeros(7), hold)
    assert np.allclose(stand, [0.0, m.total_mass * 9.81], rtol=0, atol=1e-9)
    cop_fri = m.centre_of_pressure(q, dq, u, push, phase="flat")
    assert cop_fri.shape == (200, 2)
    assert np.allclose(cop_fri[:, 0], cop_fri[:, 1], rtol=1e-9, atol=1e-9)
    # One state and a batch agree bit for bit.
    assert np.array_equal(m.forward_dynamics(q[5], dq[5], u[5], push[5]), flat[5])
    # Energy: K = q'^T D q' / 2, V = m g y_cm (the toe at height 0).
    d = m.mass_matrix(q[0])
    assert m.kinetic_energy(q[0], dq[0]) == pytest.approx(0.5 * dq[0] @ d @ dq[0], rel=1e-12)
    assert np.allclose(d, d.T, rtol=0, atol=0)


def test_the_impact_stops_the_landing_foot():
    m = FEET7
    q, dq, _ = states(50, 8)
    q_plus, dq_plus, impulse = m.impact(q, dq)
    assert q_plus.shape == (50, 7) and impulse.shape == (50, 2)
    # The new stance foot is flat and still: its sole's rate is zero, its toe at rest.
    assert np.all(dq_plus[:, 6] == 0.0)
    for i in range(50):
        assert np.abs(m.velocity("toe-1", q_plus[i], dq_plus[i])).max() < 1e-9


def test_bad_input_to_a_model_with_feet_raises():
    m = FEET7
    q, dq, u = states(1, 1)
    with pytest.raises(ValueError, match="phase: expected"):
        m.forward_dynamics(q[0], dq[0], u[0], phase="hop")
    with pytest.raises(ValueError, match=r"u: expected shape \(6,\)"):
        m.forward_dynamics(q[0], dq[0], np.zeros(4))
    with pytest.raises(ValueError, match="five-link model's"):
        m.coriolis(q[0], dq[0])
    with pytest.raises(ValueError, match="five-link model's"):
        m.inverse_dynamics(q[0], dq[0], dq[0])
    with pytest.raises(ValueError, match="unknown name"):
        m.position("stance_foot", q[0])
    with pytest.raises(ValueError, match="only a walker with feet"):
        walker.Model().forward_dynamics(np.zeros(5), np.zeros(5), np.zeros(4), phase="flat")
    with pytest.raises(ValueError, match="for a robot with feet"):
        walker.Model().centre_of_pressure(np.zeros(5), np.zeros(5), np.zeros(4))
    with pytest.raises(ValueError, match="finite"):
        m.mass_matrix(np.full(7, np.nan))
