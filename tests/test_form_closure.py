"""Frictional form closure (models/form_closure.py): known answers, properties, two routes."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hyperjump.models import form_closure as fc
from hyperjump.models.contact_types import ContactType
from hyperjump.models.form_closure import (
    MARGIN_TOL,
    WrenchModel,
    force_closure,
    lp_closure,
    min_norm_point,
    primitive_wrenches,
    wrench_closure,
)

PWF = ContactType.POINT_WITH_FRICTION
SOFT = ContactType.SOFT_FINGER
RADIUS = 0.02  # m, test sphere
R_O, R_F = 0.01, 0.008  # m, baton object and fingertip radii (paper §3.5)


def sphere_frame(direction: np.ndarray, radius: float = RADIUS) -> np.ndarray:
    """Contact frame on a sphere at the object origin: origin on the surface, z outward."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = radius * z
    return T


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def cylinder_frame(u: float, v: float, r: float = R_O) -> np.ndarray:
    """Gauss frame of f(u, v) = (r cos(v/r), -r sin(v/r), u) (correction 8), object body frame."""
    c, s = np.cos(v / r), np.sin(v / r)
    T = np.eye(4)
    T[:3, 0] = [0.0, 0.0, 1.0]  # f_u: axial
    T[:3, 1] = [-s, -c, 0.0]  # f_v / |f_v|
    T[:3, 2] = [c, -s, 0.0]  # outward normal = x × y
    T[:3, 3] = [r * c, -r * s, u]
    return T


def great_circle(n: int) -> np.ndarray:
    angles = 2 * np.pi * np.arange(n) / n
    return np.array([sphere_frame([np.cos(a), np.sin(a), 0.0]) for a in angles])


ANTIPODAL = np.array([sphere_frame([1.0, 0, 0]), sphere_frame([-1.0, 0, 0])])


# --- known answers on a sphere -------------------------------------------------------------


def test_antipodal_point_contacts_are_not_closure():
    res = force_closure(ANTIPODAL, WrenchModel.of([PWF, PWF], 0.5, characteristic_length=RADIUS))
    assert not res.is_closure
    assert res.rank == 5  # the torque about the line through the contacts is free
    assert res.margin <= MARGIN_TOL


def test_antipodal_soft_fingers_are_closure():
    res = force_closure(
        ANTIPODAL, WrenchModel.of([SOFT, SOFT], 0.5, 0.002, characteristic_length=RADIUS)
    )
    assert res.is_closure
    assert res.margin > 1e-3


def test_soft_fingers_without_torsion_are_not_closure():
    res = force_closure(
        ANTIPODAL, WrenchModel.of([SOFT, SOFT], 0.5, 0.0, characteristic_length=RADIUS)
    )
    assert not res.is_closure


def test_three_contacts_120_degrees_are_closure():
    res = force_closure(
        great_circle(3), WrenchModel.of([PWF] * 3, 0.5, characteristic_length=RADIUS)
    )
    assert res.is_closure
    assert res.rank == 6


def test_frictionless_hemisphere_is_not_closure():
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(5, 3))
    dirs[:, 2] = np.abs(dirs[:, 2]) + 0.1  # all on the open upper hemisphere
    T = np.array([sphere_frame(d) for d in dirs])
    res = force_closure(T, WrenchModel.of([PWF] * 5, 0.0, characteristic_length=RADIUS))
    assert not res.is_closure
    assert res.margin < -1e-3  # every push has a downward component: the origin is outside


def test_single_adhesive_contact_is_closure_with_cross_polytope_margin():
    res = force_closure(
        ANTIPODAL[:1], WrenchModel.of([ContactType.ADHESIVE], 0.0, characteristic_length=RADIUS)
    )
    assert res.is_closure
    assert res.margin == pytest.approx(1 / np.sqrt(6), abs=1e-12)


def test_single_point_contact_margin_is_minus_one():
    # All primitives share the unit normal force and are symmetric about it: distance 1 N/N.
    res = force_closure(ANTIPODAL[:1], WrenchModel.of([PWF], 0.5, characteristic_length=RADIUS))
    assert not res.is_closure
    assert res.margin == pytest.approx(-1.0, abs=1e-12)


def test_frictionless_contact_gives_the_normal_only():
    W = primitive_wrenches(
        ANTIPODAL[:1], WrenchModel.of([ContactType.FREE], 0.7, characteristic_length=RADIUS)
    )
    np.testing.assert_allclose(W, [[-1], [0], [0], [0], [0], [0]], atol=1e-15)


