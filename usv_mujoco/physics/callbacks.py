"""Compiled control laws that the kernel's loop calls by address: how a driver runs inside the kernel.

The compiled loop (:func:`usv_mujoco.physics.kernel.advance_controlled`) knows no controller. Before each
control period it calls a C function at an address it is given, with this signature
(:data:`CONTROL_SIGNATURE`)::

    int64 law(int64 context, float64 t, float64 x, float64 y, float64 yaw, float64 u, float64 v, float64 r,
              int64 thruster_state)

``context`` is the address of the law's own int64 array (addresses and sizes of whatever it reads and
writes: its parameter record, its state, its setpoints), ``t`` [s] the vessel's time, (x, y [m] world ENU,
yaw [rad], u, v [m/s] body, r [rad/s]) its planar state, and ``thruster_state`` the address of the
vessel's (4, k) thruster state (rows: command, angle, thrust, saturated; see
:mod:`usv_mujoco.physics.forces.thrusters`), where the law writes its commands. It returns 0, or a
non-zero code for a failure (the loop then stops before the step).

A law is written once as a Python function decorated with :func:`control_law` (numba compiles it as a
C callback the first time its address is read, cached like the laws); the arrays it reads are views made
from the addresses with :func:`int64_array`, :func:`float64_array` and :func:`bytes_at`. The Python side of
a law hands the loop a :class:`CompiledControl`: the address, the context, and the arrays the context points
into (kept alive while the loop runs). Without numba there is no compiled loop and no law is compiled.

An **observer** records what a step did (the sensors' samples, a task's score) and is called the same way
after every physics step, with this signature (:data:`OBSERVER_SIGNATURE`)::

    int64 observe(int64 context, float64 t, int64 qpos, int64 qvel, int64 qacc, int64 qa, int64 va)

``t`` [s] the time the step ended at, ``qpos``, ``qvel``, ``qacc`` the addresses of MuJoCo's arrays (the
vessel's free joint at ``qa``, ``va``); it returns 0, or a non-zero code for a failure. It is written with
:func:`observer` and handed to the loop as a :class:`CompiledControl` too.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from usv_mujoco.physics import jit

__all__ = [
    "CONTROL_SIGNATURE",
    "OBSERVER_SIGNATURE",
    "CompiledControl",
    "bytes_at",
    "control_law",
    "float64_array",
    "int64_array",
    "observer",
    "observer_table",
]


@dataclass(frozen=True)
class CompiledControl:
    """A compiled control law ready for one call of the kernel's loop.

    Attributes:
        address: of the law's C callback (:func:`control_law`'s ``.address``).
        context: the law's int64 context array (its address, :attr:`context_address`, is the loop's
            ``context`` argument).
        keep: the arrays the context's addresses point into, alive as long as this object.
    """

    address: int
    context: np.ndarray
    keep: tuple = ()

    @classmethod
    def over(cls, address: int, *parts) -> CompiledControl:
        """The law at ``address`` with the context of ``parts`` in order: an array gives its data's address (and is
        kept alive), an integer itself (a length, a qpos address, a flag): the one list of what the law's
        ``int64_array(context, n)`` unpacks, so the addresses and the arrays kept cannot drift apart."""
        keep = tuple(p for p in parts if isinstance(p, np.ndarray))
        context = np.array([p.ctypes.data if isinstance(p, np.ndarray) else int(p) for p in parts], dtype=np.int64)
        return cls(address, context, keep)

    @cached_property
    def context_address(self) -> int:
        """The address of :attr:`context`'s data (read once: NumPy's ``ctypes.data`` costs a microsecond or
        two, and a task asks for it every control period)."""
        return int(self.context.ctypes.data)


def observer_table(observers) -> np.ndarray:
    """The (k, 2) int64 table of the compiled loop's observers: address and context address per row."""
    table = np.zeros((len(observers), 2), dtype=np.int64)
    for i, o in enumerate(observers):
        table[i] = (o.address, o.context_address)
    return table


