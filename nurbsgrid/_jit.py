"""One kernel source, two execution modes: plain Python for small work, numba for the rest.

``@jit(work=...)`` (or ``@jit(inline="always")`` for a helper that kernels call) turns
a function written in numba's subset of Python into a :class:`Kernel`. Calling it runs
the function uncompiled as long as the work done uncompiled stays within a budget
(``work(*args)`` estimates a call's microseconds uncompiled), and compiled from the first
call that would go beyond it: the rule of renting skis until the rent would pay for
them, with two prices. Before any kernel is compiled, all kernels together may do
:data:`SETUP_WORK` (the first compiled kernel pays numba's import and set-up with its
own load from numba's on-disk cache, 0.5-1 s); after that, each kernel may do
:data:`PYTHON_WORK` (about what loading it costs, 10-25 ms). So a small job never
imports numba, and a big one pays at most about twice what the better of the two modes
would have cost.

Uncompiled, a loop kernel is 300 to 600 times slower than compiled, so the crossover
comes early (``benchmarks/bench_core.py --jit`` measures it). A kernel whose loop runs
over independent items (points, lines) may be given ``vectorized=``: the same
operations in the same order on each item, written with numpy across the items, which
its uncompiled mode runs instead of the loop (a few times slower than compiled instead
of hundreds: a one-face job then does not need numba at all). The modes run the same
operations in the same order on IEEE doubles (numba is not allowed ``fastmath``), so
they give bitwise equal results; ``tests/test_jit.py`` checks it kernel by kernel.

``NURBSGRID_JIT`` (read once, at import) forces a mode: ``python`` never compiles,
``numba`` always does; ``auto`` (the default) is the rule above.

Compiling is ``numba.njit(cache=True)`` where numba can cache, and ``numba.njit``
compiling in memory where it cannot, with at most one line of warning per process.
What numba 0.68 does by itself, found by experiment:

- An unusable ``NUMBA_CACHE_DIR`` (read-only, or under a regular file) is passed over
  silently for the ``__pycache__`` beside the module, then the user-wide cache
  (``~/.cache/numba``). When none of them is writable (a read-only install and home),
  ``njit(cache=True)`` raises ``RuntimeError: cannot cache function ...: no locator
  available``.
- A corrupt index (``.nbi``: garbage, truncated, empty) or data file (``.nbc``: garbage,
  truncated, empty, flipped bytes in the object code) raises at the function's first
  call: ``UnpicklingError``, ``EOFError`` or ``RuntimeError: LLVM bitcode parsing
  error``. A cache that cannot be written raises ``OSError`` after compiling.

Here the first case compiles in memory; in the others the load or save is abandoned and
the function compiled in memory; a corrupt index is replaced by an empty one, so the
next run writes a good cache again.
"""

from __future__ import annotations

import functools
import os
from contextlib import contextmanager
import re
import threading
import types
import warnings
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["jit", "Kernel", "JitCacheWarning", "SETUP_WORK", "PYTHON_WORK", "MODE", "MODES", "compiled"]

MODES = ("auto", "python", "numba")
#: The execution mode, from ``NURBSGRID_JIT`` (default ``"auto"``).
MODE = os.environ.get("NURBSGRID_JIT", "auto").strip().lower() or "auto"
if MODE not in MODES:
    raise ValueError(f"NURBSGRID_JIT must be one of {', '.join(MODES)}; got {MODE!r}")

#: The work all kernels together do uncompiled in a process before the first of them is
#: compiled, in microseconds of Python time (each kernel's ``work`` estimates its calls'
#: from their sizes, on the slower side): about what numba's import and set-up cost with
#: the first kernel's load, 0.5-1 s, which the first compiled kernel pays
#: (benchmarks/bench_core.py --jit).
SETUP_WORK = 1_000_000
#: The work a kernel does uncompiled before it is compiled once numba is set up: about
#: what loading a kernel from the cache costs, 10-25 ms, with a margin.
PYTHON_WORK = 50_000

_setup_done = 0  # work done uncompiled by all kernels while numba was not set up
_set_up = False  # whether a kernel was compiled (numba imported and set up) in this process


class JitCacheWarning(UserWarning):
    """numba's on-disk cache is not usable: functions are compiled in memory."""


_warned = False
_lock = threading.RLock()


def _warn(message: str) -> None:
    """One line, once per process. Never raises, even where warnings are errors."""
    global _warned
    if _warned:
        return
    _warned = True
    text = re.sub(r"\s+", " ", message).strip()
    try:
        # line 0 of a pseudo file: the warning prints as one line, without source
        warnings.warn_explicit(text, JitCacheWarning, "nurbsgrid", 0)
    except Exception:  # a filter turned it into an error: the command goes on
        pass


