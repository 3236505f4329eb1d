"""Single-state calls without cffi in between, through the package's fast-call extension.

A compiled robot's methods are Python functions around cffi calls; for one state cffi's argument
conversion (``ffi.from_buffer`` per array) costs more than a small kernel.  Every generated package
with a C target carries ``fastcall.c`` (``symne/codegen/fastcall.c``, the same for every robot) and
builds it once per interpreter (its ``build.fastcall()``): a callable that checks its arguments are
float64 arrays of shape ``(N,)`` and calls the kernel's address directly, handing every other call to
the Python function it wraps.  Without it (no headers, ``SYMNE_FASTCALL=0``) the Python functions
are used as they are: the same numbers, only slower.
"""

from __future__ import annotations


def wrap(extension, address: int, arity: int, n: int, shape: tuple[int, ...], fallback):
    """``fallback`` with its single-state calls going straight to the checked C function at ``address``.

    ``extension`` is the package's fast-call module or None (then ``fallback`` itself is returned);
    ``shape`` is the output's, ``(n,)``, ``(n, n)`` or ``(2, n)``.
    """
    if extension is None:
        return fallback
    rows, cols = (0, 0) if len(shape) == 1 else shape
    call = extension.make(address, arity, n, rows, cols, fallback)
    call.__name__ = call.__qualname__ = fallback.__name__
    call.__doc__ = fallback.__doc__
    return call