def test_primitive_counts_and_unit_normal_force():
    T = great_circle(4)
    types = [PWF, SOFT, ContactType.RIGID_CONFORMING, ContactType.ADHESIVE]
    W = primitive_wrenches(
        T, WrenchModel.of(types, 0.4, 0.001, n_edges=6, characteristic_length=RADIUS)
    )
    assert W.shape == (6, 6 + 12 + 48 + 12)
    counts = [6, 12, 48]
    normals = np.repeat(T[:3, :3, 2], counts, axis=0)  # outward normals, one row per column
    f_n = -np.einsum("ij,ji->i", normals, W[:3, : sum(counts)])
    np.testing.assert_allclose(f_n, 1.0, atol=1e-14)


def test_one_friction_model_for_all_contacts_gives_each_contacts_own_wrenches():
    """Two routes: every contact at once (one friction model for all) and one contact at a
    time, stacked; and a mixed grasp's columns are its contacts' own, in contact order."""
    rng = np.random.default_rng(21)
    T = random_grasp(rng, 4)
    for ctype in (PWF, SOFT, ContactType.RIGID_CONFORMING):
        model = WrenchModel.of([ctype] * 4, 0.6, 0.002, n_edges=5, characteristic_length=RADIUS)
        single = WrenchModel.of([ctype], 0.6, 0.002, n_edges=5, characteristic_length=RADIUS)
        each = np.hstack([single.wrenches(T[i : i + 1]) for i in range(4)])
        np.testing.assert_allclose(model.wrenches(T), each, rtol=0, atol=1e-15)
    types = [PWF, ContactType.ADHESIVE, SOFT, PWF]
    mixed = WrenchModel.of(types, 0.6, 0.002, n_edges=5, characteristic_length=RADIUS)
    parts = [
        WrenchModel.of([t], 0.6, 0.002, n_edges=5, characteristic_length=RADIUS).wrenches(
            T[i : i + 1]
        )
        for i, t in enumerate(types)
    ]
    np.testing.assert_allclose(mixed.wrenches(T), np.hstack(parts), rtol=0, atol=1e-15)
    W = primitive_wrenches(
        T, WrenchModel.of(types, 0.6, 0.002, n_edges=5, characteristic_length=RADIUS)
    )
    np.testing.assert_array_equal(W, mixed.wrenches(T))
    with pytest.raises(ValueError, match=r"T_contacts of shape \(4, 4, 4\)"):
        mixed.wrenches(T[:3])


# --- properties ---------------------------------------------------------------------------


def random_grasp(rng: np.random.Generator, m: int) -> np.ndarray:
    return np.array([sphere_frame(rng.normal(size=3)) for _ in range(m)])


def test_margin_is_invariant_to_contact_order():
    rng = np.random.default_rng(11)
    T = random_grasp(rng, 4)
    types = [PWF, SOFT, PWF, SOFT]
    mus = np.array([0.3, 0.5, 0.7, 0.4])
    ref = force_closure(T, WrenchModel.of(types, mus, 0.001, characteristic_length=RADIUS))
    for _ in range(5):
        perm = rng.permutation(4)
        res = force_closure(
            T[perm],
            WrenchModel.of(
                [types[i] for i in perm], mus[perm], 0.001, characteristic_length=RADIUS
            ),
        )
        assert res.margin == pytest.approx(ref.margin, abs=1e-12)
        assert res.is_closure == ref.is_closure


def test_margin_is_invariant_to_rotation_about_the_object_origin():
    rng = np.random.default_rng(12)
    for m in (2, 3, 4):
        T = random_grasp(rng, m)
        ref = force_closure(T, WrenchModel.of([PWF] * m, 0.5, characteristic_length=RADIUS))
        G = np.eye(4)
        G[:3, :3] = random_rotation(rng)
        res = force_closure(G @ T, WrenchModel.of([PWF] * m, 0.5, characteristic_length=RADIUS))
        assert res.margin == pytest.approx(ref.margin, abs=1e-10)


def test_margin_grows_with_friction():
    for T in (great_circle(3), ANTIPODAL, great_circle(3)[:2]):
        margins = [
            force_closure(
                T, WrenchModel.of([PWF] * len(T), mu, characteristic_length=RADIUS)
            ).margin
            for mu in (0.0, 0.1, 0.3, 0.5, 0.8, 1.2)
        ]
        assert np.all(np.diff(margins) >= -1e-12), margins


