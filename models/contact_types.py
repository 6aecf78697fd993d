"""Contact types and their kinematic physical constraints (paper §3.3.2, eq. 43).

The contact velocity ṽ = [v_x, v_y, v_z, ω_x, ω_y, ω_z] (eq. 25) is the velocity of the object
relative to the fingertip, written in the object contact frame C_co (correction B). Its third
component v_z is zero for every motion that keeps contact: Theorem 2 gives a zero third row
of J~. In eq. 45 the contact velocities are free 6-vectors, so the *contact-maintenance* row
v_z = 0 must be added explicitly for the rank count of correction 6.
"""

from __future__ import annotations

import enum

import numpy as np

#: Index of each component of a contact velocity ṽ = [v_x, v_y, v_z, ω_x, ω_y, ω_z].
VX, VY, VZ, WX, WY, WZ = range(6)


class ContactType(enum.Enum):
    """The contact types of §3.3.2 with the components of ṽ each one forces to zero."""

    POINT_WITH_FRICTION = "point_with_friction"
    SOFT_FINGER = "soft_finger"
    RIGID_CONFORMING = "rigid_conforming"
    ADHESIVE = "adhesive"
    FREE = "free"

    @property
    def constrained_components(self) -> tuple[int, ...]:
        """Indices into ṽ that eq. 43 sets to zero (without the contact-maintenance row)."""
        return _CONSTRAINED[self]


_CONSTRAINED: dict[ContactType, tuple[int, ...]] = {
    ContactType.POINT_WITH_FRICTION: (VX, VY),
    ContactType.SOFT_FINGER: (VX, VY, WZ),
    ContactType.RIGID_CONFORMING: (VX, VY, WX, WY, WZ),
    ContactType.ADHESIVE: (VX, VY, VZ, WX, WY, WZ),
    ContactType.FREE: (),
}


def constraint_rows(contact_type: ContactType, maintain_contact: bool = True) -> np.ndarray:
    """Q~_i of eq. 43: the rows that select the constrained components of ṽ_i.

    Parameters
    ----------
    contact_type
        The contact's type.
    maintain_contact
        Add the row v_z = 0 (contact maintenance) when the type does not already hold it.

    Returns
    -------
    numpy.ndarray, shape (k, 6)
        One unit row per constrained component, in the order v_x, v_y, v_z, ω_x, ω_y, ω_z.
    """
    components = set(contact_type.constrained_components)
    if maintain_contact:
        components.add(VZ)
    return np.eye(6)[sorted(components)]


def virtual_joint_basis(contact_type: ContactType) -> np.ndarray:
    """The instantaneous virtual joints of §3.3.2 (the basis ṽ_ci1..ṽ_cik of eq. 46).

    A basis of the contact velocities that satisfy eq. 43 *and* keep contact (v_z = 0):
    the unit vectors of the unconstrained components of ṽ, in increasing order.
    Point contact with friction gives [e4, e5, e6] (ω_x, ω_y, ω_z, correction 16), a soft
    finger [e4, e5] (eq. 48).

    Returns
    -------
    numpy.ndarray, shape (6, k)
        Columns are the virtual joints; k = 6 - rows of ``constraint_rows(contact_type)``.
    """
    constrained = set(constraint_rows(contact_type).argmax(axis=1).tolist())
    free = [i for i in range(6) if i not in constrained]
    return np.eye(6)[:, free]
