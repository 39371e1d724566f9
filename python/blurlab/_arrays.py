"""What a user passes, as the float64 planes the native module takes; and planes back as arrays.

A picture is ``(rows, columns)`` (grey) or ``(rows, columns, channels)`` with 1 to 4 channels
(grey, grey and alpha, RGB, RGBA: a second or fourth channel is alpha). Float arrays hold linear
light as they are; ``uint8`` and ``uint16`` arrays hold sRGB code values, decoded to linear light
exactly as the command line decodes a PNG of those codes (``linear=True`` takes the codes over
the range as linear light instead). Any order or stride is read in place where it is float64;
other dtypes are converted once. Anything else is refused with ``ValueError`` naming the
argument.
"""

from __future__ import annotations

from typing import List, Optional, Tuple

import numpy as np

from . import _native

#: Integer code widths the decoder knows.
_BITS = {np.dtype(np.uint8): 8, np.dtype(np.uint16): 16}


def as_array(value: object, name: str) -> np.ndarray:
    """``value`` as an ndarray, or ``ValueError`` naming ``name``."""
    try:
        return np.asarray(value)
    except (TypeError, ValueError) as e:
        raise ValueError(f"invalid `{name}`: expected a numpy array or nested sequence of numbers ({e})") from None


def _refuse_dtype(a: np.ndarray, name: str) -> None:
    if a.dtype.kind == "f" or a.dtype in _BITS:
        return
    hint = ""
    if a.dtype.kind in "iu":
        hint = " (convert: .astype(np.uint8) or .astype(np.uint16) for sRGB codes, .astype(float) for linear light)"
    raise ValueError(f"invalid `{name}` dtype {a.dtype}: expected float32, float64, uint8 or uint16{hint}")


def channels_of(a: np.ndarray, name: str) -> np.ndarray:
    """``a`` as ``(rows, columns, channels)``, checked."""
    if a.ndim == 2:
        a = a[:, :, np.newaxis]
    if a.ndim != 3 or not 1 <= a.shape[2] <= 4:
        raise ValueError(
            f"invalid `{name}` shape {a.shape}: expected (rows, columns) or (rows, columns, channels) with 1 to 4 channels"
        )
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"invalid `{name}` shape {a.shape}: expected at least one row and one column")
    return a


def picture_planes(
    image: object, name: str = "image", linear: bool = False
) -> Tuple[List[np.ndarray], Optional[np.ndarray], bool]:
    """The colour planes (linear light), the alpha plane if any, and whether the picture came
    from integer codes."""
    a = as_array(image, name)
    _refuse_dtype(a, name)
    a = channels_of(a, name)
    bits = _BITS.get(a.dtype)
    if bits is not None and not linear:
        colour, alpha = _native.decode_codes(np.ascontiguousarray(a, dtype=np.uint16), bits)
        return list(colour), alpha, True
    if bits is not None:
        a = a.astype(np.float64) / float((1 << bits) - 1)
    planes = [a[:, :, k].astype(np.float64, copy=False) for k in range(a.shape[2])]
    alpha = planes.pop() if len(planes) in (2, 4) else None
    return planes, alpha, bits is not None


def kernel_plane(kernel: object, name: str = "kernel") -> Tuple[np.ndarray, bool]:
    """A kernel as one float64 plane, and whether it was stored in float32 (its rounding enters
    `check`'s bound)."""
    a = as_array(kernel, name)
    if a.dtype.kind != "f":
        if a.dtype.kind in "iub":
            a = a.astype(np.float64)
        else:
            raise ValueError(f"invalid `{name}` dtype {a.dtype}: expected a real array")
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"invalid `{name}` shape {a.shape}: expected a 2-D array (rows are y)")
    return a.astype(np.float64, copy=False), a.dtype == np.float32


def stack(planes: List[np.ndarray], alpha: Optional[np.ndarray] = None) -> np.ndarray:
    """Planes back as one array: a single plane as it came (no copy), several as
    ``(rows, columns, channels)``."""
    every = list(planes) + ([alpha] if alpha is not None else [])
    if len(every) == 1:
        return every[0]
    return np.stack(every, axis=-1)


def region(roi: object) -> Optional[Tuple[int, int, int, int]]:
    """``roi`` as four whole numbers ``(x, y, w, h)``, or ``ValueError`` naming it."""
    if roi is None:
        return None
    try:
        values = [int(v) for v in roi]  # type: ignore[union-attr]
        exact = all(float(v) == float(u) for v, u in zip(values, roi))  # type: ignore[call-overload]
    except (TypeError, ValueError):
        values, exact = [], False
    if len(values) != 4 or not exact or min(values) < 0 or max(values) >= 1 << 64:
        raise ValueError(f"invalid `roi` = {roi!r}: expected four whole numbers (x, y, w, h) from 0 (pixels)")
    x, y, w, h = values
    return (x, y, w, h)