def test_margin_crosses_zero_for_three_contacts_when_friction_vanishes():
    margins = [
        force_closure(
            great_circle(3), WrenchModel.of([PWF] * 3, mu, characteristic_length=RADIUS)
        ).margin
        for mu in (0.0, 0.05, 0.5)
    ]
    assert margins[0] <= 0.0 < margins[1] < margins[2]


def test_doubling_edges_never_loses_closure():
    rng = np.random.default_rng(21)
    for _ in range(60):
        m = int(rng.integers(2, 5))
        T = random_grasp(rng, m)
        mu = float(rng.uniform(0.1, 1.0))
        results = [
            force_closure(T, WrenchModel.of([PWF] * m, mu, n_edges=n, characteristic_length=RADIUS))
            for n in (4, 8, 16)
        ]
        for coarse, fine in itertools.pairwise(results):
            assert fine.margin >= coarse.margin - 1e-12
            assert fine.is_closure or not coarse.is_closure


@pytest.mark.slow
def test_three_routes_agree_on_random_grasps():
    rng = np.random.default_rng(2024)
    n_closure = 0
    for _ in range(200):
        m = int(rng.integers(2, 5))
        T = random_grasp(rng, m)
        types = list(rng.choice([PWF, SOFT], size=m))
        W = primitive_wrenches(
            T,
            WrenchModel.of(
                types, float(rng.uniform(0.05, 0.8)), 0.002, n_edges=4, characteristic_length=RADIUS
            ),
        )
        support = wrench_closure(W, method="support")
        hull = wrench_closure(W, method="hull")
        assert support.is_closure == hull.is_closure == lp_closure(W)
        assert support.margin == pytest.approx(hull.margin, abs=1e-9)
        n_closure += support.is_closure
    assert 20 < n_closure < 180  # both outcomes are exercised


@pytest.mark.slow
def test_a_bound_above_a_value_decides_as_the_exact_margin_does():
    """``above``: the search may stop at a subset's margin, a lower bound of the exact one
    that exceeds ``above``; otherwise the margin is the exact one. Either way the decision
    margin > above is the exact margin's (200 random grasps, thresholds around their margins)."""
    rng = np.random.default_rng(77)
    bounded = 0
    for _ in range(200):
        m = int(rng.integers(2, 6))
        T = random_grasp(rng, m)
        types = list(rng.choice([PWF, SOFT], size=m))
        W = primitive_wrenches(
            T,
            WrenchModel.of(
                types, float(rng.uniform(0.05, 0.8)), 0.002, n_edges=8, characteristic_length=RADIUS
            ),
        )
        exact = wrench_closure(W)
        above = exact.margin + float(rng.uniform(-0.1, 0.05))
        result = wrench_closure(W, above=above)
        assert (result.margin > above) == (exact.margin > above)
        assert result.is_closure == exact.is_closure
        if result.method == "bound":
            bounded += 1
            assert above < result.margin <= exact.margin + 1e-12
        else:
            assert result.margin == pytest.approx(exact.margin, abs=1e-12)
    assert bounded > 20  # the bound is exercised


def test_min_norm_point_against_projection_on_a_segment():
    rng = np.random.default_rng(5)
    for _ in range(20):
        a, b = rng.normal(size=6), rng.normal(size=6)
        t = np.clip(-a @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        x, d = min_norm_point(np.column_stack([a, b]))
        np.testing.assert_allclose(x, a + t * (b - a), atol=1e-12)
        assert d == pytest.approx(np.linalg.norm(a + t * (b - a)), abs=1e-12)


def test_warm_start_gives_the_same_margin():
    T = great_circle(3)
    first = force_closure(T, WrenchModel.of([PWF] * 3, 0.5, characteristic_length=RADIUS))
    again = force_closure(
        T, WrenchModel.of([PWF] * 3, 0.5, characteristic_length=RADIUS), hint=first.support
    )
    assert again.margin == pytest.approx(first.margin, abs=1e-12)


# --- input validation ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mu": -0.1}, "mu"),
        ({"mu": [0.5, 0.5]}, "mu"),
        ({"torsional_mu": np.nan}, "torsional_mu"),
        ({"bending_length": -0.001}, "bending_length"),
        ({"n_edges": 2}, "n_edges"),
        ({"characteristic_length": 0.0}, "characteristic_length"),
        ({"contact_types": ["point"] * 3}, "ContactType"),
    ],
)
def test_bad_friction_raises(kwargs, message):
    args = {"contact_types": [PWF] * 3, "mu": 0.5, "characteristic_length": RADIUS}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        WrenchModel.of(**args)


