"""Generated C for the hot paths: same numbers as CasADi, cached by source hash."""

import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from hyperjump.models import compiled


def _function():
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(ca.sin(x[0]) * x[1], x[2] ** 2, 0)
    return ca.Function("demo", [x], [y, ca.jacobian(y, x)])


def test_compiled_equals_casadi_and_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    f = _function()
    fast = compiled.compile_function(f)
    assert fast.is_compiled
    libraries = list(tmp_path.glob("*.so"))
    assert len(libraries) == 1
    x = np.array([0.3, -0.4, 0.5])
    y, J = fast(x)
    np.testing.assert_allclose(y, np.asarray(f(x)[0]).ravel(), rtol=1e-15)
    np.testing.assert_allclose(J, np.asarray(f(x)[1]), rtol=1e-15)
    assert J.shape == (3, 3)
    assert y.shape == (3,)
    y[0] = 99.0  # results are copies: the next call is unaffected
    assert fast(x)[0][0] != 99.0
    compiled.compile_function(f)
    assert list(tmp_path.glob("*.so")) == libraries  # reused, not rebuilt


def test_fallback_without_a_compiler_gives_the_same_numbers(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "_compiler", lambda: None)
    fast = compiled.compile_function(_function())
    assert not fast.is_compiled
    y, J = fast(np.array([0.3, -0.4, 0.5]))
    assert y.shape == (3,)
    assert J.shape == (3, 3)
    assert y[1] == pytest.approx(0.25)


