"""Benchmark: smoothing one baton segment (phase a→b of §3.5) with ``planner.timing.smooth``.

In one run:

* NLP construction time (once per system and node count) and the IPOPT solve (median of
  ``--repeats`` solves of the cached NLP, cold start from the constant-rate path), with the
  exact Hessian and with L-BFGS (``hessian="limited-memory"``), plus a warm start;
* the same NLP (same variables, scaling, constraints and objective, CasADi-evaluated
  functions and Jacobians) with ``scipy.optimize.minimize(method="SLSQP")`` as the
  baseline, the fixed variables eliminated;
* CasADi code generation: the small per-node functions compiled to C (``jit``) inside the
  MX graph (no expansion), against the expanded SX graph. Whole-NLP JIT is not tried
  (``notes/libraries.md``: 82 s to compile for no gain).

Run: ``python benchmarks/bench_smooth.py [--nodes 50] [--repeats 5] [--slsqp-nodes 50]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import casadi as ca
import numpy as np
import scipy.optimize

from hyperjump.models.examples import BATON_DEFAULT, PI, baton_configuration_a, baton_system
from hyperjump.planner.timing.smooth import SegmentLimits, SegmentSmoother
from tests.test_baton_grasp import configuration_from_paper


def exact_phase(system, q_a, r_o, r_f, w0, times):
    """q(t) of the constant-rate phase a→b: eqs. 60-62, ψ of eq. 56, θ from closure."""
    out = []
    for t in times:
        s = t * r_f * w0
        contacts = [
            ((-PI * r_f / 6 + s, r_o * PI), (0, -PI * r_f / 6 + s)),
            ((PI * r_f / 2 - s, 0), (0, -PI * r_f / 2 + s)),
            ((-PI * r_f / 6 - s, 0), (0, PI * r_f / 6 + s)),
        ]
        psis = (-PI / 2, PI / 2, PI / 2)
        out.append(configuration_from_paper(system, q_a, -w0 * t, contacts, psis))
    return np.array(out)


def problem(n_nodes):
    r_o, r_f, h, w0 = BATON_DEFAULT
    system = baton_system(r_o, r_f, h)
    q_a = baton_configuration_a(system, r_o, r_f)
    times = np.linspace(0, PI / (3 * w0), n_nodes)
    half = PI * r_f / 2
    limits = SegmentLimits(
        fingertip_patches={f.name: ((-r_f, r_f), (-half, half)) for f in system.fingers}
    )
    return system, times, exact_phase(system, q_a, r_o, r_f, w0, times), limits


def time_ipopt(smoother, times, q, limits, repeats):
    results = [smoother.solve(times, q, limits=limits) for _ in range(repeats)]
    r = results[-1]
    warm = [smoother.solve(times, q, limits=limits, warm_start=r) for _ in range(repeats)]
    return (
        statistics.median(x.solve_time for x in results),
        r,
        statistics.median(x.solve_time for x in warm),
        warm[-1],
    )


def slsqp(smoother, args, max_time_iterations):
    """SLSQP on the smoother's NLP (the last call's arguments), fixed variables eliminated."""
    nlp = smoother._nlp
    x, p = nlp["x"], nlp["p"]
    f = ca.Function("f", [x, p], [nlp["f"], ca.gradient(nlp["f"], x)])
    g = ca.Function("g", [x, p], [nlp["g"], ca.jacobian(nlp["g"], x)])
    f, g = f.expand(), g.expand()
    lbx, ubx = np.asarray(args["lbx"], float), np.asarray(args["ubx"], float)
    x0 = np.asarray(args["x0"], float)
    pv = np.asarray(args["p"], float)
    free = lbx < ubx
    full = x0.copy()

    def expand(z):
        full[free] = z
        return full

    def fun(z):
        value, grad = f(expand(z), pv)
        return float(value), np.asarray(grad).ravel()[free]

    def cons(z):
        return np.asarray(g(expand(z), pv)[0]).ravel()

    def cons_jac(z):
        return np.asarray(ca.densify(g(expand(z), pv)[1]))[:, free]

    bounds = list(zip(lbx[free], ubx[free], strict=True))
    bounds = [(None if np.isinf(a) else a, None if np.isinf(b) else b) for a, b in bounds]
    t0 = time.perf_counter()
    res = scipy.optimize.minimize(
        fun,
        x0[free],
        jac=True,
        method="SLSQP",
        bounds=bounds,
        constraints=[{"type": "eq", "fun": cons, "jac": cons_jac}],
        options={"maxiter": max_time_iterations, "ftol": 1e-12},
    )
    elapsed = time.perf_counter() - t0
    viol = float(np.abs(cons(res.x)).max())
    return elapsed, res, viol


def jit_variant(system, n_nodes, times, q, limits, repeats):
    """Small per-node functions compiled to C (CasADi jit), the NLP kept as an MX graph."""
    smoother = SegmentSmoother(system, n_nodes, expand=False)
    jit = {"jit": True, "compiler": "shell", "jit_options": {"flags": ["-O2"]}}
    t0 = time.perf_counter()
    for name in ("f_closure", "f_closure_rate", "f_phys"):
        fn = getattr(smoother, name)
        setattr(
            smoother,
            name,
            ca.Function(fn.name(), fn.sx_in(), fn.call(fn.sx_in()), jit),
        )
    smoother._build_nlp(300, {})
    build = time.perf_counter() - t0
    mx = SegmentSmoother(system, n_nodes, expand=False)
    t_mx = statistics.median(mx.solve(times, q, limits=limits).solve_time for _ in range(repeats))
    t_jit = statistics.median(
        smoother.solve(times, q, limits=limits).solve_time for _ in range(repeats)
    )
    return mx.build_time, t_mx, build, t_jit


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--slsqp-nodes", type=int, nargs="*", default=[10])
    parser.add_argument("--slsqp-maxiter", type=int, default=100)
    parser.add_argument("--skip-jit", action="store_true")
    args = parser.parse_args(argv)
    system, times, q, limits = problem(args.nodes)
    print(f"baton phase a->b, {args.nodes} nodes, n_q = {system.n_q}")
    for hessian in ("exact", "limited-memory"):
        smoother = SegmentSmoother(system, args.nodes, hessian=hessian)
        cold, r, warm, rw = time_ipopt(smoother, times, q, limits, args.repeats)
        print(
            f"IPOPT {hessian:15s} build {smoother.build_time:6.2f} s | solve median {cold:.3f} s, "
            f"{r.iterations} it, {r.ipopt_status} | warm {warm:.3f} s, {rw.iterations} it | "
            f"cost {r.cost:.6e} | node closure {r.node_closure_residual:.1e}, fine closure "
            f"{r.max_closure_residual:.1e}, fine eq45 {r.max_eq45_residual:.1e}"
        )
    if not args.skip_jit:
        b_mx, t_mx, b_jit, t_jit = jit_variant(system, args.nodes, times, q, limits, args.repeats)
        print(
            f"MX graph (no expand)    build {b_mx:6.2f} s | solve median {t_mx:.3f} s\n"
            f"MX + jit node functions build {b_jit:6.2f} s | solve median {t_jit:.3f} s"
        )
    for n in args.slsqp_nodes:
        system, times, q, limits = problem(n)
        smoother = SegmentSmoother(system, n)
        ref = smoother.solve(times, q, limits=limits)
        elapsed, res, viol = slsqp(smoother, smoother.last_arguments, args.slsqp_maxiter)
        print(
            f"{n:3d} nodes: IPOPT {ref.solve_time:.3f} s ({ref.iterations} it, normalised cost "
            f"{float(smoother.solver.stats()['iterations']['obj'][-1]):.9f}) | SLSQP "
            f"{elapsed:.2f} s ({res.nit} it, {res.message!r}, normalised cost {res.fun:.9f}, "
            f"max |g| {viol:.1e})"
        )


if __name__ == "__main__":
    main()