@pytest.mark.parametrize(
    ("T", "message"),
    [(np.eye(4)[None, :3], "shape"), (great_circle(2), r"T_contacts of shape \(3, 4, 4\)")],
    ids=["not 4x4", "2 frames for 3 contacts"],
)
def test_bad_frames_raise(T, message):
    with pytest.raises(ValueError, match=message):
        force_closure(T, WrenchModel.of([PWF] * 3, 0.5, characteristic_length=RADIUS))


def test_non_rotation_frame_raises():
    T = great_circle(3)
    T[1, :3, :3] *= 2.0
    with pytest.raises(ValueError, match="rotation"):
        force_closure(T, WrenchModel.of([PWF] * 3, 0.5, characteristic_length=RADIUS))


# --- the baton (paper §3.5, corrections of section D) ----------------------------------


def baton_frames(t_omega: float) -> np.ndarray:
    """Contacts of phase a -> b at object angle ω0 t (eqs. 60-62), object body frame."""
    s = R_F * t_omega
    return np.array(
        [
            cylinder_frame(-np.pi * R_F / 6 + s, np.pi * R_O),  # finger 1, from below
            cylinder_frame(np.pi * R_F / 2 - s, 0.0),  # finger 2, from above
            cylinder_frame(-np.pi * R_F / 6 - s, 0.0),  # finger 3, from above
        ]
    )


def test_baton_frames_match_the_palm_reconstruction():
    # Object body x = palm -z, y = palm y, z = palm x (correction 9); object at palm origin.
    R_PO = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    T = baton_frames(0.0)
    p_palm = (R_PO @ T[:, :3, 3].T).T
    np.testing.assert_allclose(
        p_palm,
        [[-np.pi * R_F / 6, 0, R_O], [np.pi * R_F / 2, 0, -R_O], [-np.pi * R_F / 6, 0, -R_O]],
        atol=1e-15,
    )
    # Fingertip outward normals at the contacts (fingertip centre -> contact) are minus the
    # object normals: finger 1 (below, z down) touches with its -z side.
    n_palm = (R_PO @ T[:, :3, 2].T).T
    np.testing.assert_allclose(n_palm, [[0, 0, 1], [0, 0, -1], [0, 0, -1]], atol=1e-15)


@pytest.mark.parametrize("t_omega", np.linspace(0.0, np.pi / 3, 7))
def test_baton_three_point_contacts_are_closure_along_phase_a_to_b(t_omega):
    res = force_closure(
        baton_frames(t_omega), WrenchModel.of([PWF] * 3, 0.5, characteristic_length=R_O)
    )
    assert res.is_closure
    assert res.margin > 0.05


def test_baton_two_soft_fingers_at_b_are_closure():
    # At configuration b (eqs. 69-70) contacts 1 and 2 are at the same axial coordinate
    # pi r_f / 6 on opposite sides (v = pi r_o and v = 0): diametrically opposite.
    T = baton_frames(np.pi / 3)[:2]
    np.testing.assert_allclose(T[0, :3, 3], -T[1, :3, 3] + [0, 0, 2 * np.pi * R_F / 6], atol=1e-15)
    soft = force_closure(T, WrenchModel.of([SOFT, SOFT], 0.5, 0.001, characteristic_length=R_O))
    assert soft.is_closure
    point = force_closure(T, WrenchModel.of([PWF, PWF], 0.5, characteristic_length=R_O))
    assert not point.is_closure
    assert point.rank == 5


def test_baton_loses_closure_when_contact_1_leaves_the_span_of_2_and_3():
    # Continuing past b, the bottom contact moves outside the axial interval of the top ones;
    # with mu = 0.5 closure is lost within a further -pi/3 (paper: "soon").
    margins = [
        force_closure(
            baton_frames(x), WrenchModel.of([PWF] * 3, 0.5, characteristic_length=R_O)
        ).margin
        for x in np.linspace(np.pi / 3, 2 * np.pi / 3, 31)
    ]
    assert margins[0] > 0.0 > margins[-1]


