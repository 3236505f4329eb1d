"""The numeric API's functions as methods of one compiled robot.

Each method takes what the function of :mod:`symne.dynamics` takes (without the robot), checks it
the same way, with the same one-line errors, and returns the same numbers to round-off.  With the C
engine a state or a whole batch is one call into C: the generated ``*_checked`` functions refuse a
NaN or an infinity and say which argument holds it, so the check costs nothing from Python.  A float64
array of shape ``(N,)`` skips every conversion (the path a control loop takes); anything else goes
through :func:`symne.dynamics.check_states`.
"""

from __future__ import annotations

import os

import numpy as np

from ..dynamics import check_states, not_finite
from ..errors import ArgumentError
from ..variants import SKEW_CONSISTENT, Variant
from . import names as R  # noqa: N812
from .observer import observer_class

_F64 = np.dtype(np.float64)
_ndarray = np.ndarray
_empty = np.empty


class _CEngine:
    """Calls into the extension: ``single(name)`` and ``batch(name)`` return the C functions."""

    name = "c"

    def __init__(self, package):
        module = package.c_backend
        self.ffi, self.lib, self.prefix = module._ffi, module._lib, package.__name__
        self.package = package
        self.c_prefix = _c_prefix(package)
        self.double = self.ffi.typeof("double[]")
        self.observer = getattr(module, "MomentumObserver", None)
        #: The package's fast-call extension (its build.fastcall()), or None.
        self.fastcall = module._fast
        self._wrap = module._wrap

    def function(self, name, batch=False):
        return getattr(self.lib, f"{self.c_prefix}_{name}{'_batch' if batch else ''}_checked")

    def wrap(self, call, name, shape):
        """``call`` with its single float64 states sent straight into the checked C function of ``name``.

        The package's own wrapper (``c_backend._wrap``, on its fast-call extension): every other call,
        and every error, stays with ``call``; without the extension ``call`` is returned as it is.
        """
        return self._wrap(call, f"{self.c_prefix}_{name}_checked", shape)

    def batch_lanes(self) -> int:
        lanes = getattr(self.lib, f"{self.c_prefix}_batch_lanes", None)
        return 1 if lanes is None else int(lanes())

    def threaded_batch(self, name):
        """The batch kernel ``(count, threads, args..., out)`` of symne.compiled.vector, or None."""
        return getattr(self.lib, f"{self.c_prefix}_{name}_vbatch_checked", None)


def _c_prefix(package) -> str:
    # The C symbols start with the robot's identifier, the stem of its header file.
    return package.build.HEADER[: -len("_dynamics.h")]


