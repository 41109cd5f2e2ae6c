"""Vectorisable ``log``, ``exp`` and ``power`` for the numba kernels (needs numba).

numba compiles ``x ** a`` and ``math.log``/``math.exp`` to calls into the C library, one element
at a time; LLVM cannot turn a loop over such calls into SIMD code (numba's SVML route needs an
SVML-patched LLVM, which the PyPI llvmlite wheels are not). The functions here are plain
arithmetic and bit operations, so a loop over plants that calls them vectorises. They follow
fdlibm's ``__ieee754_log`` and ``__ieee754_exp`` (the same coefficients, within 1 ulp each);
``power`` keeps log|x| in two parts and the product with the exponent exact, so it is within
2 ulp of numpy's ``np.power`` (``tests/test_fast_math.py``), as numpy's own ``power`` differs
from the C library's by rounding. Special inputs take the IEEE answers of ``pow`` through
selects, not branches.

``fast`` registers ``power``, ``sqrt`` and ``arccos`` as what ``pma_gym.model.ops``' ``power``,
``sqrt`` and ``arccos`` mean in compiled code.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types as nbt
from numba.extending import intrinsic


@intrinsic
def _bits(typingctx, x):  # float64 -> its int64 bit pattern (no conversion)
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return nbt.int64(nbt.float64), codegen


@intrinsic
def _from_bits(typingctx, i):  # int64 bit pattern -> float64
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return nbt.float64(nbt.int64), codegen


@intrinsic
def _llvm_sqrt(typingctx, x):  # LLVM's sqrt intrinsic: numba's np.sqrt calls the C library's sqrt
    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.sqrt", [ir.DoubleType()])
        return builder.call(fn, args)

    return nbt.float64(nbt.float64), codegen


_jit = numba.njit(cache=True, nogil=True, error_model="numpy", forceinline=True)

LN2_HI, LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
INV_LN2 = 1.44269504088896338700e00
SQRT2 = 1.4142135623730951
# fdlibm e_log.c: log(1+f) = f - f^2/2 + s*(f^2/2 + R(s^2)), s = f/(2+f)
LG1, LG2, LG3, LG4 = 6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01, \
    2.222219843214978396e-01
LG5, LG6, LG7 = 1.818357216161805012e-01, 1.531383769920937332e-01, 1.479819860511658591e-01
# fdlibm e_exp.c: exp(r) = 1 + r + r*c/(2 - c), c = r - r^2*P(r^2)
P1, P2, P3 = 1.66666666666666019037e-01, -2.77777777770155933842e-03, 6.61375632143793436117e-05
P4, P5 = -1.65339022054652515390e-06, 4.13813679705723846039e-08
_MIN_NORMAL = 2.2250738585072014e-308
_INF, _NAN = float("inf"), float("nan")
_TWO54 = 18014398509481984.0
_EXP_MAX, _EXP_MIN = 7.09782712893383973096e02, -7.45133219101941108420e02  # fdlibm's thresholds


@_jit
def sqrt(x):
    """np.sqrt of a float: NaN below zero, as numpy's (LLVM's sqrt instruction, vectorisable)."""
    return _llvm_sqrt(x)


@_jit
def exp_in_range(x):
    """exp(x) for -746 < x < 710 (fdlibm's reduction x = k*ln2 + r and rational form)."""
    kf = np.floor(x * INV_LN2 + 0.5)
    hi = x - kf * LN2_HI
    lo = kf * LN2_LO
    r = hi - lo
    t = r * r
    c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))))
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    k = np.int64(kf)
    k1 = k >> 1  # 2^k as 2^k1 * 2^(k - k1): both factors normal, one rounding for subnormal results
    return y * _from_bits((k1 + 1023) << 52) * _from_bits((k - k1 + 1023) << 52)


@_jit
def _split(x):  # Veltkamp's split: x = hi + lo, each with 26 significant bits (hi * hi exact)
    t = 134217729.0 * x  # 2^27 + 1
    hi = t - (t - x)
    return hi, x - hi