# --- the compiled support search (models/support_search.c) ---------------------------------


def _needs_compiled_search():
    if fc._compiled_search() is None:
        pytest.skip("no C compiler: the compiled support search is not built")


def random_wrench_sets(seed: int, count: int):
    """Primitive wrenches of random grasps: 2-4 point or soft contacts, 4-8 edges (16 for
    up to 3 contacts: the full hulls to compare with stay small)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        m = int(rng.integers(2, 5))
        types = list(rng.choice([PWF, SOFT], size=m))
        yield primitive_wrenches(
            random_grasp(rng, m),
            WrenchModel.of(
                types,
                float(rng.uniform(0.05, 1.0)),
                0.002,
                n_edges=int(rng.choice([4, 8, 16] if m <= 3 else [4, 8])),
                characteristic_length=RADIUS,
            ),
        )


@pytest.mark.slow
def test_compiled_search_gives_the_full_hulls_margin_on_random_grasps():
    """Where it answers, the compiled search's ε is the full qhull hull's to 1e-12 and its
    "separated" is the hull's; it leaves only affinely flat sets to the Python search."""
    _needs_compiled_search()
    answered = {fc._SUPPORT: 0, fc._SEPARATED: 0}
    for W in random_wrench_sets(31, 200):
        hull = wrench_closure(W, method="hull")
        compiled = fc._compiled_support_search(W.T, None, np.inf)
        if compiled is None:
            s = np.linalg.svd(W.T - W.T.mean(axis=0), compute_uv=False)
            assert s[5] <= 1e-9 * s[0]
            continue
        code, eps, support = compiled
        answered[code] += 1
        if code == fc._SUPPORT:
            assert hull.is_closure
            assert eps == pytest.approx(hull.margin, abs=1e-12)
            assert len(support) >= 7
            assert len(set(support)) == len(support)
        else:
            assert not hull.is_closure
    assert answered[fc._SUPPORT] > 50
    assert answered[fc._SEPARATED] > 50


def test_compiled_margin_does_not_depend_on_the_start_or_the_order():
    _needs_compiled_search()
    rng = np.random.default_rng(8)
    for W in random_wrench_sets(9, 40):
        first = fc._compiled_support_search(W.T, None, np.inf)
        if first is None or first[0] != fc._SUPPORT:
            continue
        k = W.shape[1]
        perm = rng.permutation(k)
        shuffled = fc._compiled_support_search(W.T[perm], None, np.inf)
        hinted = fc._compiled_support_search(W.T, rng.permutation(k)[: k // 2].tolist(), np.inf)
        warm = fc._compiled_support_search(W.T, first[2], np.inf)
        for again in (shuffled, hinted, warm):
            assert again[0] == fc._SUPPORT
            assert again[1] == pytest.approx(first[1], abs=1e-13)


def test_qhull_decides_where_the_compiled_search_has_a_doubt(monkeypatch):
    """A facet the search finds degenerate (here: every facet, by a tolerance of 1) hands the
    decision to the qhull search, which gives the same margin."""
    _needs_compiled_search()
    sets = list(random_wrench_sets(5, 30))
    before = [wrench_closure(W) for W in sets]
    tols = np.frombuffer(fc._COMPILED_TOLS).copy()
    tols[1] = 1.0  # HULL_DEGENERATE_RTOL's place for facets
    monkeypatch.setattr(fc, "_COMPILED_TOLS", tols.tobytes())
    for W, exact in zip(sets, before, strict=True):
        assert fc._compiled_support_search(W.T, None, np.inf) is None
        again = wrench_closure(W)
        assert again.is_closure == exact.is_closure
        assert again.margin == pytest.approx(exact.margin, abs=1e-12)


def test_without_a_compiler_the_qhull_search_decides(monkeypatch, tmp_path, caplog):
    W = primitive_wrenches(
        great_circle(3), WrenchModel.of([PWF] * 3, 0.5, characteristic_length=RADIUS)
    )
    exact = wrench_closure(W, method="hull")
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    fc._compiled_search.cache_clear()
    try:
        with caplog.at_level("WARNING"):
            assert fc._compiled_search() is None
        assert "form closure uses qhull" in caplog.text
        result = wrench_closure(W)
        assert result.margin == pytest.approx(exact.margin, abs=1e-12)
    finally:
        fc._compiled_search.cache_clear()
