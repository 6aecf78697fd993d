"""Fast numeric evaluation of CasADi functions: generated C, compiled once, called via ctypes.

A ``casadi.Function`` called from Python costs 20-36 µs a call; OMPL callbacks and the
velocity integrator call the closure residual and its Jacobian hundreds of thousands of
times. ``compile_function`` turns a CasADi function into C (``Function.generate``), compiles
it with the system C compiler into a shared library cached by the hash of its source, and
returns a ``CompiledFunction`` whose call costs a few µs.

``compile_cached(name, key, build)`` goes one step further for the kernels of a system: the
library is found by a *structural* key (what the expression is built from: the chains' joints,
the surfaces' expressions, the contact types, and a hash of the source code of the modules
that build kernels), so that a fresh process loads it without building the expression or
generating its code at all; ``build`` runs only when the library is not in the cache. The
library's own entry points give the inputs' and outputs' shapes.

The cache lives in ``$HYPERJUMP_CACHE`` or ``~/.cache/hyperjump``. When no C compiler is
available the ``casadi.Function`` itself is used (same results, slower) and a warning is
logged once.
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import logging
import os
import re
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from hyperjump.models.display import printable

log = logging.getLogger(__name__)

#: Compiler flags for the generated code: optimised, position independent, no fast-math
#: (results must equal the CasADi virtual machine's to rounding). -O1, not -O2: a cold plan of
#: ``problems/urdf_hand_ball.yaml``'s quarter turn spends 33 s in the compiler instead of 44 s
#: (54 libraries), its kernels run as fast (the closure kernel 12.7 µs against 12.5 µs a call)
#: and the plans are byte-identical (IEEE arithmetic in the same order at either level).
_CFLAGS = ["-O1", "-fPIC", "-shared", "-std=c99"]

#: Wall time spent building kernels in this process (s; ``build_seconds``).
_BUILD_SECONDS = [0.0]

#: The test CasADi's generated code makes before each output entry it writes, in case the
#: caller passes no buffer for that output (``if (res[0]!=0) res[0][5]=a12;``). The binding
#: (``CompiledFunction._bind``) passes a buffer for every output, so the tests never fail; but
#: each is a branch, and gcc's time on a function of E such entries grows like E² (the SSA
#: update over E basic blocks): the eq. 38-39 kernel of a 12-finger hand (7128 entries)
#: compiled in 12 s with them and 2.4 s without, one of 24 fingers (29808) did not compile in
#: 10 minutes. ``_unguarded`` deletes them; the arithmetic and its order are untouched.
_OUTPUT_GUARD = re.compile(r"^( *)if \(res\[(\d+)\]!=0\) (res\[\2\]\[\d+\]=)", re.MULTILINE)

_casadi_int = ctypes.c_longlong
_warned_no_compiler = False


_private_cache: Path | None = None


def cache_dir() -> Path:
    """Where compiled libraries are kept (created on demand).

    When that place cannot be used (it is a file, it cannot be created or written) the
    libraries go to a temporary directory of this process instead, with one warning: the run
    goes on, only without a cache for the next one.
    """
    global _private_cache
    path = Path(os.environ.get("HYPERJUMP_CACHE", Path.home() / ".cache" / "hyperjump"))
    try:
        path.mkdir(parents=True, exist_ok=True)
        if not os.access(path, os.W_OK | os.X_OK):
            raise PermissionError("not writable")
        return path
    except OSError as error:
        if _private_cache is None:
            _private_cache = Path(tempfile.mkdtemp(prefix="hyperjump-cache-"))
            atexit.register(shutil.rmtree, _private_cache, ignore_errors=True)
            reason = error.strerror or str(error)
            log.warning(
                "the cache %s cannot be used (%s): compiled kernels are kept in %s for this "
                "run only (set HYPERJUMP_CACHE to a writable directory)",
                printable(str(path)),
                reason,
                _private_cache,
            )
        return _private_cache


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


class CompiledFunction:
    """A CasADi function evaluated through its generated, compiled C code.

    Call it with one numeric array per input; it returns a tuple of dense numpy arrays, one
    per output, shaped as the CasADi outputs (column vectors as 1-D arrays). The returned
    arrays are fresh copies.

    Parameters
    ----------
    function
        The CasADi function (SX or MX). Outputs are densified before generation.
    """

    def __init__(self, function: ca.Function, library: Path | None = None) -> None:
        self.name = function.name()
        self._in_shapes = [function.size_in(i) for i in range(function.n_in())]
        self._out_shapes = [function.size_out(i) for i in range(function.n_out())]
        started = time.perf_counter()
        self._dense = _densified(function)
        self._lib = _load(self._dense, library)
        _BUILD_SECONDS[0] += time.perf_counter() - started
        if self._lib is None:
            self._call = self._dense
            return
        self._bind(self._lib, self._dense.name())

    @classmethod
    def from_library(cls, library: Path, name: str) -> CompiledFunction:
        """The function ``name`` of a library ``compile_cached`` made, its shapes read from the
        library's own entry points (``<symbol>_n_in``, ``_sparsity_in``, …)."""
        self = cls.__new__(cls)
        self.name = name
        self._dense = None
        self._lib = ctypes.CDLL(str(library))
        symbol = "hj_" + name
        self._in_shapes = _shapes(self._lib, symbol, "in")
        self._out_shapes = _shapes(self._lib, symbol, "out")
        self._bind(self._lib, symbol)
        return self

    def _bind(self, lib: ctypes.CDLL, symbol_name: str) -> None:
        symbol = getattr(lib, symbol_name)
        symbol.restype = ctypes.c_int
        work = getattr(lib, symbol_name + "_work")
        sizes = [_casadi_int() for _ in range(4)]
        work(*[ctypes.byref(s) for s in sizes])
        n_arg, n_res, n_iw, n_w = (max(int(s.value), 1) for s in sizes)
        self._inputs = [np.zeros(r * c) for r, c in self._in_shapes]
        self._outputs = [np.zeros(r * c) for r, c in self._out_shapes]
        # Views shaped like the outputs (Fortran order: CasADi stores columns contiguously).
        self._views = [
            buf if c == 1 else buf.reshape((r, c), order="F")
            for buf, (r, c) in zip(self._outputs, self._out_shapes, strict=True)
        ]
        self._arg = (ctypes.c_void_p * n_arg)(*[a.ctypes.data for a in self._inputs])
        self._res = (ctypes.c_void_p * n_res)(*[r.ctypes.data for r in self._outputs])
        self._iw = np.zeros(n_iw, dtype=np.int64)
        self._w = np.zeros(n_w)
        self._symbol = symbol
        self._pointers = (
            ctypes.c_void_p(ctypes.addressof(self._arg)),
            ctypes.c_void_p(ctypes.addressof(self._res)),
            ctypes.c_void_p(self._iw.ctypes.data),
            ctypes.c_void_p(self._w.ctypes.data),
            0,
        )

    @property
    def input_sizes(self) -> tuple[int, ...]:
        """The number of entries of each input (rows times columns)."""
        return tuple(r * c for r, c in self._in_shapes)

    @property
    def is_compiled(self) -> bool:
        """True when calls run the compiled C code (False: the CasADi fallback)."""
        return self._lib is not None

    def __call__(self, *args: np.ndarray) -> tuple[np.ndarray, ...]:
        if len(args) != len(self._in_shapes):
            raise ValueError(
                f"{self.name}: expected {len(self._in_shapes)} inputs, got {len(args)}"
            )
        if self._lib is None:
            out = self._call(*args)
            out = out if isinstance(out, tuple | list) else [out]
            shapes = self._out_shapes
            return tuple(_shape(np.asarray(o.full()), s) for o, s in zip(out, shapes, strict=True))
        for buffer, value in zip(self._inputs, args, strict=True):
            try:
                buffer[:] = value
            except ValueError:
                got = np.shape(value)
                raise ValueError(
                    f"{self.name}: expected an input of shape ({buffer.size},), got {got}"
                ) from None
        if self._symbol(*self._pointers):
            raise RuntimeError(f"{self.name}: the generated code reported an error")
        return tuple([view.copy() for view in self._views])


