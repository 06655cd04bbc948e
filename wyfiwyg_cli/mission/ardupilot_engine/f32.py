"""float32 arithmetic and the AP_Math helpers (AP_Math.h, AP_Math.cpp, vector2/3, control.cpp) as
ArduPilot computes them: numpy float32 scalars in the C++ operation order, libm's powf."""

from __future__ import annotations

import ctypes
import ctypes.util
import math
import warnings

import numpy as np

# np.float32 scalars keep float32 through arithmetic; Python float literals adapt to them (NEP 50), which
# matches ArduPilot's -fsingle-precision-constant build.
F32 = np.float32
_F0 = F32(0.0)
FLT_EPSILON = 1.1920928955078125e-07
M_PI = F32(math.pi)
GRAVITY_MSS = F32(9.80665)  # AP_Math/definitions.h
DEG_TO_RAD = M_PI / F32(180.0)  # (M_PI / 180.0f)
CDEG_TO_RAD = M_PI / F32(18000.0)  # (M_PI / 18000.0f)


_C_POWF: list = []  # [libm's powf or None], loaded on first use


def _load_powf():
    for name in ("libm.so.6", ctypes.util.find_library("m")):
        if name is None:
            continue
        try:
            powf = ctypes.CDLL(name).powf
        except (OSError, AttributeError):
            continue
        powf.restype = ctypes.c_float
        powf.argtypes = [ctypes.c_float, ctypes.c_float]
        return powf
    return None


def _powf(x, y) -> F32:
    """C powf: libm's own when it can be loaded (bit-exact with ArduPilot), else the double pow rounded."""
    if not _C_POWF:
        _C_POWF.append(_load_powf())
    if _C_POWF[0] is not None:
        return F32(_C_POWF[0](float(x), float(F32(y))))
    try:
        return F32(math.pow(float(x), float(F32(y))))
    except ValueError:  # negative base, non-integer exponent: NaN in C
        return F32(math.nan)
    except OverflowError:
        return F32(math.inf)


def _sinf(x) -> F32:
    return F32(math.sin(float(x)))


def _cosf(x) -> F32:
    return F32(math.cos(float(x)))


def _sqrt_f32(x) -> F32:
    # sqrtf / the double sqrt of ArduPilot's norm() rounded back to float: both are the correctly rounded root
    return F32(math.sqrt(float(x)))


class ArduPilotInternalError(RuntimeWarning):
    """Warned where ArduPilot would call INTERNAL_ERROR (the path is then left zero length, as there)."""


def _internal_error(msg: str) -> None:
    warnings.warn(msg, ArduPilotInternalError, stacklevel=3)


def _is_zero(x) -> bool:
    return abs(x) < FLT_EPSILON


def _is_positive(x) -> bool:
    return x >= FLT_EPSILON


def _is_negative(x) -> bool:
    return x <= -FLT_EPSILON


def _is_equal(a, b) -> bool:
    return abs(a - b) < FLT_EPSILON


def _MIN(a, b):  # noqa: N802 - AP_Math's MIN: `one < two ? one : two` (so a NaN second argument wins)
    return a if a < b else b


def _MAX(a, b):  # noqa: N802 - AP_Math's MAX: `one > two ? one : two`
    return a if a > b else b


def _safe_sqrt(x) -> F32:
    # isgreaterequal(val, 0) is false for NaN
    return _sqrt_f32(x) if x >= 0.0 else _F0


def _is_finite(x) -> bool:
    return math.isfinite(float(x))


# Vector3f / Vector2f as tuples of float32.  On SITL (and double-FPU boards) norm() is
# sqrt(double(sq(x) + sq(y, z))) with sq(y, z) summed in float, hence the mixed precision below.


def _v3_length(v) -> F32:
    x, y, z = v
    return _sqrt_f32(float(x * x) + float(y * y + z * z))


def _v3_length_squared(v) -> F32:
    x, y, z = v
    return x * x + y * y + z * z


def _v2_length(x, y) -> F32:
    return _sqrt_f32(x * x + y * y)


def _v3_is_zero(v) -> bool:
    return _is_zero(v[0]) and _is_zero(v[1]) and _is_zero(v[2])


def _v3(v) -> tuple[F32, F32, F32]:
    return (F32(v[0]), F32(v[1]), F32(v[2]))


def _kinematic_limit(direction, max_xy, max_z_pos, max_z_neg) -> F32:
    """AP_Math/control.cpp kinematic_limit: the speed/accel limit along a 3D direction."""
    if _is_zero(_v3_length_squared(direction)) or _is_zero(max_xy) or _is_zero(max_z_pos) or _is_zero(max_z_neg):
        return _F0
    max_xy = abs(max_xy)
    max_z_pos = abs(max_z_pos)
    max_z_neg = abs(max_z_neg)
    n = _v3_length(direction)  # direction.normalize()
    dx, dy, dz = direction[0] / n, direction[1] / n, direction[2] / n
    xy_length = _v2_length(dx, dy)
    if _is_zero(xy_length):
        # Pure vertical motion
        return max_z_pos if _is_positive(dz) else max_z_neg
    if _is_zero(dz):
        # Pure horizontal motion
        return max_xy
    slope = dz / xy_length
    if _is_positive(slope):
        if abs(slope) < max_z_pos / max_xy:
            return max_xy / xy_length
        return abs(max_z_pos / dz)
    if abs(slope) < max_z_neg / max_xy:
        return max_xy / xy_length
    return abs(max_z_neg / dz)
