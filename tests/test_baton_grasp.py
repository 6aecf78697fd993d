"""The baton grasp through the kinematics core: configuration b of eqs. 69-71 and form closure.

Configuration b is built from the paper's numbers alone: the object turned by -π/3 about palm y
(ERRATA item 9), the contact coordinates of eqs. 69-71 and ψ unchanged (ψ̇ = 0, eq. 59). The
Cartesian fingertips cannot rotate, so the chain closes only if eqs. 69-71 are right.
"""

import numpy as np
import pytest

from models import se3
from models.contact import contact_transform
from models.contact_types import ContactType
from models.examples import (
    BATON_DEFAULT,
    BATON_SECOND,
    PI,
    baton_configuration_a,
    baton_system,
)
from models.form_closure import force_closure

#: Coulomb friction and torsional friction (m) assumed for the baton's contacts.
MU = 0.5
TORSIONAL_MU = 1e-3


def configuration_b(system, q_a, r_o, r_f):
    """q at b: object turned by -π/3 about palm y, contacts at eqs. 69-71, θ from closure."""
    T_PO = se3.transform(se3.rotation_about([0, 1, 0], -PI / 3), np.zeros(3)) @ system.object_pose(
        q_a
    )
    u = [
        ((PI * r_f / 6, r_o * PI), (0, PI * r_f / 6)),  # eq. 69
        ((PI * r_f / 6, 0), (0, -PI * r_f / 6)),  # eq. 70
        ((-PI * r_f / 2, 0), (0, PI * r_f / 2)),  # eq. 71
    ]
    thetas, phis = [], []
    for i, (u_o, u_f) in enumerate(u):
        psi = q_a[system.phi_slice(i)][4]
        phi = np.r_[u_o, u_f, psi]
        finger = system.fingers[i]
        T_PF = T_PO @ se3.inverse(contact_transform(system.object_surface, finger.tip, phi))
        np.testing.assert_allclose(T_PF[:3, :3], finger.chain.end[:3, :3], atol=1e-14)
        thetas.append(T_PF[:3, 3])
        phis.append(phi)
    return system.join(thetas, phis)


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


def test_configuration_b_from_eqs_69_71_closes_the_chain(baton):
    system, _, q_b, _ = baton
    assert np.abs(system.closure_residual(q_b)).max() < 1e-15


def test_three_point_contacts_are_force_closure_at_a_and_b(baton):
    system, q_a, q_b, r_o = baton
    for q in (q_a, q_b):
        result = force_closure(
            object_contact_frames(system, q, [0, 1, 2]),
            [ContactType.POINT_WITH_FRICTION] * 3,
            MU,
            characteristic_length=r_o,
        )
        assert result.is_closure, result


def test_two_soft_fingers_hold_the_baton_during_the_jump_at_b(baton):
    """§3.5: fingers 1 and 2 hold while finger 3 jumps; soft contacts with torsional friction
    are force closure, point contacts are not (the torque about the line through them)."""
    system, _, q_b, r_o = baton
    frames = object_contact_frames(system, q_b, [0, 1])
    soft = force_closure(
        frames, [ContactType.SOFT_FINGER] * 2, MU, TORSIONAL_MU, characteristic_length=r_o
    )
    point = force_closure(
        frames, [ContactType.POINT_WITH_FRICTION] * 2, MU, characteristic_length=r_o
    )
    assert soft.is_closure
    assert not point.is_closure
    holding = system.subsystem([0, 1], ContactType.SOFT_FINGER)
    rank = holding.kinematic_determination(system.restrict(q_b, [0, 1]))
    assert (rank.rank, rank.determined) == (12, True)  # ERRATA item 16: the object is immobilised
