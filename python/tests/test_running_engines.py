"""Running against Pinocchio: the flight phase (book 3.79-3.85) against the articulated body
algorithm of RABBIT on a planar floating base, and the landing impact (3.95-3.98) against
``pinocchio.impulseDynamics`` with a 2-D point contact at leg end 2, restitution 0.

The floating model and the state map are in ``pinocchio_running.py``: the chain of
``pinocchio_rabbit.py`` with a ``JointModelPlanar`` at leg end 1 in place of the revolute
at the origin; states cross between the models as link angles, their rates and the centre of
mass, never as raw base coordinates. Tolerance 1e-9 relative, as ``test_engines.py``."""

import numpy as np
import pytest

import pinocchio
import walker
from pinocchio_running import PinocchioFlight

TOLERANCE = 1e-9
FLIGHT_STATES = 300
LANDINGS = 40


def relative(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b)


def cross(r, f):
    return r[0] * f[1] - r[1] * f[0]


@pytest.fixture(scope="module")
def ours():
    return walker.Model()


@pytest.fixture(scope="module")
def theirs(ours):
    return PinocchioFlight(ours.params)


@pytest.fixture(scope="module")
def flights():
    """Random flight states anywhere in the air and random torques."""
    rng = np.random.default_rng(35)
    n = FLIGHT_STATES
    q = rng.uniform([2.6, 2.6, -1.2, -1.2, -0.5], [3.8, 3.8, 0.0, 0.0, 0.5], size=(n, 5))
    dq = rng.uniform(-3.0, 3.0, size=(n, 5))
    com = rng.uniform([-2.0, 0.5], [5.0, 1.5], size=(n, 2))
    com_velocity = rng.uniform([-1.0, -2.0], [3.0, 2.0], size=(n, 2))
    u = rng.uniform([-75, -75, -50, -50], [75, 75, 50, 50], size=(n, 4))
    return q, dq, com, com_velocity, u


def pre_landing_states(ours, theirs, n, seed=8):
    """Flight states just before leg end 2 lands: leg end 2 on the ground (its height put to
    zero through Pinocchio's kinematics), leg end 1 behind and above it (bent knee), the
    centre of mass falling and moving forward, every limb moving."""
    rng = np.random.default_rng(seed)
    rows = []
    while len(rows) < n:
        q = rng.uniform([3.3, 2.8, -0.9, -0.3, -0.1], [3.6, 3.1, -0.5, 0.0, 0.15])
        dq = rng.uniform(-2.0, 2.0, size=5)
        com_velocity = rng.uniform([0.8, -1.2], [2.5, -0.3])
        com = np.array([rng.uniform(0.0, 3.0), 0.0])
        com[1] = -theirs.leg_end_2(theirs.configuration(q, com))[1]
        landing = ours.landing(q, dq, com, com_velocity)
        # The book's landing (HGR4-5, HI4): the ground pushes, leg end 1 is in the air; the
        # friction cone is not this test's business.
        if landing["impulse"][1] > 0.0 and landing["other_leg_end"][1] > 0.02:
            rows.append((q, dq, com, com_velocity))
    return [np.array(c) for c in zip(*rows)]


def test_flight_accelerations_agree_with_pinocchio_aba(ours, theirs, flights):
    q, dq, com, com_velocity, u = flights
    ddq, acom = ours.flight_acceleration(q, dq, com, com_velocity, u)
    assert ddq.shape == (FLIGHT_STATES, 5) and acom.shape == (FLIGHT_STATES, 2)
    g = ours.params["gravity"]
    worst = {"angles": 0.0, "centre of mass": 0.0, "centre of mass (ballistic)": 0.0}
    for i in range(FLIGHT_STATES):
        their_ddq, their_acom = theirs.flight_acceleration(q[i], dq[i], com[i], com_velocity[i], u[i])
        worst["angles"] = max(worst["angles"], relative(ddq[i], their_ddq))
        worst["centre of mass"] = max(worst["centre of mass"], relative(acom[i], their_acom))
        worst["centre of mass (ballistic)"] = max(
            worst["centre of mass (ballistic)"], relative(their_acom, [0.0, -g])
        )
    print(f"flight: worst relative differences from pinocchio {pinocchio.__version__}", worst)
    for name, value in worst.items():
        assert value < TOLERANCE, f"{name}: {value:.2e}"


