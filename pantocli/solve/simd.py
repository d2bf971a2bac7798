"""Explicit SIMD lanes for the batched solver's compiled kernels (numba).

A batch of B design points stores every unknown as B values side by side (``y[i, 0..B-1]``). The
kernels walk the lanes in chunks of ``W`` values held in one machine vector: ``Lanes(W)`` is a
numba type backed by an LLVM ``<W x double>``, with ``+ - *`` (a float operand is broadcast),
loads and stores. Why not numba's own vectoriser: the band sweeps are chains of dependent rows,
and the gain comes from carrying the last five rows of every lane in vector registers; numba's
loop vectoriser vectorises innermost loops only (the carried rows then go through memory), and
its SLP vectoriser, which could pack unrolled lanes, is off by default since numba 0.57 (it
miscompiled). Measured on this machine (10 403 rows): one forward sweep, single right-hand side
15.5 us; 4 lanes in one ``<4 x double>`` 17.9 us (3.5x the throughput); the same through numba's
loop vectoriser, 8 lanes, 93 us (1.4x).

The kernels are written once for a lane width marker ``LaneWidth(W)``; numba compiles one
specialisation per width: ``W = 1`` (a single run: plain scalar code, the five carried values in
scalar registers), ``W = 2`` and ``4`` (small batches), ``W = 8`` (eight lanes in one AVX-512
register where the processor has them; LLVM splits the vector into two AVX halves where it does
not) and ``W = 16`` (big batches: two 8-vectors, two independent chains a sweep, every shared
value loaded once for 16 lanes). Every operation rounds like
the scalar one (multiply and add may be fused to an FMA, as the scalar kernels allow), so a lane
gives the single run's numbers up to the order of operations.
"""

from __future__ import annotations

import operator

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import (
    NativeValue,
    intrinsic,
    models,
    overload,
    register_model,
    typeof_impl,
    unbox,
)

_FLAGS = ("contract",)   # allow fused multiply-add, nothing else (no reassociation)
_I32 = ir.IntType(32)


class LaneWidth:
    """Python-side marker: pass ``LaneWidth(4)`` to a kernel to compile its 4-lane version."""

    def __init__(self, w: int):
        if w not in (1, 2, 4, 8, 16):
            raise ValueError(f"lane width must be 1, 2, 4, 8 or 16 (given {w})")
        self.w = w

    def __repr__(self) -> str:
        return f"LaneWidth({self.w})"


class LaneWidthType(types.Type):
    def __init__(self, w: int):
        self.w = w
        # the vector layout is part of the name, so part of every cached kernel's signature: a
        # change of _HALF recompiles the kernels (numba's cache keys on kernels.py's own source)
        super().__init__(name=f"LaneWidth({w}, vectors of {min(w, _HALF)})")


class LanesType(types.Type):
    """W float64 values in one vector register."""

    def __init__(self, w: int):
        self.w = w
        super().__init__(name=f"Lanes({w})")


@register_model(LaneWidthType)
class _LaneWidthModel(models.OpaqueModel):
    pass


@register_model(LanesType)
class _LanesModel(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _lty(fe_type.w))


@typeof_impl.register(LaneWidth)
def _typeof_lane_width(val, c):
    return LaneWidthType(val.w)


@unbox(LaneWidthType)
def _unbox_lane_width(typ, obj, c):
    return NativeValue(c.context.get_constant_null(typ))


# widest vector used: 8 doubles, one AVX-512 register. Measured against a pair of 4-vectors (two
# independent chains a sweep), six pairs in turn on this machine: 8 pantograph variants 0.57 - 0.94x
# the time (median 0.9x), 8 catenary variants 0.87 - 1.22x (no gain: they stream per-lane factors);
# every result the same to the bit
_HALF = 8


def _vty(w: int) -> ir.VectorType:
    return ir.VectorType(ir.DoubleType(), w)


