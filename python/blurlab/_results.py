"""The result objects blurlab's functions return: plain frozen dataclasses of numpy arrays and
numbers, each field what the command line writes to its files or prints."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np


def sci(x: float, digits: int) -> str:
    """``x`` in scientific notation as the command line prints it (Rust's ``{:.Ne}``:
    ``9.01e-2``, ``4.0e11``), so that a verdict reads the same from both."""
    mantissa, exponent = f"{x:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


@dataclass(frozen=True)
class Psf:
    """A rasterised PSF: each weight is the exact integral of the PSF over its cell.

    ``weights`` is float64, rows are y (down), columns x (right); cell ``(i, j)`` covers
    ``[i, i+1) × [j, j+1)`` grid units. ``origin`` is displacement zero ``(x, y)`` in grid
    units, ``pitch`` pixels per grid unit (``1 / supersample``). ``sidecar`` is the JSON that
    ``blurlab psf --out f.npy`` writes beside the weights, as a dict.
    """

    weights: np.ndarray
    origin: Tuple[float, float]
    pitch: float
    sum: float
    centroid: Tuple[float, float]
    error_bound: float
    sidecar: Dict[str, Any]


@dataclass(frozen=True)
class MtfSection:
    """A model's MTF along one direction, as ``blurlab mtf --csv`` writes it: the continuous
    ``|H|`` (``analytic``), the analytic pixel-grid ``|P|`` (``grid``) and the rasterised PSF's
    own ``|P|`` (``numeric``, its exact DTFT), with ``bound`` on ``|numeric − grid|``; NaN where
    the model has no closed form. Frequencies in cycles per pixel."""

    u: np.ndarray
    v: np.ndarray
    f: np.ndarray
    analytic: np.ndarray
    grid: np.ndarray
    numeric: np.ndarray
    bound: np.ndarray


@dataclass(frozen=True)
class Plan:
    """The convolution engine that ran and why: ``engine`` (forced or the planner's),
    ``planned`` (the planner's choice), the ``predicted_error`` of the engine that ran (relative
    to the image's peak), every engine's ``estimates`` (``engine``, ``supported``, ``seconds``,
    ``error``), and ``explain``, the planner's reasoning as ``blurlab blur --explain`` prints
    it."""

    engine: str
    planned: str
    predicted_error: Optional[float]
    estimates: List[Dict[str, Any]]
    explain: str


@dataclass(frozen=True)
class Blurred:
    """A blurred picture (linear light, float64, the input's shape) and the plan that made it."""

    image: np.ndarray
    plan: Plan


@dataclass(frozen=True)
class Sfr:
    """A slanted-edge SFR (ISO 12233 e-SFR), as ``blurlab sfr --csv --esf`` writes it.

    ``frequency`` is along the edge normal, cycles per pixel; ``sfr`` is 1 at 0; ``noise_sd``
    the first-order standard deviation from the picture's estimated noise; ``interval95`` the
    half-width of the 95 % interval (noise plus the support cut's shift, THEORY §9.4).
    ``mtf50``, ``mtf50p``, ``mtf10`` and ``nyquist`` (the SFR at 0.5 cycles per pixel) are
    ``None`` where the curve does not reach them. ``angle`` is the edge's angle from the vertical
    (or, for a ``horizontal`` edge, the horizontal), degrees. ``esf`` and ``lsf`` are
    ``(distance from the edge along its normal in pixels, value)``. ``roi`` is the region
    measured, ``found`` the edge finder's record (``None`` when ``roi`` was given), ``warnings``
    what may bias the measurement. With ``pitch`` (micrometres), the ``*_per_mm`` figures are
    in cycles (line pairs) per mm.
    """

    frequency: np.ndarray
    sfr: np.ndarray
    noise_sd: np.ndarray
    interval95: np.ndarray
    cut_shift: np.ndarray
    mtf50: Optional[float]
    mtf50p: Optional[float]
    mtf10: Optional[float]
    nyquist: Optional[float]
    angle: float
    horizontal: bool
    rows: int
    noise: float
    window_bound: float
    max_gap: float
    esf: Tuple[np.ndarray, np.ndarray]
    lsf: Tuple[np.ndarray, np.ndarray]
    roi: Tuple[int, int, int, int]
    found: Optional[Dict[str, Any]]
    warnings: List[str]
    pitch: Optional[float] = None

    def per_mm(self, cycles_per_pixel: Optional[float]) -> Optional[float]:
        """A frequency in cycles per mm (``None`` without ``pitch`` or without a value)."""
        if cycles_per_pixel is None or self.pitch is None:
            return None
        return cycles_per_pixel * 1000.0 / self.pitch

    @property
    def cycles_per_mm(self) -> Optional[np.ndarray]:
        """``frequency`` in cycles per mm (``None`` without ``pitch``)."""
        return None if self.pitch is None else self.frequency * 1000.0 / self.pitch


@dataclass(frozen=True)
class Fit:
    """One motion family's best fit to a kernel: each estimate is ``(value, half-width of its
    95 % interval)``; ``spec`` is the fitted model in the spec language with its raster
    origin."""

    family: str
    model: str
    spec: str
    extent: Tuple[float, float]
    angle: Optional[Tuple[float, float]]
    origin: Tuple[Tuple[float, float], Tuple[float, float]]
    rms: float
    points: int


@dataclass(frozen=True)
class Check:
    """A kernel held against a model's pixel-grid transfer function (``blurlab check``).

    ``passed`` says whether ``| |FFT| − |P| |`` is within the bound a kernel of that model,
    stored that way, must meet at every frequency; ``worst`` is where the gap is largest
    relative to its bound, ``largest`` the largest gap (each ``u``, ``v``, ``gap``, ``bound``).
    ``fits`` are the families fitted, best first: the ones the check used when no model was
    given, or the diagnosis when a given model failed (empty when it passed).
    """

    passed: bool
    model: str
    worst: Dict[str, float]
    largest: Dict[str, float]
    sum: float
    negative: float
    fft: Tuple[int, int]
    method: str
    points: int
    fits: List[Fit] = field(default_factory=list)

    @property
    def verdict(self) -> str:
        """The verdict in words, as ``blurlab check`` prints it."""
        w = self.worst
        at = f"({w['u']:.4f}, {w['v']:.4f}) cycles/pixel"
        gap, bound = sci(w["gap"], 2), sci(w["bound"], 2)
        if self.passed:
            return f"the kernel is `{self.model}` within the bound at every frequency (closest {gap} against {bound} at {at})"
        return (
            f"the kernel is not `{self.model}`: at {at} the gap {gap} is {sci(w['gap'] / w['bound'], 1)} "
            f"times the bound {bound} a kernel of that model stored this way must meet"
        )


@dataclass(frozen=True)
class Render:
    """A scene rendered end to end (``blurlab render SCENE --out folder``): each image
    ``(rows, columns, 3)`` in linear light; ``time`` the exposure fraction covered by moving
    layers, ``depth`` the stationary layer's depth; ``reference`` (distribution ray traced),
    ``hybrid`` and ``hybrid_error`` (the paper's predicted error per pixel) when asked for;
    ``summary`` what ``summary.json`` holds (timings, RMSE, PSNR, each layer's blur)."""

    instantaneous: np.ndarray
    blurred: np.ndarray
    time: np.ndarray
    depth: np.ndarray
    summary: Dict[str, Any]
    reference: Optional[np.ndarray] = None
    hybrid: Optional[np.ndarray] = None
    hybrid_error: Optional[np.ndarray] = None