def test_the_state_map_round_trips(ours, theirs, flights):
    # The map itself: Pinocchio's configuration and velocity of our state give back our
    # angles, rates and centre of mass.
    q, dq, com, com_velocity, _ = flights
    for i in range(20):
        x, v = theirs.from_ours(q[i], dq[i], com[i], com_velocity[i])
        back = theirs.angles(x)
        assert np.allclose(np.angle(np.exp(1j * (back - q[i]))), 0.0, atol=1e-13)
        assert np.allclose(theirs.rates(v), dq[i], atol=1e-13)
        c, vc = theirs.com(x, v)
        assert np.allclose(c, com[i], atol=1e-13) and np.allclose(vc, com_velocity[i], atol=1e-13)


def test_centroidal_momentum_agrees_with_pinocchio(ours, theirs, flights):
    q, dq, com, com_velocity, _ = flights
    sigma = ours.centroidal_momentum(q, dq)
    assert sigma.shape == (FLIGHT_STATES,)
    m = ours.total_mass
    worst_angular = worst_absolute = worst_linear = 0.0
    for i in range(FLIGHT_STATES):
        their_sigma, their_linear = theirs.centroidal_momentum(q[i], dq[i], com[i], com_velocity[i])
        # Relative at each state, also where sigma_cm happens to be small (0.009 of up to 23
        # kg m^2/s here: that state is the worst relative one).
        worst_angular = max(worst_angular, abs(sigma[i] - their_sigma) / abs(their_sigma))
        worst_absolute = max(worst_absolute, abs(sigma[i] - their_sigma))
        worst_linear = max(worst_linear, relative(m * com_velocity[i], their_linear))
    print(f"centroidal momentum: worst relative {worst_angular:.2e} (angular; absolute "
          f"{worst_absolute:.1e} kg m^2/s), {worst_linear:.2e} (linear)")
    assert worst_angular < TOLERANCE
    assert worst_linear < TOLERANCE
    # A single state gives a float.
    assert isinstance(ours.centroidal_momentum(q[0], dq[0]), float)


def test_landing_agrees_with_pinocchio_impulse_dynamics(ours, theirs):
    q, dq, com, com_velocity = pre_landing_states(ours, theirs, LANDINGS)
    landing = ours.landing(q, dq, com, com_velocity)
    for key, width in [("dq", 5), ("com_velocity", 2), ("impulse", 2), ("point", 2),
                       ("other_leg_end", 2), ("q_plus", 5), ("dq_plus", 5)]:
        assert landing[key].shape == (LANDINGS, width), key
    worst = dict.fromkeys(["rates", "centre-of-mass velocity", "impulse", "landing point"], 0.0)
    worst_at_rest = worst_points = 0.0
    m = ours.total_mass
    for i in range(LANDINGS):
        pin = theirs.landing(q[i], dq[i], com[i], com_velocity[i])
        worst["rates"] = max(worst["rates"], relative(landing["dq"][i], pin["dq"]))
        worst["centre-of-mass velocity"] = max(
            worst["centre-of-mass velocity"], relative(landing["com_velocity"][i], pin["com_velocity"])
        )
        worst["impulse"] = max(worst["impulse"], relative(landing["impulse"][i], pin["impulse"]))
        # The point is on the ground: compare it with its distance from the centre of mass.
        worst["landing point"] = max(
            worst["landing point"],
            np.linalg.norm(landing["point"][i] - pin["point"]) / np.linalg.norm(com[i] - pin["point"]),
        )
        assert abs(landing["point"][i][1]) < 1e-12
        # Pinocchio's own bookkeeping: the impulse changed its momentum (3.97), and leg end 2
        # is at rest after the impact in its model too.
        _, p_before = theirs.momentum(pin["x"], pin["v_before"])
        _, p_after = theirs.momentum(pin["x"], pin["v_after"])
        assert relative(p_after - p_before, pin["impulse"]) < TOLERANCE
        speed = np.linalg.norm(com_velocity[i])
        worst_at_rest = max(worst_at_rest, np.linalg.norm(pin["jacobian"] @ pin["v_after"]) / speed)
        # After relabelling, our stance state about the landing point moves every point as
        # Pinocchio's post-impact floating model does (the landing leg is the new stance leg).
        qp, dqp = landing["q_plus"][i], landing["dq_plus"][i]
        assert np.array_equal(qp, q[i][[1, 0, 3, 2, 4]])
        assert np.array_equal(dqp, landing["dq"][i][[1, 0, 3, 2, 4]])
        lf = ours.params["femur"]["length"]
        lto = ours.params["torso"]["length"]
        for ours_point, frame, along in [
            ("stance_knee", "swing_femur", lf),
            ("hip", "torso", 0.0),
            ("torso_top", "torso", lto),
            ("swing_knee", "stance_femur", 0.0),
            ("swing_foot", "stance_tibia", 0.0),
        ]:
            v_ours = ours.velocity(ours_point, qp, dqp)
            v_pin = theirs.point_velocity(frame, pin["x"], pin["v_after"], along)
            worst_points = max(worst_points, np.linalg.norm(v_ours - v_pin) / speed)
    print(f"landing: worst relative differences from pinocchio {pinocchio.__version__}", worst,
          f"leg end 2 after / |v_cm|: {worst_at_rest:.1e}, point velocities after: {worst_points:.1e}")
    for name, value in worst.items():
        assert value < TOLERANCE, f"{name}: {value:.2e}"
    assert worst_at_rest < TOLERANCE
    assert worst_points < TOLERANCE