def _lty(w: int):
    """LLVM type of Lanes(w): one vector up to _HALF lanes, a struct of _HALF-vectors above it."""
    return _vty(w) if w <= _HALF else ir.LiteralStructType([_vty(_HALF)] * (w // _HALF))


def _parts(builder, v, w: int) -> list:
    return [v] if w <= _HALF else [builder.extract_value(v, k) for k in range(w // _HALF)]


def _join(builder, parts: list, w: int):
    if w <= _HALF:
        return parts[0]
    out = ir.Constant(_lty(w), ir.Undefined)
    for k, p in enumerate(parts):
        out = builder.insert_value(out, p, k)
    return out


def _splat(builder, x, w: int):
    v = builder.insert_element(ir.Constant(_vty(min(w, _HALF)), ir.Undefined), x, ir.Constant(_I32, 0))
    v = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(_I32, min(w, _HALF)), [0] * min(w, _HALF)))
    return _join(builder, [v] * max(1, w // _HALF), w)


def _data_ptr(context, builder, aryty, ary, idx):
    a = context.make_array(aryty)(context, builder, ary)
    return builder.gep(a.data, [idx])


def _load(builder, ptr, w: int):
    h = min(w, _HALF)
    parts = [builder.load(builder.bitcast(builder.gep(ptr, [ir.Constant(ir.IntType(64), k * h)]),
                                          _vty(h).as_pointer()), align=8) for k in range(max(1, w // _HALF))]
    return _join(builder, parts, w)


def _store(builder, v, ptr, w: int):
    h = min(w, _HALF)
    for k, p in enumerate(_parts(builder, v, w)):
        builder.store(p, builder.bitcast(builder.gep(ptr, [ir.Constant(ir.IntType(64), k * h)]),
                                         _vty(h).as_pointer()), align=8)


@intrinsic
def zeros(typingctx, width):
    """A vector of zeros."""
    w = width.w

    def codegen(context, builder, sig, args):
        return _join(builder, [ir.Constant(_vty(min(w, _HALF)), [0.0] * min(w, _HALF))] * max(1, w // _HALF), w)

    return LanesType(w)(width), codegen


@intrinsic
def splat(typingctx, width, x):
    """``x`` in every lane."""
    w = width.w

    def codegen(context, builder, sig, args):
        return _splat(builder, context.cast(builder, args[1], sig.args[1], types.float64), w)

    return LanesType(w)(width, x), codegen


@intrinsic
def load(typingctx, width, arr, idx):
    """W consecutive values of a C-contiguous float64 array from flat element index ``idx``."""
    w = width.w
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and arr.layout == "C"):
        return None

    def codegen(context, builder, sig, args):
        return _load(builder, _data_ptr(context, builder, sig.args[1], args[1], args[2]), w)

    return LanesType(w)(width, arr, idx), codegen


@intrinsic
def bload(typingctx, width, arr, idx):
    """``arr``'s value at flat element index ``idx`` (a C-contiguous float64 array) in every lane:
    ``splat(w, arr.flat[idx])`` without numba's negative-index wraparound, whose select on every
    index kept the compiler from stepping a row's pointer along the fused pass's loop."""
    w = width.w
    if not (isinstance(arr, types.Array) and arr.dtype == types.float64 and arr.layout == "C"):
        return None

    def codegen(context, builder, sig, args):
        return _splat(builder, builder.load(_data_ptr(context, builder, sig.args[1], args[1], args[2])), w)

    return LanesType(w)(width, arr, idx), codegen


@intrinsic
def iat(typingctx, arr, idx):
    """``arr.flat[idx]`` of a C-contiguous int64 array, without the negative-index wraparound."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and arr.layout == "C"):
        return None

    def codegen(context, builder, sig, args):
        return builder.load(_data_ptr(context, builder, sig.args[0], args[0], args[1]))

    return types.int64(arr, idx), codegen


@intrinsic
def store(typingctx, arr, idx, v):
    """Write the W values of ``v`` to flat element index ``idx`` of a C-contiguous float64 array."""
    if not (isinstance(v, LanesType) and isinstance(arr, types.Array) and arr.layout == "C"):
        return None
    w = v.w

    def codegen(context, builder, sig, args):
        _store(builder, args[2], _data_ptr(context, builder, sig.args[0], args[0], args[1]), w)
        return context.get_dummy_value()

    return types.void(arr, idx, v), codegen


def _binary(op: str):
    @intrinsic
    def impl(typingctx, a, b):
        if not (isinstance(a, LanesType) and isinstance(b, LanesType) and a.w == b.w):
            return None

        def codegen(context, builder, sig, args):
            f = getattr(builder, op)
            pa, pb = _parts(builder, args[0], a.w), _parts(builder, args[1], a.w)
            return _join(builder, [f(x, y, flags=_FLAGS) for x, y in zip(pa, pb)], a.w)

        return a(a, b), codegen

    return impl


_vadd, _vsub, _vmul = _binary("fadd"), _binary("fsub"), _binary("fmul")


@intrinsic
def fnmadd(typingctx, a, b, c):
    """``c - a * b`` rounded once (one fused multiply-add), whatever LLVM would contract around it:
    written where an expression must round as a longer one did (a term dropped that was zero)."""
    if not (isinstance(a, LanesType) and a == b == c):
        return None

    def codegen(context, builder, sig, args):
        w = min(a.w, _HALF)
        fma = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_vty(w), [_vty(w)] * 3),
                                             f"llvm.fma.v{w}f64")
        parts = [_parts(builder, v, a.w) for v in args]
        return _join(builder, [builder.call(fma, [builder.fneg(x), y, z]) for x, y, z in zip(*parts)], a.w)

    return a(a, b, c), codegen


@intrinsic
def _broadcast(typingctx, like, x):
    w = like.w

    def codegen(context, builder, sig, args):
        return _splat(builder, context.cast(builder, args[1], sig.args[1], types.float64), w)

    return LanesType(w)(like, x), codegen


@intrinsic
def _vneg(typingctx, a):
    def codegen(context, builder, sig, args):
        return _join(builder, [builder.fneg(x, flags=_FLAGS) for x in _parts(builder, args[0], a.w)], a.w)

    return a(a), codegen


def _lanes_op(vop):
    def typer(a, b):
        la, lb = isinstance(a, LanesType), isinstance(b, LanesType)
        if la and lb:
            return lambda a, b: vop(a, b)
        if la and isinstance(b, (types.Float, types.Integer)):
            return lambda a, b: vop(a, _broadcast(a, b))
        if lb and isinstance(a, (types.Float, types.Integer)):
            return lambda a, b: vop(_broadcast(b, a), b)
        return None

    return typer


overload(operator.add)(_lanes_op(_vadd))
overload(operator.sub)(_lanes_op(_vsub))
overload(operator.mul)(_lanes_op(_vmul))


@overload(operator.neg)
def _neg(a):
    if isinstance(a, LanesType):
        return lambda a: _vneg(a)
    return None


def _abs_reduction(w: int, cmp: str, start: float):
    """Codegen of a reduction of ``|lane|`` over the lanes of a Lanes(w) value: the lane that
    compares ``cmp`` (">" largest, "<" smallest) against the running one, from ``start`` (an
    ordered comparison: NaN lanes are ignored)."""

    def codegen(context, builder, sig, args):
        fabs = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.DoubleType(), [ir.DoubleType()]),
                                              "llvm.fabs.f64")
        out = ir.Constant(ir.DoubleType(), start)
        for part in _parts(builder, args[0], w):
            for e in range(min(w, _HALF)):
                x = builder.call(fabs, [builder.extract_element(part, ir.Constant(_I32, e))])
                out = builder.select(builder.fcmp_ordered(cmp, x, out), x, out)
        return out

    return codegen


@intrinsic
def absmax(typingctx, v):
    """The largest ``|lane|`` of ``v`` (NaN lanes are ignored by the comparison)."""
    if not isinstance(v, LanesType):
        return None
    return types.float64(v), _abs_reduction(v.w, ">", 0.0)


@intrinsic
def maxabs(typingctx, acc, v):
    """Lane by lane ``max(acc, |v|)``: a running peak kept off a sweep's chain of rows."""
    if not (isinstance(acc, LanesType) and isinstance(v, LanesType) and acc.w == v.w):
        return None
    w = v.w

    def codegen(context, builder, sig, args):
        h = min(w, _HALF)
        vt = _vty(h)
        fabs = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vt, [vt]), f"llvm.fabs.v{h}f64")
        out = []
        for a, x in zip(_parts(builder, args[0], w), _parts(builder, args[1], w), strict=True):
            ax = builder.call(fabs, [x])
            out.append(builder.select(builder.fcmp_ordered(">", ax, a), ax, a))
        return _join(builder, out, w)

    return acc(acc, v), codegen


@intrinsic
def absmin(typingctx, v):
    """The smallest ``|lane|`` of ``v`` (NaN lanes ignored): the smallest of the lanes' peaks, so
    that a lane's tolerance is never set by another lane's (a diverging one's) size."""
    if not isinstance(v, LanesType):
        return None
    return types.float64(v), _abs_reduction(v.w, "<", float("inf"))


@intrinsic
def cycles(typingctx):
    """The processor's cycle counter (``llvm.readcyclecounter``: the time-stamp counter on x86; 0
    where the target has none). For the stage breakdown of the time loop, a few tens of cycles
    a call."""

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.IntType(64), []),
                                            "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


__all__ = ["LaneWidth", "LanesType", "absmax", "absmin", "bload", "cycles", "iat", "load", "maxabs", "splat", "store",
           "zeros"]
