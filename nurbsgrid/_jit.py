"""numba's ``njit`` with an on-disk cache that can never crash a command.

``@jit`` (or ``@jit(inline="always")``) is ``numba.njit(cache=True)`` where numba can
cache, and ``numba.njit`` compiling in memory where it cannot, with at most one line of
warning per process. What numba 0.68 does by itself, found by experiment:

- An unusable ``NUMBA_CACHE_DIR`` (read-only, or under a regular file) is passed over
  silently for the ``__pycache__`` beside the module, then the user-wide cache
  (``~/.cache/numba``). When none of them is writable (a read-only install and home),
  ``njit(cache=True)`` raises ``RuntimeError: cannot cache function ...: no locator
  available`` when the module is imported.
- A corrupt index (``.nbi``: garbage, truncated, empty) or data file (``.nbc``: garbage,
  truncated, empty, flipped bytes in the object code) raises at the function's first
  call: ``UnpicklingError``, ``EOFError`` or ``RuntimeError: LLVM bitcode parsing
  error``. A cache that cannot be written raises ``OSError`` after compiling.

Here the first case compiles in memory; in the others the load or save is abandoned and
the function compiled in memory; a corrupt index is replaced by an empty one, so the
next run writes a good cache again.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable
from typing import Any

import numba
from numba.core.caching import FunctionCache
from numba.core.dispatcher import Dispatcher

__all__ = ["jit", "JitCacheWarning"]


class JitCacheWarning(UserWarning):
    """numba's on-disk cache is not usable: functions are compiled in memory."""


_warned = False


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


class _GuardedCache(FunctionCache):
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


def jit(func: Callable | None = None, /, **options: Any) -> Any:
    """``numba.njit(cache=True, **options)``, falling back to compiling in memory.

    Use as ``@jit`` or ``@jit(inline="always")``.
    """
    if func is None:
        return lambda f: jit(f, **options)
    dispatcher = numba.njit(**options)(func)
    if not isinstance(dispatcher, Dispatcher):  # NUMBA_DISABLE_JIT: the Python function
        return dispatcher
    try:
        # what numba's enable_caching does (Dispatcher._cache), with the guarded cache
        dispatcher._cache = _GuardedCache(func)
    except Exception as exc:  # RuntimeError: no writable cache location at all
        _warn(f"no writable numba cache directory for {func.__module__} ({exc}); compiling in memory")
    return dispatcher