CONTROL_SIGNATURE = None
OBSERVER_SIGNATURE = None
if jit.ENABLED:
    import numba
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    CONTROL_SIGNATURE = types.int64(
        types.int64, types.float64, types.float64, types.float64, types.float64, types.float64, types.float64,
        types.float64, types.int64,
    )  # fmt: skip
    OBSERVER_SIGNATURE = types.int64(types.int64, types.float64, types.int64, types.int64, types.int64, types.int64,
                                     types.int64)  # fmt: skip

    from numba.core import cgutils
    from numba.np.arrayobj import make_array, populate_array

    def _array_at(nbtype):
        """An intrinsic ``view(address, shape)``: the C-ordered array of ``nbtype`` of ``shape`` (an integer or
        a tuple of integers) at ``address``, owning nothing. Built in place rather than by ``numba.carray``,
        whose implementation needs numba's reference counting, which the callbacks are compiled without
        (:data:`usv_mujoco.physics.jit.NO_REFCOUNT`)."""

        @intrinsic
        def view(typingctx, address, shape):
            if isinstance(shape, types.Integer):
                ndim = 1
            elif isinstance(shape, types.BaseTuple) and all(isinstance(d, types.Integer) for d in shape):
                ndim = len(shape)
            else:
                return None
            array_type = types.Array(nbtype, ndim, "C")

            def codegen(context, builder, signature, args):
                address_value, shape_value = args
                shape_type = signature.args[1]
                if isinstance(shape_type, types.Integer):
                    dims = [context.cast(builder, shape_value, shape_type, types.intp)]
                else:
                    dims = [context.cast(builder, d, t, types.intp)
                            for d, t in zip(cgutils.unpack_tuple(builder, shape_value, ndim), shape_type)]  # fmt: skip
                item = context.get_abi_sizeof(context.get_data_type(nbtype))
                strides = [context.get_constant(types.intp, item)]
                for d in reversed(dims[1:]):
                    strides.insert(0, builder.mul(strides[0], d))
                array = make_array(array_type)(context, builder)
                data = builder.inttoptr(address_value, context.get_data_type(nbtype).as_pointer())
                populate_array(array, data=data, shape=cgutils.pack_array(builder, dims),
                               strides=cgutils.pack_array(builder, strides),
                               itemsize=context.get_constant(types.intp, item), meminfo=None)  # fmt: skip
                return array._getvalue()

            return array_type(address, shape), codegen

        return view

    @intrinsic
    def call_control(typingctx, law, context, t, x, y, yaw, u, v, r, thruster_state):
        """Call the control law at address ``law`` (the module docstring's signature); its return code."""
        sig = types.int64(types.int64, types.int64, *([types.float64] * 7), types.int64)

        def codegen(context_, builder, signature, args):
            i64, f64 = ir.IntType(64), ir.DoubleType()
            fnty = ir.FunctionType(i64, [i64, *([f64] * 7), i64])
            return builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))

        return sig, codegen

    @intrinsic
    def call_observer(typingctx, function, context, t, qpos, qvel, qacc, qa, va):
        """Call the observer at address ``function`` (the module docstring's signature); its return code."""
        sig = types.int64(types.int64, types.int64, types.float64, *([types.int64] * 5))

        def codegen(context_, builder, signature, args):
            i64, f64 = ir.IntType(64), ir.DoubleType()
            fnty = ir.FunctionType(i64, [i64, f64, *([i64] * 5)])
            return builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))

        return sig, codegen

    class _ControlLaw:
        """A control law (or an observer) compiled as a C callback when its address is first needed
        (importing the module that defines it compiles nothing, as for the ``@compiled`` laws)."""

        def __init__(self, fn, signature=None) -> None:
            self.py_func = fn
            self.signature = CONTROL_SIGNATURE if signature is None else signature
            self._compiled = None

        @property
        def compiled(self):
            """The numba ``cfunc`` (compiled, or loaded from the cache, on first use)."""
            if self._compiled is None:
                self._compiled = numba.cfunc(self.signature, cache=jit.CACHE_DIR is not None, **jit.NO_REFCOUNT)(
                    self.py_func
                )
            return self._compiled

        @property
        def address(self) -> int:
            """The C callback's address."""
            return self.compiled.address

    def control_law(fn):
        """``fn`` as a control law (the module docstring's signature), compiled on first use and cached;
        ``.address`` is the C callback's address."""
        return _ControlLaw(fn)

    def observer(fn):
        """``fn`` as an observer (the module docstring's signature), compiled on first use and cached;
        ``.address`` is the C callback's address."""
        return _ControlLaw(fn, OBSERVER_SIGNATURE)

    #: ``int64_array(address, n)``: the ``n`` int64 values at ``address`` (a view)
    int64_array = _array_at(types.int64)
    #: ``float64_array(address, shape)``: the float64 array of ``shape`` (an int or a tuple) at ``address`` (a
    #: C-ordered view)
    float64_array = _array_at(types.float64)
    #: ``bytes_at(address, n)``: the ``n`` bytes at ``address`` (a view; ``.view(DTYPE)[0]`` reads a record of
    #: ``n`` = itemsize)
    bytes_at = _array_at(types.uint8)

else:  # pragma: no cover - without numba there is no compiled loop to call a law

    def control_law(fn):
        fn.address = None
        return fn

    observer = control_law

    def _unavailable(*args):
        raise RuntimeError("compiled control laws need numba")

    int64_array = float64_array = bytes_at = call_control = call_observer = _unavailable  # type: ignore[assignment]
