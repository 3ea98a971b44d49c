"""Checks of parameters and arguments: pure functions that return the checked value or
raise a one-line ``ValueError`` naming the parameter and its value.

Two forms of name: a dataclass field is named ``where.name`` (``where`` the class, or the
class and the instance's name, ``"WindModel('gusty')"``), a function argument by its
``name`` alone. A value is printed with ``show`` (one line, also for arrays and integers
too long for ``repr``).

Real numbers are ``int`` and ``float`` (numpy's included), not booleans; vectors and
matrices are nested lists, tuples or numeric arrays of exactly the asked shape.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["MAX_DELAY_SAMPLES", "Vec3", "Mat3", "show", "is_real", "is_integer", "is_psd",
           "finite", "positive", "nonnegative", "integer", "flag", "one_of", "instance_of",
           "positive_argument", "nonnegative_integer", "signal_name", "as_vec3", "as_mat3"]

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]


#: Largest delay of a latency field, in loop samples (the vehicle's paths, the pose sensor).
MAX_DELAY_SAMPLES = 10_000


def show(value) -> str:
    """``repr(value)`` on one line, also for numpy arrays and integers too long to print."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    try:
        text = repr(value)
    except ValueError:  # an integer beyond sys.get_int_max_str_digits()
        text = f"<{type(value).__name__} too long to print>"
    return " ".join(text.splitlines())


def is_real(value) -> bool:
    """True for an int or float (numpy's included); False for booleans and everything else."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_integer(value) -> bool:
    """True for an int (numpy's included); False for booleans, floats and everything else."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def is_psd(matrix: np.ndarray, atol: float = 1e-12) -> bool:
    """True when the symmetric finite ``matrix`` has no eigenvalue below ``-atol``.

    The eigenvalues are computed on ``matrix / max|matrix|`` (and scaled back), so entries
    near the float range do not overflow.
    """
    scale = float(np.max(np.abs(matrix)))
    if scale == 0.0:
        return True
    return float(np.linalg.eigvalsh(matrix / scale).min()) * scale >= -atol


def _real_array(value, shape: tuple[int, ...]) -> np.ndarray | None:
    """``value`` as a float array of ``shape`` when every entry is a real number, else None.

    Entries may be non-finite (the caller says why that is wrong); an integer beyond the
    float range becomes ``inf``.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        return value.astype(float) if value.shape == shape else None

    def entries(v, depth: int):
        if depth == len(shape):
            if not is_real(v):
                raise TypeError
            try:
                return float(v)
            except OverflowError:
                return math.inf if v > 0 else -math.inf
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if not isinstance(v, (list, tuple)) or len(v) != shape[depth]:
            raise TypeError
        return [entries(x, depth + 1) for x in v]

    try:
        return np.array(entries(value, 0), dtype=float).reshape(shape)
    except TypeError:
        return None


def _describe(shape: tuple[int, ...]) -> str:
    if shape == ():
        return "a real number"
    if len(shape) == 1:
        return f"{shape[0]} real numbers (shape {shape})"
    return f"a {'x'.join(map(str, shape))} matrix of real numbers (shape {shape})"


def finite(where: str, name: str, value, shape: tuple[int, ...] = ()) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (``()``: a number).

    Raises
    ------
    ValueError
        ``"<where>.<name> must be <a real number | n real numbers (shape ...) | a rxc
        matrix ...>, got <value>"`` when ``value`` is not of that shape of real numbers,
        ``"... must be finite, got <value>"`` when an entry is infinite or NaN.
    """
    arr = _real_array(value, shape)
    if arr is None:
        raise ValueError(f"{where}.{name} must be {_describe(shape)}, got {show(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}.{name} must be finite, got {show(value)}")
    return arr


def positive(where: str, name: str, value, shape: tuple[int, ...] = ()) -> np.ndarray:
    """``finite`` with every entry ``> 0`` (``"... must be positive, got <value>"``)."""
    arr = finite(where, name, value, shape)
    if np.any(arr <= 0):
        raise ValueError(f"{where}.{name} must be positive, got {show(value)}")
    return arr


def nonnegative(where: str, name: str, value, shape: tuple[int, ...] = ()) -> np.ndarray:
    """``finite`` with every entry ``>= 0`` (``"... must be non-negative, got <value>"``)."""
    arr = finite(where, name, value, shape)
    if np.any(arr < 0):
        raise ValueError(f"{where}.{name} must be non-negative, got {show(value)}")
    return arr


def integer(where: str, name: str, value, low: int, high: int | None = None) -> int:
    """An integer (not a bool, not a float) in ``[low, high]`` (no upper bound for None).

    Raises
    ------
    ValueError
        ``"<where>.<name> must be an integer >= <low>, got <value>"`` or ``"... an integer
        from <low> to <high>, got <value>"``.
    """
    if not is_integer(value) or value < low or (high is not None and value > high):
        bounds = f">= {low}" if high is None else f"from {low} to {high}"
        raise ValueError(f"{where}.{name} must be an integer {bounds}, got {show(value)}")
    return int(value)


def flag(where: str, name: str, value) -> bool:
    """``True`` or ``False`` (numpy's included); ``"... must be True or False, got ..."``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{where}.{name} must be True or False, got {show(value)}")
    return bool(value)


def one_of(where: str, name: str, value, choices: tuple[str, ...]) -> str:
    """A string among ``choices``; ``"... must be one of <choices>, got <value>"``."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{where}.{name} must be one of {choices}, got {show(value)}")
    return value