def test_wrong_input_size_is_a_value_error(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    fast = compiled.compile_function(_function())
    with pytest.raises(ValueError, match=r"expected an input of shape \(3,\)"):
        fast(np.zeros(4))


def test_a_structural_key_loads_the_library_without_building(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    built = []

    def build():
        built.append(1)
        return _function()

    first = compiled.compile_cached("demo", "key-a", build)
    again = compiled.compile_cached("demo", "key-a", build)
    other = compiled.compile_cached("demo", "key-b", build)
    assert len(built) == 2  # key-a once, key-b once; the second key-a came from the cache
    assert again.is_compiled
    x = np.array([0.3, -0.4, 0.5])
    for a, b in zip(first(x), again(x), strict=True):
        np.testing.assert_array_equal(a, b)
    assert again(x)[1].shape == (3, 3)  # shapes read from the library's entry points
    assert other(x)[0][1] == pytest.approx(0.25)


def test_building_counts_to_build_seconds_and_loading_does_not(tmp_path, monkeypatch):
    """The search's clock (``search_clock``) leaves out the time spent building kernels, so
    a cold cache cannot use up a plan's time limit."""
    from hyperjump.planner.stopwatch import search_clock

    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    wall, before, clock = time.perf_counter(), compiled.build_seconds(), search_clock()
    compiled.compile_cached("demo", "key-build", _function)
    built = compiled.build_seconds() - before
    assert built > 0
    compiled.compile_cached("demo", "key-build", _function)  # from the cache: no build
    assert compiled.build_seconds() - before == built
    clock_passed = search_clock() - clock
    wall_passed = time.perf_counter() - wall
    assert 0 <= clock_passed <= wall_passed - built


def test_a_damaged_cached_library_is_built_again(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    compiled.compile_cached("demo", "key", _function)
    (library,) = tmp_path.glob("hj_demo_k*.so")
    library.unlink()  # a new file, not the loaded one's pages rewritten under it
    library.write_bytes(b"not a shared library")
    fast = compiled.compile_cached("demo", "key", _function)
    assert fast(np.array([0.3, -0.4, 0.5]))[0][1] == pytest.approx(0.25)


def test_a_build_with_another_name_is_an_error(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    with pytest.raises(ValueError, match="expected a function named 'other'"):
        compiled.compile_cached("other", "key", _function)


def test_structure_digest_tells_arrays_apart_to_the_last_bit():
    a = np.eye(4)
    b = a.copy()
    b[0, 3] = np.nextafter(0.0, 1.0)
    assert compiled.structure_digest(a) == compiled.structure_digest(a.copy())
    assert compiled.structure_digest(a) != compiled.structure_digest(b)
    assert compiled.structure_digest(("x", a)) != compiled.structure_digest(("x",), a)


def test_the_kernel_key_follows_the_code_that_builds_the_kernel_recursively():
    # velocity control's kernels are built in planner.control.kinematics: its key covers that
    # module, what it imports (models.system) and what those import (models.chain, which
    # kinematics does not import itself), and none of the application (a help text of the
    # command line recompiles nothing)
    closure = dict(compiled._import_closure("hyperjump.planner.control.kinematics"))
    assert {
        "hyperjump.planner.control.kinematics",
        "hyperjump.models.system",
        "hyperjump.models.chain",
        "hyperjump.models.se3",
    } <= set(closure)
    assert not [name for name in closure if name.startswith("hyperjump.planner.app")]
    # nor the integration that calls the kernels: a change there recompiles nothing
    assert "hyperjump.planner.control.follow" not in closure
    assert closure["hyperjump.models.chain"].name == "chain.py"
    # a system's own kernels (built in models.system) depend on no planner module
    assert not [
        n for n in dict(compiled._import_closure("hyperjump.models.system")) if ".planner" in n
    ]
    # an import inside a function counts: problems.urdf imports trimesh only there, and
    # models.geometry (read through ``from hyperjump.models import geometry``) is a module
    assert "hyperjump.models.geometry" in dict(compiled._import_closure("hyperjump.problems.urdf"))
    # two modules, two versions; the same module, one
    velocity = compiled._code_version("hyperjump.planner.control.kinematics")
    assert velocity != compiled._code_version("hyperjump.models.system")
    assert velocity == compiled._code_version("hyperjump.planner.control.kinematics")


def test_a_change_in_the_closure_changes_the_version(tmp_path, monkeypatch):
    # a package of three modules, a -> b -> c (c imported inside a function): editing c
    # changes a's version, editing d (imported by nobody) does not
    package = tmp_path / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "sub" / "a.py").write_text("from . import b\n")
    (package / "sub" / "b.py").write_text("def f():\n    from pkg.sub.c import g\n")
    (package / "sub" / "c.py").write_text("def g(): return 1\n")
    (package / "sub" / "d.py").write_text("x = 1\n")
    monkeypatch.setattr(compiled, "_PACKAGE", "pkg")
    monkeypatch.setattr(compiled, "__file__", str(package / "sub" / "a.py"))
    monkeypatch.setattr(compiled, "_code_versions", {})
    assert [n for n, _ in compiled._import_closure("pkg.sub.a")] == [
        "pkg",
        "pkg.sub",
        "pkg.sub.a",
        "pkg.sub.b",
        "pkg.sub.c",
    ]
    before = compiled._code_version("pkg.sub.a")
    (package / "sub" / "d.py").write_text("x = 2\n")
    monkeypatch.setattr(compiled, "_code_versions", {})
    assert compiled._code_version("pkg.sub.a") == before
    (package / "sub" / "c.py").write_text("def g(): return 2\n")
    monkeypatch.setattr(compiled, "_code_versions", {})
    assert compiled._code_version("pkg.sub.a") != before


def test_the_key_reads_every_import_as_pythons_parser_does():
    """The kernel key's reader of import statements (a regular expression on the text, for
    speed) against Python's parser, on every module of the package: every module the parser
    finds, and more only where a string of the file reads as an import (a docstring's
    example): a key may cover more code, never less."""
    import ast

    import hyperjump
    from tests.imports import import_statements

    root = Path(hyperjump.__file__).resolve().parent
    files = [root / "cli.py", root / "__init__.py"]
    for folder in ("models", "problems", "planner"):
        files += sorted((root / folder).rglob("*.py"))
    assert len(files) > 80
    extras = 0
    for path in files:
        parts = path.relative_to(root).with_suffix("").parts
        module = ".".join(["hyperjump", *(part for part in parts if part != "__init__")])
        expected = set()
        for _, base, names in import_statements(path, module):
            expected.update([base, *(f"{base}.{name}" for name in names)])
        expected = {n for n in expected if n == "hyperjump" or n.startswith("hyperjump.")}
        found = compiled._imported_modules(path, module)
        assert expected <= found, path
        strings = [
            node.value
            for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
        ]
        for extra in found - expected:
            assert any("import" in text and extra.rpartition(".")[2] in text for text in strings), (
                path,
                extra,
            )
        extras += len(found - expected)
    assert extras < 10  # docstring examples only
