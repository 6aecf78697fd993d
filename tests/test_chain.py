"""Open chains (§2.2): eq. 6, the Jacobian of eq. 9 and the inverse chain of eq. 10."""

import numpy as np
import pytest

from hyperjump.models import se3
from hyperjump.models.chain import Chain, Joint, JointType
from tests.systems import random_chain_joints, random_transform

#: Central finite-difference step (rad or m) and the tolerance it supports.
FD_STEP = 1e-6
FD_TOL = 1e-8


def body_velocity_fd(T_of, theta, theta_dot):
    """γ1(T^{-1} dT/dt) by central differences along θ(t) = θ + t θ̇."""
    Tp, Tm = T_of(theta + FD_STEP * theta_dot), T_of(theta - FD_STEP * theta_dot)
    return se3.gamma1(se3.inverse(T_of(theta)) @ (Tp - Tm) / (2 * FD_STEP))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_eq9_jacobian_against_finite_differences(seed):
    rng = np.random.default_rng(seed)
    chain = Chain(
        random_chain_joints(rng, 7, "j"), base=random_transform(rng), end=random_transform(rng)
    )
    theta, theta_dot = rng.uniform(-1, 1, 7), rng.normal(size=7)
    np.testing.assert_allclose(
        chain.jacobian(theta) @ theta_dot,
        body_velocity_fd(chain.forward, theta, theta_dot),
        atol=FD_TOL,
    )


def test_eq10_inverse_chain_against_finite_differences():
    rng = np.random.default_rng(4)
    chain = Chain(random_chain_joints(rng, 5, "j"), end=random_transform(rng))
    theta, theta_dot = rng.uniform(-1, 1, 5), rng.normal(size=5)

    def inverted(t):
        return se3.inverse(chain.forward(t))

    np.testing.assert_allclose(
        chain.inverse_jacobian(theta) @ theta_dot,
        body_velocity_fd(inverted, theta, theta_dot),
        atol=FD_TOL,
    )


def test_eq6_forward_kinematics_of_a_planar_arm():
    """Two revolute joints about z with links 0.3 and 0.2 along x: the textbook answer."""
    link = se3.transform(np.eye(3), [0.3, 0, 0])
    chain = Chain(
        [Joint(JointType.REVOLUTE, [0, 0, 1]), Joint(JointType.REVOLUTE, [0, 0, 1], link)],
        end=se3.transform(np.eye(3), [0.2, 0, 0]),
    )
    a, b = 0.4, -1.1
    T = chain.forward([a, b])
    expected = [0.3 * np.cos(a) + 0.2 * np.cos(a + b), 0.3 * np.sin(a) + 0.2 * np.sin(a + b), 0]
    np.testing.assert_allclose(T[:3, 3], expected, atol=1e-15)
    np.testing.assert_allclose(T[:3, :3], se3.rotation_about([0, 0, 1], a + b), atol=1e-15)


def test_prismatic_cartesian_finger_moves_by_theta():
    chain = Chain([Joint(JointType.PRISMATIC, axis) for axis in np.eye(3)])
    np.testing.assert_allclose(chain.forward([0.1, -0.2, 0.3])[:3, 3], [0.1, -0.2, 0.3])
    np.testing.assert_allclose(
        chain.jacobian([0.1, -0.2, 0.3]), np.vstack([np.eye(3), np.zeros((3, 3))])
    )


def test_bad_joint_input_is_a_clear_value_error():
    with pytest.raises(ValueError, match="unit vector"):
        Joint(JointType.REVOLUTE, [0, 0, 2])
    with pytest.raises(ValueError, match=r"expected shape \(4, 4\)"):
        Joint(JointType.REVOLUTE, [0, 0, 1], np.eye(3))
    with pytest.raises(ValueError, match="lower <= upper"):
        Joint(JointType.PRISMATIC, [1, 0, 0], lower=1.0, upper=0.0)
    with pytest.raises(ValueError, match="rotation"):
        Joint(JointType.PRISMATIC, [1, 0, 0], np.diag([1.0, 1.0, -1.0, 1.0]))
    chain = Chain([Joint(JointType.PRISMATIC, [1, 0, 0])])
    with pytest.raises(ValueError, match=r"theta: expected shape \(1,\)"):
        chain.forward([0.0, 1.0])


def test_inverse_kinematics_round_trip():
    """Two routes: forward kinematics of a random θ, then Gauss-Newton back to it."""
    rng = np.random.default_rng(8)
    chain = Chain(random_chain_joints(rng, 6, "j"), end=random_transform(rng))
    theta = rng.uniform(-1, 1, 6)
    found, error = chain.inverse_kinematics(chain.forward(theta), theta + rng.normal(size=6) * 0.05)
    assert error < 1e-14
    np.testing.assert_allclose(chain.forward(found), chain.forward(theta), atol=1e-14)
    unreachable = se3.transform(np.eye(3), [10.0, 0, 0])  # far outside a 6 x ~0.1 m arm
    _, error = Chain([Joint(JointType.REVOLUTE, [0, 0, 1])]).inverse_kinematics(unreachable, [0.0])
    assert error > 1.0


def test_one_joint_jacobian_stays_a_matrix():
    J = Chain([Joint(JointType.REVOLUTE, [0, 0, 1])]).jacobian([0.2])
    assert J.shape == (6, 1)


def test_compiled_forward_kinematics_equals_casadi():
    rng = np.random.default_rng(9)
    chain = Chain(
        random_chain_joints(rng, 5, "j"), base=random_transform(rng), end=random_transform(rng)
    )
    theta = rng.uniform(-1, 1, 5)
    T, J = chain.forward_compiled(theta)
    np.testing.assert_allclose(T, chain.forward(theta), atol=1e-15)
    np.testing.assert_allclose(J, chain.jacobian(theta), atol=1e-15)


def test_joint_frames_are_the_partial_products_of_eq6():
    """Two routes: ``frames`` (compiled) against the chains cut after each joint, and its last
    block against the whole chain's forward kinematics."""
    rng = np.random.default_rng(11)
    joints = random_chain_joints(rng, 4, "j")
    base = random_transform(rng)
    chain = Chain(joints, base=base, end=random_transform(rng))
    theta = rng.uniform(-1, 1, 4)
    (frames,) = chain.frames_compiled(theta)
    assert frames.shape == (4, 20)
    np.testing.assert_allclose(frames, chain.frames(theta), atol=1e-15)
    for j in range(4):
        cut = Chain(joints[: j + 1], base=base)
        np.testing.assert_allclose(
            frames[:, 4 * j : 4 * j + 4], cut.forward(theta[: j + 1]), atol=1e-14
        )
    np.testing.assert_allclose(frames[:, 16:], chain.forward(theta), atol=1e-14)