def instance_of(where: str, name: str, value, kind: type, *, optional: bool = False):
    """``value`` when it is a ``kind`` (or None, if ``optional``).

    Raises
    ------
    ValueError
        ``"<where>.<name> must be a <Kind>, got <value>"`` (``"must be None or a <Kind>"``
        when ``optional``).
    """
    if isinstance(value, kind) or (optional and value is None):
        return value
    what = f"None or a {kind.__name__}" if optional else f"a {kind.__name__}"
    raise ValueError(f"{where}.{name} must be {what}, got {show(value)}")


def positive_argument(name: str, value):
    """A positive finite real number argument (a sample time, a cut-off, a time constant),
    returned as it is; ``"<name> must be positive and finite, got <value>"``."""
    try:
        ok = is_real(value) and math.isfinite(value) and value > 0
    except OverflowError:  # an integer beyond the float range
        ok = False
    if not ok:
        raise ValueError(f"{name} must be positive and finite, got {show(value)}")
    return value


def nonnegative_integer(name: str, value) -> int:
    """A non-negative integer, an integral float too (a seed, an index of a case or a
    realisation); ``"<name> must be a non-negative integer, got <value>"``."""
    if type(value) is int and value >= 0:  # the common case, before the generic checks
        return value
    if is_integer(value) and value >= 0:
        return int(value)
    if is_real(value) and math.isfinite(value) and value >= 0 and float(value).is_integer():
        return int(value)
    raise ValueError(f"{name} must be a non-negative integer, got {show(value)}")


def signal_name(name: str, value) -> str:
    """A base name of a vector signal (a Python identifier, as ``vec`` names ``x[0]``...);
    ``"<name> must be a signal base name, got <value>"``."""
    if not (isinstance(value, str) and value.isidentifier()):
        raise ValueError(f"{name} must be a signal base name, got {show(value)}")
    return value


def as_vec3(value) -> Vec3:
    """Convert a length-3 sequence of real numbers to a tuple of floats (for frozen fields)."""
    return tuple(float(v) for v in finite("as_vec3", "value", value, (3,)))


def as_mat3(value) -> Mat3:
    """Convert a 3x3 array-like of real numbers to a nested tuple of floats."""
    arr = finite("as_mat3", "value", value, (3, 3))
    return tuple(tuple(float(v) for v in row) for row in arr)
