"""Benchmark: the baton's closure residual plus its Jacobian, one evaluation from Python.

Three implementations in the same run, medians over many calls:

* ``compiled``: ``GraspedSystem.closure_compiled`` (CasADi-generated C through ctypes), the
  path OMPL callbacks and the integrator use;
* ``casadi``: the same ``casadi.Function`` called from Python;
* ``numpy``: a straightforward numpy implementation of the same formulas for this system
  (cylinder Gauss frames, Cartesian fingers, the contact chain of eq. 19, the residual of
  eq. 35 and the Jacobian blocks of eq. 36), the baseline.

Run: ``python benchmarks/bench_closure.py [--calls N]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from timing import median_us

from hyperjump.models.examples import BATON_DEFAULT, baton_configuration_a, baton_system


def numpy_closure(q, r_o, r_f, tip_rotations):
    """Residual (12,) and Jacobian (12, 24) for the baton, in plain numpy (the baseline)."""

    def hat(w):
        return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])

    def gamma2(T):
        Rt = T[:3, :3].T
        out = np.zeros((6, 6))
        out[:3, :3] = Rt
        out[:3, 3:] = -Rt @ hat(T[:3, 3])
        out[3:, 3:] = Rt
        return out

    def inv(T):
        out = np.eye(4)
        out[:3, :3] = T[:3, :3].T
        out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
        return out

    def gauss(r, u, v):  # right-handed cylinder, K = diag(0, 1/r), Q = 0, M = I
        c, s = np.cos(v / r), np.sin(v / r)
        T = np.eye(4)
        T[:3, 0] = (0, 0, 1)
        T[:3, 1] = (-s, -c, 0)
        T[:3, 2] = (c, -s, 0)
        T[:3, 3] = (r * c, -r * s, u)
        return T

    T_e, J_e = [], []
    for i in range(3):
        theta, phi = q[8 * i : 8 * i + 3], q[8 * i + 3 : 8 * i + 8]
        T_PF = np.eye(4)
        T_PF[:3, :3] = tip_rotations[i]
        T_PF[:3, 3] = theta
        T1, T2 = gauss(r_o, *phi[:2]), gauss(r_f, *phi[2:4])
        c, s = np.cos(phi[4]), np.sin(phi[4])
        T_psi = np.array([[c, -s, 0, 0], [-s, -c, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1.0]])
        T_FO = T2 @ T_psi @ inv(T1)
        R_psi = np.array([[c, -s], [-s, -c]])
        K1, K2 = np.diag([0, 1 / r_o]), np.diag([0, 1 / r_f])
        R0 = np.array([[0, 1], [-1, 0]])
        J_tilde = np.zeros((6, 5))
        J_tilde[0:2, 0:2] = -np.eye(2)
        J_tilde[0:2, 2:4] = R_psi
        J_tilde[3:5, 0:2] = R0 @ K1
        J_tilde[3:5, 2:4] = R0 @ R_psi @ K2
        J_tilde[5, 4] = 1
        J_f = np.vstack([tip_rotations[i].T, np.zeros((3, 3))])
        T_e.append(T_PF @ T_FO)
        J_e.append(np.hstack([gamma2(T_FO) @ J_f, gamma2(inv(T1)) @ J_tilde]))
    r = np.zeros(12)
    J = np.zeros((12, 24))
    E1 = inv(T_e[0])
    for i in (1, 2):
        E = E1 @ T_e[i]
        r[6 * (i - 1) : 6 * (i - 1) + 3] = E[:3, 3]
        R = E[:3, :3]
        r[6 * (i - 1) + 3 : 6 * i] = 0.5 * np.array(
            [R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]
        )
        J[6 * (i - 1) : 6 * i, 0:8] = -J_e[0]
        J[6 * (i - 1) : 6 * i, 8 * i : 8 * i + 8] = J_e[i]
    return r, J


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args()
    r_o, r_f, h, _ = BATON_DEFAULT
    system = baton_system(r_o, r_f, h)
    q = baton_configuration_a(system, r_o, r_f)
    q = q + np.random.default_rng(0).normal(size=q.size) * 1e-4  # near, not on, the manifold
    compiled = system.closure_compiled
    function = system._closure_function
    rotations = [f.chain.end[:3, :3] for f in system.fingers]

    r_c, _ = compiled(q)
    r_n, _ = numpy_closure(q, r_o, r_f, rotations)
    q_a = baton_configuration_a(system, r_o, r_f)
    _, J_exact = compiled(q_a)
    _, J_numpy_a = numpy_closure(q_a, r_o, r_f, rotations)
    print(
        f"agreement: residual {np.abs(r_c - r_n).max():.1e}, "
        f"Jacobian on the manifold {np.abs(J_exact - J_numpy_a).max():.1e}"
    )

    t_compiled = median_us(lambda: compiled(q), args.calls)
    t_casadi = median_us(lambda: function(q), max(args.calls // 10, 100))
    t_numpy = median_us(lambda: numpy_closure(q, r_o, r_f, rotations), max(args.calls // 10, 100))
    print("baton closure residual (12) + Jacobian (12x24), median of 7 batches, µs per call:")
    print(f"  compiled C via ctypes : {t_compiled:8.2f}   (compiled: {compiled.is_compiled})")
    print(f"  casadi.Function       : {t_casadi:8.2f}   numpy/casadi   {t_numpy / t_casadi:6.1f}x")
    print(f"  numpy baseline        : {t_numpy:8.2f}   numpy/compiled {t_numpy / t_compiled:6.1f}x")


if __name__ == "__main__":
    main()