@_jit
def log_two_part(x):
    """log(x) = hi + lo for a finite x > 0: fdlibm's log with its leading sum kept exact, so that
    hi + lo carries about 2^-70 relative error instead of a rounding to double (``power`` needs
    that: an error of log x is multiplied by a)."""
    sub = x < _MIN_NORMAL
    x = x * _TWO54 if sub else x
    bits = _bits(x)
    m = _from_bits((bits & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)
    big = m > SQRT2
    m = m * 0.5 if big else m
    k = float((bits >> 52) - 1023 + (1 if big else 0)) - (54.0 if sub else 0.0)
    f = m - 1.0  # exact (Sterbenz)
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    r = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7))) + w * (LG2 + w * (LG4 + w * LG6))
    hfsq = 0.5 * f * f
    tail = k * LN2_LO - (hfsq - s * (hfsq + r))  # log(x) = k*LN2_HI + f + tail
    a = k * LN2_HI  # exact: LN2_HI has 32 significant bits, |k| < 2^11
    hi = a + f
    bb = hi - a
    lo = (a - (hi - bb)) + (f - bb)  # Knuth's two-sum: a + f = hi + lo exactly
    lo = lo + tail
    hi2 = hi + lo
    return hi2, lo - (hi2 - hi)


@_jit
def power(x, a):
    """x ** a for a float x and a float a: numpy's ``np.power`` inside the kernels.

    exp(a*log|x|) with log|x| in two parts and the product a*log|x| exact (Dekker), so the
    result is within about 1 ulp as the C library's pow. Special values as IEEE ``pow`` (0, inf,
    NaN, negative x with integer or other a), through selects only, so that a loop calling it
    stays vectorisable.
    """
    ax = abs(x)
    finite = ax > 0.0 and ax < _INF
    lh, ll = log_two_part(ax if finite else 1.0)
    e = a * lh
    ah, al = _split(a)
    hh, hl = _split(lh)
    e_lo = (((ah * hh - e) + ah * hl + al * hh) + al * hl) + a * ll  # a*(lh + ll) = e + e_lo
    ok = e > -746.0 and e < 710.0
    y = exp_in_range(e if ok else 0.0)
    y = y + y * (e_lo if ok else 0.0)  # exp(e + e_lo) = exp(e) * (1 + e_lo), |e_lo| < 1e-13
    y = _INF if e > _EXP_MAX else (0.0 if e < _EXP_MIN else y)
    is_int = a == np.floor(a)
    odd = is_int and np.floor(0.5 * a) != 0.5 * a
    if x < 0.0:  # finite or -inf: (-|x|)^a is real only for integer a
        y = (-y if odd else y) if is_int else _NAN
    at0 = 0.0 if a > 0.0 else (_INF if a < 0.0 else (1.0 if a == 0.0 else _NAN))
    at_inf = _INF if a > 0.0 else (0.0 if a < 0.0 else (1.0 if a == 0.0 else _NAN))
    y = at0 if ax == 0.0 else (at_inf if ax == _INF else y)
    if odd and (ax == 0.0 or ax == _INF) and _bits(x) < 0:  # -0 and -inf keep the sign
        y = -y
    y = y if x == x else (1.0 if a == 0.0 else _NAN)
    y = y if a == a else (1.0 if x == 1.0 else _NAN)
    return y


# fdlibm e_acos.c: acos(x) = pi/2 - (x + x*R(x^2)) near 0, 2*asin(sqrt((1 - |x|)/2)) beyond 0.5
PS0, PS1, PS2 = 1.66666666666666657415e-01, -3.25565818622400915405e-01, 2.01212532134862925881e-01
PS3, PS4, PS5 = -4.00555345006794114027e-02, 7.91534994289814532176e-04, 3.47933107596021167570e-05
QS1, QS2, QS3 = -2.40339491173441421878e00, 2.02094576023350569471e00, -6.88283971605453293030e-01
QS4 = 7.70381505559019352791e-02
PIO2_HI, PIO2_LO, PI = 1.57079632679489655800e00, 6.12323399573676603587e-17, 3.14159265358979311600e00


@_jit
def arccos(x):
    """np.arccos of a float (fdlibm's three ranges, all evaluated and selected): NaN outside [-1, 1]."""
    ax = abs(x)
    small = ax < 0.5
    z = x * x if small else (1.0 - ax) * 0.5
    p = z * (PS0 + z * (PS1 + z * (PS2 + z * (PS3 + z * (PS4 + z * PS5)))))
    q = 1.0 + z * (QS1 + z * (QS2 + z * (QS3 + z * QS4)))
    r = p / q
    near0 = PIO2_HI - (x - (PIO2_LO - x * r))
    s = _llvm_sqrt(z)
    below = PI - 2.0 * (s + (r * s - PIO2_LO))  # x < -0.5
    df = _from_bits(_bits(s) & -4294967296)  # s with the low 32 bits cleared
    c = (z - df * df) / (s + df)
    above = 2.0 * (df + (r * s + c))  # x > 0.5
    y = near0 if small else (below if x < 0.0 else above)
    y = 0.0 if x == 1.0 else (PI if x == -1.0 else y)
    return y if ax <= 1.0 else _NAN
