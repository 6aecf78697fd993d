"""Every numerical tolerance of hyperjump, with its meaning and unit. Nothing else names one."""

#: A configuration closes the chain (eq. 35) when every entry of the closure residual is at
#: most this: metres for the translational part, radians (sin of the angle) for the rotational.
CLOSURE_TOL = 1e-9

#: A parametrisation is orthogonal (Definition 2) when |cos(angle(f_u, f_v))| is at most
#: this at every sampled point. Dimensionless.
ORTHOGONALITY_TOL = 1e-9

#: A parametrisation is degenerate where |f_u| or |f_v| falls below this. Metres per unit
#: of the coordinate.
DEGENERACY_TOL = 1e-12

#: A singular value counts towards the rank when it exceeds this times the largest singular
#: value of the matrix (relative, dimensionless). Used for the eq. 45 and eq. 50 rank tests.
RANK_RTOL = 1e-9

#: Newton iterations that project a configuration onto the closure manifold stop when the
#: residual's largest entry is below this (m or rad).
PROJECTION_TOL = 1e-12

#: Rotation matrices (joint origins, base poses) must satisfy |R^T R - I| below this.
ROTATION_TOL = 1e-9