class CompiledDynamics:
    """Compiled dynamics of one robot; made by :func:`symne.compile`.

    Attributes
    ----------
    robot : Robot
    variant : Variant
        The NE* variant of :meth:`passivity_torque`, :meth:`ne_star` and the ``"sweeps"`` route of
        :meth:`coriolis_transpose_qd`.
    target : {"c", "numpy"}
        The codegen target that runs: ``"c"``, the generated C through cffi; ``"numpy"``, the
        generated NumPy code (no compiler or no cffi here; :attr:`reason` says why).
    backend : {"c", "numpy"}
        The old name of :attr:`target`.
    reason : str or None
        Why the C engine is not in use, or None.
    coriolis_variants : tuple of str
        The variants :meth:`coriolis_matrix` accepts.
    path : pathlib.Path
        The generated package in the cache.
    DOF, FINGERPRINT : int, str
        As in a generated package (the control code checks them).
    threads : int
        Threads a large batch is split over (C engine; default ``$SYMNE_THREADS``, else the CPUs this
        process may run on).  A batch gets a thread per 2048 states at most; the numbers do not
        depend on it.  Set it to 1 for a single-threaded call.
    batch_lanes : int or None
        States a C batch computes at once on this CPU: 4 with the vector kernels
        (:mod:`symne.compiled.vector`), 1 state by state (no AVX2 on an x86 CPU, a compiler other than
        GCC, or ``$SYMNE_BATCH_KERNELS=portable``); None with the NumPy engine.
    """

    def __init__(self, robot, variant, package, path, reason=None):
        self.robot = robot
        self.threads = default_threads()
        self.variant = Variant(variant)
        self.path = path
        self.reason = reason
        self.DOF = robot.dof
        self.FINGERPRINT = package.FINGERPRINT
        self.coriolis_variants = tuple(str(v) for v in R.matrix_variants(self.variant))
        self._shapes = {}
        self._engine = _CEngine(package) if reason is None else None
        self.target = "numpy" if self._engine is None else "c"
        self.backend = self.target  # the old name
        self.batch_lanes = None if self._engine is None else self._engine.batch_lanes()
        self._calls = {name: self._make(name, package, _arguments(name)) for name in package.FUNCTIONS}
        derived = R.derived_matrix(self.variant)
        if derived is not None and R.matrix_routine(derived[0]) not in self._calls:
            target, christoffel, base = (R.matrix_routine(v) for v in derived)
            self._calls[target] = _twice_minus(self._calls[christoffel], self._calls[base], target)
        self._matrix_calls = {v: self._calls[R.matrix_routine(v)] for v in self.coriolis_variants}
        self._matrix_calls[None] = self._matrix_calls[str(self.variant)]
        if self._engine is not None and self._engine.observer is not None:
            #: The momentum observer's whole step in C (see symne.MomentumObserver).
            self.MomentumObserver = observer_class(self._engine)
        # The fixed-argument methods, bound once: no method lookup or dispatch per call.
        for method, routine in (
            ("mass_matrix", "mass_matrix"),
            ("gravity_torques", "gravity_torques"),
            ("coriolis_vector", "coriolis_vector"),
            ("momentum", "momentum"),
            ("observer_terms", R.OBSERVER_TERMS),
            ("inverse_dynamics", "inverse_dynamics"),
        ):
            call = self._calls[routine]
            call.__doc__ = getattr(type(self), method).__doc__
            setattr(self, method, call)

    @property
    def threads(self) -> int:
        return self._threads[0]

    @threads.setter
    def threads(self, value) -> None:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ArgumentError(f"threads: expected a whole number >= 1, got {value!r}")
        # A one-item list the C calls read: set here, seen by every bound method at once.
        if not hasattr(self, "_threads"):
            self._threads = [1]
        self._threads[0] = min(int(value), 1024)  # the C caps it lower still

    def __repr__(self) -> str:
        return f"<CompiledDynamics of {self.robot.name!r}, variant {self.variant}, target {self.target}>"

    # --- calls -----------------------------------------------------------------------------

    def _make(self, name, package, arguments):
        if self._engine is None:
            return _numpy_call(self, getattr(package.numpy_backend, name), arguments)
        return _c_call(self, name, arguments, _output_shape(name, self.DOF))

    def _variant(self, variant, allowed=None):
        """The variant asked for, checked against what was compiled."""
        if variant is None:
            return self.variant
        v = Variant(variant)
        if str(v) not in (allowed or (str(self.variant),)):
            have = ", ".join(allowed or (str(self.variant),))
            raise ArgumentError(
                f"variant: this robot was compiled for NE* variant {self.variant} (here: {have}), got {v}; "
                f"symne.compile(robot, variant={str(v)!r}) compiles it"
            )
        return v

    # --- the numeric API --------------------------------------------------------------------
    # The fixed-argument methods below document the calls __init__ binds in their place.

    def mass_matrix(self, q):
        """Joint-space inertia matrix ``M(q)``, shape ``(..., N, N)``; see :func:`symne.mass_matrix`."""
        raise AssertionError("bound in __init__")  # pragma: no cover

    def gravity_torques(self, q):
        """Gravity torques ``g(q)``; see :func:`symne.gravity_torques`."""
        raise AssertionError("bound in __init__")  # pragma: no cover

    def coriolis_vector(self, q, qd):
        """Coriolis and centrifugal torques ``c(q, qd)``; see :func:`symne.coriolis_vector`."""
        raise AssertionError("bound in __init__")  # pragma: no cover

    def momentum(self, q, qd):
        """Generalized momentum ``p = M(q) qd``; see :func:`symne.momentum`."""
        raise AssertionError("bound in __init__")  # pragma: no cover

    def observer_terms(self, q, qd):
        """``[p, beta]`` with ``p = M qd`` and ``beta = C^T qd - g``, shape ``(..., 2, N)``."""
        raise AssertionError("bound in __init__")  # pragma: no cover

    def inverse_dynamics(self, q, qd, qdd):
        """``M qdd + c + g``, :meth:`rnea` with gravity (the name the control code asks for)."""
        raise AssertionError("bound in __init__")  # pragma: no cover

    def mass_matrix_derivative(self, q, qd):
        """Exact ``Mdot = C* + C*^T`` (skew-consistent ``C*``); see :func:`symne.mass_matrix_derivative`."""
        c = self._calls[R.matrix_routine(SKEW_CONSISTENT[0])](q, qd)
        return c + np.swapaxes(c, -1, -2)

    def coriolis_matrix(self, q, qd, variant=None):
        """``C*(q, qd)`` of a compiled variant (default: the robot's); see :func:`symne.coriolis_matrix`.

        ``variant`` is one of :attr:`coriolis_variants`.
        """
        call = self._matrix_calls.get(variant)  # None or a variant's name: no parsing per call
        if call is None:
            call = self._calls[R.matrix_routine(self._variant(variant, self.coriolis_variants))]
        return call(q, qd)

    def coriolis_transpose_qd(self, q, qd, method="dual", variant=None):
        """``C^T(q, qd) qd``; see :func:`symne.coriolis_transpose_qd`.

        ``method="sweeps"`` (the paper's N sweeps) is compiled for :attr:`variant` only.
        """
        if method == "dual":
            if variant is not None:
                Variant(variant)  # the library checks it even where it is not used
            return self._calls["coriolis_transpose_qd"](q, qd)
        if method != "sweeps":
            raise ArgumentError(f"method: expected 'dual' or 'sweeps', got {method!r}")
        # Component i is qd^T C*_i (paper, eq. 28): the N sweeps are the columns of C*.
        c = self._calls[R.matrix_routine(self._variant(variant))](q, qd)
        return np.einsum("...ji,...j->...i", c, np.asarray(qd, dtype=float))

    def rnea(self, q, qd, qdd, gravity=True):
        """Inverse dynamics ``M qdd + c (+ g)``; see :func:`symne.rnea`."""
        tau = self._calls["inverse_dynamics"](q, qd, qdd)
        return tau if gravity else tau - self._calls["gravity_torques"](q)

    def ne_star(self, q, qd, qd_a, qdd, variant=None, gravity=True):
        """``NE*(q, qd, qd_a, qdd)`` of :attr:`variant`; see :func:`symne.ne_star`."""
        self._variant(variant)
        tau = self._calls["passivity_torque"](q, qd, qd_a, qdd)
        return tau if gravity else tau - self._calls["gravity_torques"](q)

    def passivity_torque(self, q, qd, qd_r, qdd_r, variant=None):
        """``M qdd_r + C* qd_r + g`` in one NE* sweep; see :func:`symne.passivity_torque`."""
        if variant is not None:
            self._variant(variant)
        return self._calls["passivity_torque"](q, qd, qd_r, qdd_r)