def _shape(value: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    rows, cols = shape
    value = np.asarray(value, dtype=float).reshape((rows, cols), order="F")
    return value.ravel() if cols == 1 else value


def _densified(function: ca.Function) -> ca.Function:
    sym = ca.MX if function.is_a("MXFunction") else ca.SX
    inputs = [sym.sym(f"i{i}", *function.size_in(i)) for i in range(function.n_in())]
    outputs = function(*inputs)
    outputs = outputs if isinstance(outputs, tuple | list) else [outputs]
    return ca.Function("hj_" + function.name(), inputs, [ca.densify(o) for o in outputs])


def _shapes(lib: ctypes.CDLL, symbol: str, side: str) -> list[tuple[int, int]]:
    """(rows, columns) of each input or output of a generated function, from its library."""
    count = getattr(lib, f"{symbol}_n_{side}")
    count.restype = _casadi_int
    sparsity = getattr(lib, f"{symbol}_sparsity_{side}")
    sparsity.restype = ctypes.POINTER(_casadi_int)
    sparsity.argtypes = [_casadi_int]
    out = []
    for i in range(int(count())):
        pattern = sparsity(i)
        out.append((int(pattern[0]), int(pattern[1])))
    return out


def _load(function: ca.Function, library: Path | None = None) -> ctypes.CDLL | None:
    """Generate and compile ``function`` into ``library`` (default: a name from the hash of
    its source) unless it is there, and load it; None without a working compiler."""
    global _warned_no_compiler
    compiler = _compiler()
    if compiler is None:
        if not _warned_no_compiler:
            log.warning("no C compiler found: kinematics run through CasADi (slower)")
            _warned_no_compiler = True
        return None
    cg = ca.CodeGenerator(function.name() + ".c", {"with_header": False})
    cg.add(function)
    source = _unguarded(cg.dump()) if function.is_a("SXFunction") else cg.dump()
    return _library(compiler, function.name(), source, library, "using CasADi")


def _unguarded(source: str) -> str:
    """The generated C ``source`` of an SX function (one function body, no calls of other
    functions that could pass it a missing output) without the test before each output entry
    it writes (``_OUTPUT_GUARD``): its library is only called through ``CompiledFunction``,
    which gives every output a buffer."""
    return _OUTPUT_GUARD.sub(r"\1\3", source)


def _library(
    compiler: str, name: str, source: str, library: Path | None, instead: str
) -> ctypes.CDLL | None:
    """Compile C ``source`` into ``library`` (default: a name from the hash of the source and
    the flags) unless it is there, and load it; None (with a warning saying what happens
    ``instead``) when the compiler fails."""
    if library is None:
        digest = hashlib.sha256((source + " ".join(_CFLAGS)).encode()).hexdigest()[:20]
        library = cache_dir() / f"{name}_{digest}.so"
    if not library.exists():
        with tempfile.TemporaryDirectory() as tmp:
            source_path = Path(tmp, name + ".c")
            source_path.write_text(source)
            partial = library.with_suffix(f".{os.getpid()}.tmp")
            command = [compiler, *_CFLAGS, "-o", str(partial), str(source_path), "-lm"]
            log.info("compiling %s", name)
            try:
                result = subprocess.run(command, capture_output=True, text=True, check=False)
                failure = result.stderr if result.returncode != 0 else None
            except OSError as error:  # $CC names no program
                failure = str(error)
            if failure is not None:
                log.warning("compiling %s failed, %s: %s", name, instead, failure)
                partial.unlink(missing_ok=True)
                return None
            os.replace(partial, library)  # atomic: concurrent builds never see a partial file
    return ctypes.CDLL(str(library))


def compile_source(name: str, source: str, instead: str) -> ctypes.CDLL | None:
    """A hand-written C ``source`` compiled (or taken from the cache, by the hash of the
    source) and loaded; None without a working compiler, with one warning saying what the
    caller does ``instead``."""
    compiler = _compiler()
    if compiler is None:
        log.warning("no C compiler found for %s: %s", name, instead)
        return None
    started = time.perf_counter()
    try:
        return _library(compiler, name, source, None, instead)
    finally:
        _BUILD_SECONDS[0] += time.perf_counter() - started


def compile_function(function: ca.Function) -> CompiledFunction:
    """Generate, compile (or take from the cache) and load ``function`` (``CompiledFunction``)."""
    return CompiledFunction(function)


#: The package whose modules the code version follows (``_code_version``).
_PACKAGE = __name__.split(".")[0]


def _module_path(module: str) -> Path | None:
    """The source file of ``module`` (a dotted name inside ``_PACKAGE``), without importing it:
    ``<folder>.py`` or ``<folder>/__init__.py`` under the package root; None when neither exists."""
    root = Path(__file__).resolve().parent.parent
    parts = module.split(".")[1:]
    if not parts:
        return root / "__init__.py"
    base = root.joinpath(*parts)
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


#: An import statement of a formatted source, at any indentation: ``import a.b as c, d`` or
#: ``from .a import b, c`` (its names in parentheses may span lines). Text in a string that
#: reads as an import is taken too: a key then covers more code, never less.
_IMPORT = re.compile(
    r"^[ \t]*(?:from[ \t]+(\.*[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)|import[ \t]+([^\n]*))",
    re.MULTILINE,
)

_imports: dict[str, frozenset[str]] = {}


def _names(text: str) -> list[str]:
    """The dotted names of an import's list (``a as b, c``, in parentheses or not, with
    comments), without their aliases."""
    lines = (line.partition("#")[0] for line in text.strip("()").splitlines())
    parts = (part.split(" as ")[0].strip() for line in lines for part in line.split(","))
    return [part for part in parts if part]


def _imported_modules(path: Path, module: str) -> frozenset[str]:
    """The modules of ``_PACKAGE`` that the source at ``path`` (module ``module``) imports,
    anywhere in the file (inside functions too), absolute or relative; read once a process.

    The statements are found by ``_IMPORT`` on the text, not by parsing it (a tenth of the
    time: the closures of a plan's kernels read some 45 files at every start);
    ``tests/test_compiled.py`` checks that this gives what Python's own parser gives for
    every module of the package.
    """
    found = _imports.get(module)
    if found is not None:
        return found
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names: list[str] = []
    for match in _IMPORT.finditer(path.read_text(encoding="utf-8")):
        relative, listed, plain = match.groups()
        if plain is not None:  # import a.b, c
            names.extend(_names(plain))
            continue
        level = len(relative) - len(relative.lstrip("."))
        base = relative[level:]
        if level:
            anchor = package.split(".")
            anchor = anchor[: len(anchor) - level + 1]
            base = ".".join([*anchor, base] if base else anchor)
        # ``from a.b import c``: c is a module or a name in a.b; both files count if they exist
        names += [base, *(f"{base}.{name}" for name in _names(listed))]
    found = _imports[module] = frozenset(
        n for n in names if n == _PACKAGE or n.startswith(_PACKAGE + ".")
    )
    return found


def _import_closure(module: str) -> list[tuple[str, Path]]:
    """``module`` and every module of ``_PACKAGE`` it imports, recursively, with their files,
    sorted by name (a package's ``__init__`` counts where a submodule of it is imported)."""
    seen: dict[str, Path] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_path(name)
        if path is None:  # a name imported from a module, not a module
            continue
        seen[name] = path
        parents = [".".join(name.split(".")[:k]) for k in range(1, name.count(".") + 1)]
        todo.extend(parents)
        todo.extend(_imported_modules(path, name))
    return sorted(seen.items())


_code_versions: dict[str, str] = {}


def _code_version(module: str) -> str:
    """A hash of the source of ``module`` (the one that defines a kernel's ``build``) and of
    every module of the package it imports, recursively (``_import_closure``), with CasADi's
    version: exactly the code that builds the kernel. A change there gives the kernels built
    in ``module`` new libraries; a change elsewhere (a help text of the command line) does not."""
    version = _code_versions.get(module)
    if version is None:
        digest = hashlib.sha256(ca.__version__.encode())
        for name, path in _import_closure(module):
            digest.update(name.encode() + b"\0")
            digest.update(path.read_bytes())
        version = _code_versions[module] = digest.hexdigest()
    return version


def structure_digest(*parts: object) -> str:
    """A short hash of ``parts`` (strings, bytes, numpy arrays, numbers or nested tuples of
    them) for a structural key: arrays by their exact bytes, so two keys agree only when the
    numbers are the same to the last bit."""
    digest = hashlib.sha256()

    def add(part: object) -> None:
        if isinstance(part, tuple | list):
            digest.update(b"(")
            for item in part:
                add(item)
            digest.update(b")")
        elif isinstance(part, bytes):
            digest.update(part)
        elif hasattr(part, "tobytes"):
            array = np.ascontiguousarray(part, dtype=float)
            digest.update(repr(array.shape).encode() + array.tobytes())
        else:
            digest.update(repr(part).encode())
        digest.update(b"|")

    add(parts)
    return digest.hexdigest()[:24]


def build_seconds() -> float:
    """Seconds (wall) this process has spent building kernels: their expressions, the
    generated C and the compiler; loading a cached library does not count."""
    return _BUILD_SECONDS[0]


def compile_cached(name: str, key: str, build: Callable[[], ca.Function]) -> CompiledFunction:
    """The compiled function ``name`` whose expression is determined by ``key`` (a string of
    everything it is built from), loaded from the cache without building it when it is there;
    otherwise ``build()`` (a ``casadi.Function`` called ``name``) is generated, compiled and
    cached under the key. The key is completed by the code version of the module that defines
    ``build`` (``_code_version``). Without a compiler, ``build()``'s CasADi function is used."""
    if _compiler() is None:
        return CompiledFunction(build())
    text = "\n".join((name, key, _code_version(build.__module__), " ".join(_CFLAGS)))
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    library = cache_dir() / f"hj_{name}_k{digest}.so"
    if library.exists():
        try:
            return CompiledFunction.from_library(library, name)
        except (OSError, AttributeError) as error:  # a damaged file: build it again
            log.warning("cached %s is not usable (%s): building it again", library.name, error)
            library.unlink(missing_ok=True)
    started = time.perf_counter()
    function = build()
    _BUILD_SECONDS[0] += time.perf_counter() - started
    if function.name() != name:
        raise ValueError(f"build: expected a function named {name!r}, got {function.name()!r}")
    return CompiledFunction(function, library)
