"""Velocity control (eqs. 45, 50): the object follows its path while every finger rolls, to the
first generalized-joint-limit event."""