def test_landing_conserves_angular_momentum_about_the_landing_point(ours, theirs):
    # Book (3.114): the impulse acts at the landing point, so the angular momentum about it
    # is the same before and after; ours from sigma_cm + (p_cm - p) x m p_cm', Pinocchio's
    # from its centroidal momentum at its own states.
    q, dq, com, com_velocity = pre_landing_states(ours, theirs, LANDINGS, seed=11)
    landing = ours.landing(q, dq, com, com_velocity)
    m = ours.total_mass
    worst_conserved = worst_engine = 0.0
    for i in range(LANDINGS):
        p = landing["point"][i]
        before = ours.centroidal_momentum(q[i], dq[i]) + cross(com[i] - p, m * com_velocity[i])
        after = ours.centroidal_momentum(q[i], landing["dq"][i]) + cross(
            com[i] - p, m * landing["com_velocity"][i]
        )
        worst_conserved = max(worst_conserved, abs(after - before) / abs(before))
        pin = theirs.landing(q[i], dq[i], com[i], com_velocity[i])
        for v, h_ours in [(pin["v_before"], before), (pin["v_after"], after)]:
            sigma, linear = theirs.momentum(pin["x"], v)
            h_pin = sigma + cross(com[i] - pin["point"], linear)
            worst_engine = max(worst_engine, abs(h_ours - h_pin) / abs(h_pin))
    print(f"angular momentum about the landing point: conserved to {worst_conserved:.1e}, "
          f"ours vs pinocchio {worst_engine:.1e}")
    assert worst_conserved < TOLERANCE
    assert worst_engine < TOLERANCE


def test_a_changed_parameter_is_seen_by_the_running_comparison(ours, theirs, flights):
    # The comparisons can fail: a 5 % heavier torso in Pinocchio only is far outside them
    # (here 2e-5 to 1e-3 in the flight accelerations, 1e-2 in the impulse), while our model
    # with the same change agrees with that Pinocchio model as closely as above.
    p = ours.params
    p["torso"]["mass"] *= 1.05
    other, heavier = PinocchioFlight(p), walker.Model(p)
    apart = together = 0.0
    for q, dq, com, com_velocity, u in zip(*(s[:10] for s in flights)):
        theirs_ddq = other.flight_acceleration(q, dq, com, com_velocity, u)[0]
        apart = max(apart, relative(ours.flight_acceleration(q, dq, com, com_velocity, u)[0], theirs_ddq))
        together = max(together, relative(heavier.flight_acceleration(q, dq, com, com_velocity, u)[0], theirs_ddq))
    assert apart > 1e-4 and together < TOLERANCE, (apart, together)
    for q, dq, com, com_velocity in zip(*pre_landing_states(ours, theirs, 3)):
        impulse = other.landing(q, dq, com, com_velocity)["impulse"]
        assert relative(ours.landing(q, dq, com, com_velocity)["impulse"], impulse) > 1e-3
        assert relative(heavier.landing(q, dq, com, com_velocity)["impulse"], impulse) < TOLERANCE


def test_single_and_batched_calls_agree(ours, flights):
    q, dq, com, com_velocity, u = (s[:4] for s in flights)
    ddq, acom = ours.flight_acceleration(q, dq, com, com_velocity, u)
    batch = ours.landing(q, dq, com, com_velocity)
    for i in range(4):
        one, one_com = ours.flight_acceleration(q[i], dq[i], com[i], com_velocity[i], u[i])
        assert np.array_equal(one, ddq[i]) and np.array_equal(one_com, acom[i])
        single = ours.landing(q[i], dq[i], com[i], com_velocity[i])
        for key, value in single.items():
            assert value.shape == batch[key].shape[1:] and np.array_equal(value, batch[key][i]), key
    # A single vector goes with a batch of the others.
    ddq0, _ = ours.flight_acceleration(q[0], dq, com[0], com_velocity, u[0])
    assert ddq0.shape == (4, 5)