def default_threads() -> int:
    """``$SYMNE_THREADS`` if set (a whole number >= 1), else the number of CPUs this process may use."""
    text = os.environ.get("SYMNE_THREADS", "").strip()
    if text:
        if not text.isdigit() or int(text) < 1:
            raise ArgumentError(f"SYMNE_THREADS: expected a whole number >= 1, got {text!r}")
        return int(text)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on every platform
        return max(1, os.cpu_count() or 1)


def _arguments(name) -> tuple[str, ...]:
    """The numeric API's names for a routine's arguments (used in the error messages)."""
    if name in ("mass_matrix", "gravity_torques"):
        return ("q",)
    if name == "inverse_dynamics":
        return ("q", "qd", "qdd")
    if name == "passivity_torque":  # the library's passivity_torque is its ne_star, and says so
        return ("q", "qd", "qd_a", "qdd")
    return ("q", "qd")


def _output_shape(name, n) -> tuple[int, ...]:
    if name == "mass_matrix" or name.startswith("coriolis_matrix_"):
        return (n, n)
    if name == R.OBSERVER_TERMS:
        return (2, n)
    return (n,)


def _twice_minus(christoffel, base, name):
    """``2 C_chr - C*_base``: the skew-consistent ``C*`` with no routine of its own (names.derived_matrix)."""

    def call(q, qd):
        out = christoffel(q, qd)
        out *= 2.0
        out -= base(q, qd)
        return out

    call.__name__ = call.__qualname__ = name
    return call


