"""blurlab from Python: renders, models and verifies motion blur on numpy arrays.

The functions are the library's entry points, with the command line's meanings and messages:

>>> import blurlab
>>> p = blurlab.psf("uniform:length=10", "trapezoid:ramp=0.2")
>>> round(float(p.weights.sum()), 12), p.origin
(1.0, (0.5, 0.5))
>>> h = blurlab.transfer("uniform:length=8", f=[0.0, 0.125])
>>> [round(float(abs(x)), 12) for x in h]
[1.0, 0.0]

Every length is in pixels (x right, y down), every frequency in cycles per pixel, every picture
in linear light (``uint8``/``uint16`` arrays are sRGB codes and are decoded). A bad argument
raises ``ValueError`` with the message ``blurlab`` prints for it; long work (renders, large
blurs, fits) runs without the GIL and stops on Ctrl-C with ``KeyboardInterrupt``. Theory:
``docs/THEORY.md`` of the repository; the specs: ``blurlab specs``.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._arrays import as_array, kernel_plane, picture_planes, region, stack
from ._results import Blurred, Check, Fit, MtfSection, Plan, Psf, Render, Sfr

__version__: str = _native.__version__

__all__ = [
    "Blurred",
    "Check",
    "Fit",
    "MtfSection",
    "Plan",
    "Psf",
    "Render",
    "Sfr",
    "blur",
    "check",
    "memory_budget",
    "mtf_section",
    "psf",
    "read_picture",
    "render",
    "scenes",
    "set_memory_budget",
    "sfr",
    "sfr_edges",
    "transfer",
]

Origin = Tuple[float, float]


def _specs(specs: Sequence[str], name: str = "specs") -> List[str]:
    if not specs:
        raise ValueError(f"invalid `{name}`: expected at least one PSF spec, e.g. 'uniform:length=10'")
    for s in specs:
        if not isinstance(s, str):
            raise ValueError(f"invalid `{name}` item {s!r}: expected a spec string such as 'uniform:length=10'")
    return list(specs)


def psf(
    *specs: str,
    origin: Origin = (0.5, 0.5),
    supersample: int = 1,
    max_extent: int = 4096,
    reference: Optional[float] = None,
) -> Psf:
    """The PSF of a model given as specs (``blurlab psf SPECS``): a motion path, a shutter and
    optics, rasterised so that each weight is the exact integral of the PSF over its cell.

    ``origin`` is the sub-pixel position of displacement zero in ``[0, 1)²``; ``supersample``
    grid cells per pixel; ``reference`` the time from which displacement is measured.

    >>> p = blurlab.psf("uniform:length=4")
    >>> p.weights.shape, p.weights.round(3).tolist()
    ((1, 5), [[0.125, 0.25, 0.25, 0.25, 0.125]])
    """
    weights, text = _native.psf(_specs(specs), tuple(origin), int(supersample), int(max_extent), reference)
    side = json.loads(text)
    return Psf(
        weights=weights,
        origin=tuple(side["origin"]),
        pitch=side["pitch"],
        sum=side["sum"],
        centroid=tuple(side["centroid_px"]),
        error_bound=side["error_bound_l1"],
        sidecar=side,
    )


def transfer(
    *specs: str,
    f: Union[float, Sequence[float], np.ndarray],
    angle: float = 0.0,
    grid: bool = False,
    origin: Origin = (0.5, 0.5),
    supersample: int = 1,
    reference: Optional[float] = None,
) -> Union[np.ndarray, Tuple[np.ndarray, np.ndarray]]:
    """The transfer function at frequencies ``f`` (cycles per pixel) along ``angle`` degrees
    (from +x toward +y): the continuous ``H`` (complex, shaped as ``f``), or with ``grid=True``
    the pixel-grid transfer function that the rasterised PSF's DTFT equals, as ``(values,
    bounds)`` where each bound covers what its evaluation leaves out.

    >>> bool(abs(blurlab.transfer("uniform:length=8", f=0.125)) < 1e-12)
    True
    >>> values, bounds = blurlab.transfer("uniform:length=8", f=[0.1, 0.3], grid=True)
    >>> bool(np.all(bounds < 1e-9))
    True
    """
    fs = as_array(f, "f").astype(np.float64)
    t = np.deg2rad(float(angle))
    u, v = (fs * np.cos(t)).ravel(), (fs * np.sin(t)).ravel()
    values, bounds = _native.transfer(_specs(specs), u, v, bool(grid), tuple(origin), int(supersample), reference)
    shape = fs.shape
    if grid:
        return values.reshape(shape), bounds.reshape(shape)
    return values.reshape(shape)


def mtf_section(
    *specs: str,
    angle: Optional[float] = None,
    points: int = 256,
    origin: Origin = (0.5, 0.5),
    supersample: int = 1,
    reference: Optional[float] = None,
) -> MtfSection:
    """A model's MTF along ``angle`` degrees (default the motion's direction) at ``points``
    frequencies from 0 to the edge of the baseband square (``blurlab mtf --csv``): continuous,
    pixel-grid and numeric.

    >>> m = blurlab.mtf_section("uniform:length=12,angle=30", points=64)
    >>> bool(np.all(np.abs(m.numeric - m.grid) <= m.bound))
    True
    """
    angle = None if angle is None else float(angle)
    d = _native.mtf_section(_specs(specs), angle, int(points), tuple(origin), int(supersample), reference)
    return MtfSection(**d)


def blur(
    image: Any,
    *specs: str,
    kernel: Any = None,
    kernel_origin: Optional[Tuple[int, int]] = None,
    boundary: str = "reflect",
    tolerance: Optional[float] = None,
    engine: str = "auto",
    linear: bool = False,
) -> Blurred:
    """``image`` blurred in linear light by the PSF of ``specs`` or by ``kernel`` (rows are y;
    displacement zero at cell ``kernel_origin = (column, row)``, default the centre cell as
    OpenCV's and SciPy's; note that ``cv2.filter2D`` correlates: flip its kernel).

    The planner picks the fastest engine predicted to meet ``tolerance`` (the largest error
    relative to the image's peak; default below half a 16-bit step) unless ``engine`` names one.
    ``boundary`` is ``zero``, ``clamp``, ``reflect`` or ``wrap``. An alpha channel (the 2nd of
    two, the 4th of four) is premultiplied before and divided out after, as ``blurlab blur``
    does. The result is float64 in linear light, shaped as ``image``.

    >>> b = blurlab.blur(np.eye(64), "uniform:length=9")
    >>> b.image.shape, b.plan.engine == b.plan.planned, b.plan.predicted_error <= 5e-6
    ((64, 64), True, True)
    """
    planes, alpha, _ = picture_planes(image, "image", linear)
    if (kernel is None) == (not specs):
        raise ValueError("invalid `kernel`: expected PSF specs or kernel=, one of them")
    k = None
    if kernel is not None:
        k, _ = kernel_plane(kernel)
    elif kernel_origin is not None:
        raise ValueError("invalid `kernel_origin`: expected no value without kernel= (a PSF from specs places itself)")
    origin = None
    if kernel_origin is not None:
        origin = tuple(int(c) for c in kernel_origin)
        if len(origin) != 2 or min(origin) < 0:
            raise ValueError(f"invalid `kernel_origin` = {kernel_origin!r}: expected (column, row), whole numbers from 0")
    out, out_alpha, plan = _native.blur(
        planes,
        _specs(specs) if specs else None,
        k,
        origin,
        alpha,
        str(boundary),
        None if tolerance is None else float(tolerance),
        str(engine),
    )
    return Blurred(image=stack(out, out_alpha), plan=Plan(**plan))


def _sfr_result(d: Dict[str, Any], pitch: Optional[float]) -> Sfr:
    return Sfr(pitch=pitch, **d)


def _sfr_args(image: Any, channel: str, fit: int, linear: bool, pitch: Optional[float]):
    if channel not in ("y", "r", "g", "b"):
        raise ValueError(f"invalid `channel` = {channel!r}: expected one of 'y', 'r', 'g', 'b'")
    if pitch is not None and not (np.isfinite(pitch) and pitch > 0):
        raise ValueError(f"invalid `pitch` = {pitch}: expected a pixel pitch in micrometres, positive")
    planes, _, coded = picture_planes(image, "image", linear)
    return planes, coded


def sfr(
    image: Any,
    roi: Optional[Sequence[int]] = None,
    channel: str = "y",
    fit: int = 1,
    linear: bool = False,
    pitch: Optional[float] = None,
) -> Sfr:
    """The slanted-edge SFR of the edge in ``roi = (x, y, w, h)`` (``blurlab sfr --roi``), or,
    without ``roi``, of the one slanted edge the picture holds (found by itself). A picture of
    several edges (a chart) is refused here: ``sfr_edges`` measures each.

    ``channel`` is ``y`` (Rec. 709 luminance), ``r``, ``g`` or ``b``; ``fit`` 1 for a straight
    edge, 2 for a curved one; ``pitch`` the pixel pitch in micrometres (for cycles per mm).

    >>> y, x = np.mgrid[0:64, 0:64]
    >>> edge = np.clip(x + 1.0 - (32 + (y + 0.5 - 32) * np.tan(np.deg2rad(5))), 0, 1)
    >>> s = blurlab.sfr(edge)
    >>> round(s.angle, 2), s.mtf50 is not None
    (5.0, True)
    """
    planes, coded = _sfr_args(image, channel, fit, linear, pitch)
    edges = _native.sfr(planes, channel, region(roi), int(fit), coded)
    if len(edges) > 1:
        raise ValueError(
            f"invalid `roi` = None: the picture holds {len(edges)} slanted edges; give roi=(x, y, w, h) for one, or call sfr_edges() for all"
        )
    return _sfr_result(edges[0], pitch)


def sfr_edges(
    image: Any, channel: str = "y", fit: int = 1, linear: bool = False, pitch: Optional[float] = None
) -> List[Sfr]:
    """Every slanted edge of a picture (a chart's squares and bars), each found by itself and
    measured in a region about its middle, in the order ``blurlab sfr`` numbers them."""
    planes, coded = _sfr_args(image, channel, fit, linear, pitch)
    return [_sfr_result(d, pitch) for d in _native.sfr(planes, channel, None, int(fit), coded)]


def check(kernel: Any, *specs: str, origin: Origin = (0.5, 0.5)) -> Check:
    """A kernel from anywhere (rows are y, any sum) held against the model of ``specs`` with
    displacement zero at the sub-pixel ``origin`` (``blurlab check --model``); without specs,
    which family and parameters fit it best, and the check against that fit. A float32 kernel's
    rounding enters the bound.

    >>> k = blurlab.psf("uniform:length=12,angle=30").weights
    >>> blurlab.check(k, "uniform:length=12,angle=30").passed
    True
    >>> c = blurlab.check(k)
    >>> c.fits[0].family, round(c.fits[0].extent[0], 6)
    ('uniform', 12.0)
    """
    k, float32 = kernel_plane(kernel)
    d = _native.check(k, _specs(specs) if specs else None, tuple(origin), float32)
    d["fits"] = [Fit(**f) for f in d["fits"]]
    return Check(**d)


def render(
    scene: Union[str, os.PathLike],
    reference: Optional[int] = None,
    seed: int = 1,
    pixel_error: Optional[float] = None,
    probes: Optional[int] = None,
    max_variance: float = 0.5,
    band_displacement: float = 0.1,
    focal_plane: Optional[float] = None,
    max_resolution: Optional[int] = None,
) -> Render:
    """A built-in scene (``blurlab.scenes()``) or a scene file rendered end to end by the
    paper's method (``blurlab render SCENE``): with ``reference`` time samples, the
    distribution-ray-traced reference too; with ``pixel_error``, the hybrid render.

    >>> r = blurlab.render("disc", reference=4)
    >>> r.blurred.shape, r.summary["rmse_blurred"] < 0.1
    ((120, 160, 3), True)
    """
    args: List[Any] = [os.fspath(scene), reference, int(seed), pixel_error, probes, float(max_variance)]
    args += [float(band_displacement), focal_plane]
    if max_resolution is not None:
        args.append(int(max_resolution))
    d = _native.render(*args)
    images = {k: (stack(v) if isinstance(v, list) else v) for k, v in d.items() if k != "summary"}
    return Render(summary=json.loads(d["summary"]), **images)


def read_picture(path: Union[str, os.PathLike], layer: Optional[str] = None) -> np.ndarray:
    """A picture file in linear light, as ``blurlab`` reads it: PNG, JPEG and TIFF decoded from
    sRGB, OpenEXR as stored (``layer`` names one). ``(rows, columns)`` for grey, else
    ``(rows, columns, channels)`` with alpha last."""
    d = _native.read_picture(os.fspath(path), layer)
    return stack(d["planes"], d["alpha"])


def scenes() -> List[Tuple[str, str]]:
    """The built-in scenes, ``(name, what it shows)``."""
    return list(_native.scenes())


def set_memory_budget(size: Union[int, str]) -> None:
    """Sets the memory budget that every large allocation is checked against before it is
    made (``blurlab --max-memory``): bytes, or a size such as ``"512MiB"``; at least 1 MiB. Work
    predicted to need more raises ``ValueError`` before it starts. The default is half the
    machine's memory; the budget is one for the process."""
    _native.set_memory_budget(size)


def memory_budget() -> int:
    """The memory budget in bytes (see ``set_memory_budget``)."""
    return int(_native.memory_budget())
