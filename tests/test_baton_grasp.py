"""The baton grasp through the kinematics core: configuration b of eqs. 69-71 and form closure.

Configuration b is built from the paper's numbers alone: the object turned by -π/3 about palm y
(correction 9), the contact coordinates of eqs. 69-71 and ψ unchanged (ψ̇ = 0, eq. 59). The
Cartesian fingertips cannot rotate, so the chain closes only if eqs. 69-71 are right
(``tests/paper.py`` builds b, d and f). The phase a→b between them, at the constant rate of
eqs. 60-62, closes at every instant with the joint velocities of eqs. 66-68.
"""

import numpy as np
import pytest

from hyperjump.models import se3
from hyperjump.models.contact_types import ContactType
from hyperjump.models.examples import (
    BATON_DEFAULT,
    BATON_SECOND,
    baton_configuration_a,
    baton_system,
)
from hyperjump.models.form_closure import WrenchModel, force_closure
from tests.paper import configuration_b, configuration_d, configuration_f, configuration_from_paper

PI = np.pi

#: Coulomb friction and torsional friction (m) assumed for the baton's contacts.
MU = 0.5
TORSIONAL_MU = 1e-3


def object_contact_frames(system, q, fingers):
    """C_co_i in the object frame, (len(fingers), 4, 4)."""
    T_OP = se3.inverse(system.object_pose(q))
    return np.array([T_OP @ system.contact_frame(q, i) for i in fingers])


@pytest.fixture(params=[BATON_DEFAULT, BATON_SECOND], ids=["paper", "second"])
def baton(request):
    r_o, r_f, h, _ = request.param
    system = baton_system(r_o, r_f, h)
    q_a = baton_configuration_a(system, r_o, r_f)
    return system, q_a, configuration_b(system, q_a, r_o, r_f), r_o


@pytest.mark.parametrize("build", [configuration_b, configuration_d, configuration_f])
def test_configurations_b_d_f_from_the_printed_contacts_close_the_chain(baton, build):
    system, q_a, _, r_o = baton
    r_f = system.fingers[0].tip.radius
    q = build(system, q_a, r_o, r_f)
    assert np.abs(system.closure_residual(q)).max() < 1e-15


def test_three_point_contacts_are_force_closure_at_a_and_b(baton):
    system, q_a, q_b, r_o = baton
    for q in (q_a, q_b):
        result = force_closure(
            object_contact_frames(system, q, [0, 1, 2]),
            WrenchModel.of([ContactType.POINT_WITH_FRICTION] * 3, MU, characteristic_length=r_o),
        )
        assert result.is_closure, result


@pytest.mark.parametrize(
    ("build", "holding"),
    [(configuration_b, [0, 1]), (configuration_d, [1, 2]), (configuration_f, [0, 2])],
    ids=["b: finger 3 jumps", "d: finger 1 jumps", "f: finger 2 jumps"],
)
def test_two_soft_fingers_hold_the_baton_during_each_jump(baton, build, holding):
    """§3.5: while one finger jumps the other two hold; soft contacts with torsional friction
    are force closure, point contacts are not (the torque about the line through them), and
    the object is immobilised: rank 12 with the v_z rows (corrections 6 and 16)."""
    system, q_a, _, r_o = baton
    q = build(system, q_a, r_o, system.fingers[0].tip.radius)
    frames = object_contact_frames(system, q, holding)
    soft = force_closure(
        frames,
        WrenchModel.of([ContactType.SOFT_FINGER] * 2, MU, TORSIONAL_MU, characteristic_length=r_o),
    )
    point = force_closure(
        frames, WrenchModel.of([ContactType.POINT_WITH_FRICTION] * 2, MU, characteristic_length=r_o)
    )
    assert soft.is_closure
    assert not point.is_closure
    held = system.subsystem(holding, ContactType.SOFT_FINGER)
    rank = held.kinematic_determination(system.restrict(q, holding))
    assert (rank.rank, rank.determined) == (12, True)


def phase_ab_configuration(system, q_a, r_o, r_f, w0, t):
    """q(t) on the constant-rate phase a→b: eqs. 60-62, ψ of eq. 56, θ from closure."""
    s = t * r_f * w0
    contacts = [
        ((-PI * r_f / 6 + s, r_o * PI), (0, -PI * r_f / 6 + s)),  # eq. 60
        ((PI * r_f / 2 - s, 0), (0, -PI * r_f / 2 + s)),  # eq. 61
        ((-PI * r_f / 6 - s, 0), (0, PI * r_f / 6 + s)),  # eq. 62
    ]
    return configuration_from_paper(system, q_a, -w0 * t, contacts, (-PI / 2, PI / 2, PI / 2))


def phase_ab_theta_dot(r_o, r_f, w0, t):
    """θ̇(t) of eqs. 66-68, in the order of θ in q (fingers 1-3, joints x, y, z)."""
    c, s = np.cos(w0 * t), np.sin(w0 * t)
    a1, a2, a3 = (
        PI * r_f / 6 - t * r_f * w0,
        -PI * r_f / 2 + t * r_f * w0,
        PI * r_f / 6 + t * r_f * w0,
    )
    return np.array(
        [
            -r_o * w0 * c + w0 * a1 * s, 0, -r_o * w0 * s - w0 * a1 * c,  # eq. 66
            r_o * w0 * c + w0 * a2 * s, 0, r_o * w0 * s - w0 * a2 * c,  # eq. 67
            r_o * w0 * c + w0 * a3 * s, 0, r_o * w0 * s - w0 * a3 * c,  # eq. 68
        ]
    )  # fmt: skip


@pytest.mark.parametrize("params", [BATON_DEFAULT, BATON_SECOND], ids=["paper", "second"])
def test_the_phase_a_to_b_closes_and_matches_eqs_66_to_68(params):
    """Phase a→b at the constant rate ω0 for π/(3 ω0): closure along eqs. 60-62, ending at
    (b), and θ̇ of eqs. 66-68 against central differences of θ(t) (step 1e-6 s, tolerance
    1e-9 m/s)."""
    r_o, r_f, h, w0 = params
    system = baton_system(r_o, r_f, h)
    q_a = baton_configuration_a(system, r_o, r_f)
    T = PI / (3 * w0)
    theta_index = system.theta_index
    q_end = phase_ab_configuration(system, q_a, r_o, r_f, w0, T)
    assert np.abs(q_end - configuration_b(system, q_a, r_o, r_f)).max() < 1e-15
    for t in (0.1 * T, 0.6 * T):
        q = phase_ab_configuration(system, q_a, r_o, r_f, w0, t)
        assert np.abs(system.closure_residual(q)).max() < 1e-15
        ahead = phase_ab_configuration(system, q_a, r_o, r_f, w0, t + 1e-6)
        behind = phase_ab_configuration(system, q_a, r_o, r_f, w0, t - 1e-6)
        fd = (ahead - behind) / 2e-6
        np.testing.assert_allclose(fd[theta_index], phase_ab_theta_dot(r_o, r_f, w0, t), atol=1e-9)