def _numpy_call(owner, fn, arguments):
    """A generated NumPy function behind the library's checks (NumPy passes NaN through)."""
    robot = owner.robot

    def call(*args):
        _, arrays = check_states(robot, dict(zip(arguments, args, strict=True)))
        return fn(*arrays.values())

    return call


def _c_call(owner, name, arguments, shape):
    """The checked C function of routine ``name``, as a Python function of the numeric API's arguments."""
    engine, robot, n = owner._engine, owner.robot, owner.DOF
    single, batch = engine.function(name), engine.function(name, batch=True)
    threaded = engine.threaded_batch(name)
    if threaded is not None:  # same arguments, the thread count first (see symne.compiled.vector)
        threads = owner._threads

        def batch(count, *arrays):
            return threaded(count, threads[0], *arrays)

    buffer, double = engine.ffi.from_buffer, engine.double
    one = (n,)

    def general(*args):
        shapes, arrays = check_states(robot, dict(zip(arguments, args, strict=True)), finite=False)
        rows = [np.ascontiguousarray(np.broadcast_to(a, shapes).reshape(-1, n)) for a in arrays.values()]
        count = rows[0].shape[0]
        out = _empty((count,) + shape)
        if shapes == one:
            status = single(*[buffer(double, r) for r in rows], buffer(double, out))
        else:
            status = batch(count, *[buffer(double, r) for r in rows], buffer(double, out)) if count else 0
        if status:
            raise not_finite(arguments[status - 1])
        return out.reshape(shapes[:-1] + shape)

    def fast(a):
        return type(a) is _ndarray and a.dtype is _F64 and a.shape == one and a.flags.c_contiguous

    # One function per arity: a control loop's call is then a few attribute tests and one C call.
    if len(arguments) == 1:

        def call(q):
            if fast(q):
                out = _empty(shape)
                if single(buffer(double, q), buffer(double, out)):
                    raise not_finite(arguments[0])
                return out
            return general(q)

    elif len(arguments) == 2:

        def call(q, qd):
            if fast(q) and fast(qd):
                out = _empty(shape)
                status = single(buffer(double, q), buffer(double, qd), buffer(double, out))
                if status:
                    raise not_finite(arguments[status - 1])
                return out
            return general(q, qd)

    elif len(arguments) == 3:

        def call(q, qd, qdd):
            if fast(q) and fast(qd) and fast(qdd):
                out = _empty(shape)
                status = single(
                    buffer(double, q), buffer(double, qd), buffer(double, qdd), buffer(double, out)
                )
                if status:
                    raise not_finite(arguments[status - 1])
                return out
            return general(q, qd, qdd)

    else:

        def call(q, qd, a, b):
            if fast(q) and fast(qd) and fast(a) and fast(b):
                out = _empty(shape)
                status = single(
                    buffer(double, q),
                    buffer(double, qd),
                    buffer(double, a),
                    buffer(double, b),
                    buffer(double, out),
                )
                if status:
                    raise not_finite(arguments[status - 1])
                return out
            return general(q, qd, a, b)

    call.__name__ = call.__qualname__ = name
    # One float64 state of shape (N,): straight into C from the fast-call extension, if it builds here.
    return engine.wrap(call, name, shape)