class Kernel:
    """A function with two execution modes: itself, and compiled by numba.

    Parameters
    ----------
    func : callable
        Written in numba's subset of Python. The kernels and helpers it calls are
        module globals that are Kernels too; each mode calls them in the same mode.
    options : dict
        For ``numba.njit`` (``inline="always"`` for helpers).
    work : callable or None
        ``work(*args)``: the work of one call uncompiled, in microseconds, estimated
        from the sizes of its arguments. None: always compiled (helpers, which only other
        kernels call, and kernels only big jobs use).
    vectorized : callable or None
        What runs uncompiled instead of ``func`` (see :func:`jit`).
    """

    def __init__(
        self, func: Callable, options: dict[str, Any], work: Callable[..., int] | None,
        vectorized: Callable | None = None,
    ) -> None:
        functools.update_wrapper(self, func)
        self.py_func = func
        self.options = options
        self.work = work
        self.vectorized = vectorized
        self.done = 0  # work done uncompiled so far in this process
        self._python: Callable | None = vectorized
        self._dispatcher: Any = None
        self._run: Callable | None = None  # the compiled entry, once chosen

    def __call__(self, *args: Any) -> Any:
        global _setup_done
        run = self._run
        if MODE == "python":
            return self.python(*args)
        if run is not None:
            return run(*args)
        work = 0 if self.work is None else self.work(*args)
        if MODE == "numba" or self.work is None or (
            self.done + work > PYTHON_WORK if _set_up else _setup_done + work > SETUP_WORK
        ):
            self._run = run = self.compiled
            return run(*args)
        self.done += work
        if not _set_up:
            _setup_done += work
        return self.python(*args)

    @property
    def python(self) -> Callable:
        """The function uncompiled, calling its kernels uncompiled (its ``vectorized``
        form where it has one)."""
        if self._python is None:
            self._python = _rebind(self.py_func, lambda k: k.python)
        return self._python

    @property
    def compiled(self) -> Callable:
        """The numba dispatcher (compiled, or loaded from the cache, at its first call)."""
        global _set_up
        with _lock:
            if self._dispatcher is None:
                self._dispatcher = _compile(self)
                _set_up = True
        return self._dispatcher

    @property
    def is_compiled(self) -> bool:
        """Whether calls now run compiled."""
        return self._run is not None


def jit(
    func: Callable | None = None, /, *, work: Callable[..., int] | None = None,
    vectorized: Callable | None = None, **options: Any,
) -> Any:
    """Make ``func`` a :class:`Kernel`: ``@jit(work=...)``, or ``@jit(inline="always")``.

    Parameters
    ----------
    work : callable, optional
        ``work(*args)``, the work of a call uncompiled in microseconds (see :class:`Kernel`).
        Without it the kernel is always compiled (but for ``MODE="python"``).
    vectorized : callable, optional
        ``func`` written with numpy across the independent items of its loop, the same
        operations in the same order on each item (bitwise equal): what the kernel runs
        uncompiled; ``work`` then estimates it.
    **options
        For ``numba.njit``.
    """
    if func is None:
        return lambda f: jit(f, work=work, vectorized=vectorized, **options)
    return Kernel(func, options, work, vectorized)


@contextmanager
def compiled() -> Iterator[None]:
    """Within: kernels run compiled (unless ``NURBSGRID_JIT=python``). For the face a
    caller grids before forking workers for the rest: they inherit the kernels loaded."""
    global MODE
    before = MODE
    MODE = "numba" if MODE == "auto" else MODE
    try:
        yield
    finally:
        MODE = before


def _rebind(func: Callable, variant: Callable[[Kernel], Any]) -> Callable:
    """``func`` with the Kernels among its globals replaced by ``variant(kernel)``."""
    scope = dict(func.__globals__)
    for name in func.__code__.co_names:  # the globals it uses (kernels are not recursive)
        if isinstance(scope.get(name), Kernel):
            scope[name] = variant(scope[name])
    out = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__, func.__closure__)
    out.__qualname__ = func.__qualname__
    out.__doc__ = func.__doc__
    out.__kwdefaults__ = func.__kwdefaults__
    return out


def _compile(kernel: Kernel) -> Any:
    import numba
    from numba.core.dispatcher import Dispatcher

    func = _rebind(kernel.py_func, lambda k: k.compiled)
    dispatcher = numba.njit(**kernel.options)(func)
    if not isinstance(dispatcher, Dispatcher):  # NUMBA_DISABLE_JIT: the Python function
        return dispatcher
    try:
        # what numba's enable_caching does (Dispatcher._cache), with the guarded cache
        dispatcher._cache = _guarded_cache_class()(func)
    except Exception as exc:  # RuntimeError: no writable cache location at all
        _warn(f"no writable numba cache directory for {func.__module__} ({exc}); compiling in memory")
    return dispatcher


@functools.cache
def _guarded_cache_class() -> type:
    from numba.core.caching import FunctionCache

    class GuardedCache(FunctionCache):
        """numba's cache of one function, whose failures fall back to compiling in memory."""

        def load_overload(self, sig: Any, target_context: Any) -> Any:
            try:
                return super().load_overload(sig, target_context)
            except Exception as exc:  # a corrupt index or data file: see the module's notes
                _warn(
                    f"numba cache in {self.cache_path} is unreadable ({type(exc).__name__}: {exc}); "
                    f"compiling in memory"
                )
                try:
                    self.flush()  # an empty index in place of the corrupt one
                except Exception:
                    self.disable()
                return None

        def save_overload(self, sig: Any, data: Any) -> None:
            try:
                super().save_overload(sig, data)
            except Exception as exc:
                self.disable()
                _warn(
                    f"numba cache in {self.cache_path} cannot be written ({type(exc).__name__}: {exc}); "
                    f"compiling in memory"
                )

    return GuardedCache
