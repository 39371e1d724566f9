"""Type stubs of the native module `blurlab._native` (python/src/*.rs). Users call the package
`blurlab`, whose functions are typed in their own source; these are its building blocks."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

F64 = npt.NDArray[np.float64]

def psf(
    specs: Sequence[str],
    origin: Tuple[float, float] = ...,
    supersample: int = ...,
    max_extent: int = ...,
    reference: Optional[float] = ...,
) -> Tuple[F64, str]: ...
def transfer(
    specs: Sequence[str],
    u: F64,
    v: F64,
    grid: bool = ...,
    origin: Tuple[float, float] = ...,
    supersample: int = ...,
    reference: Optional[float] = ...,
) -> Tuple[npt.NDArray[np.complex128], Optional[F64]]: ...
def mtf_section(
    specs: Sequence[str],
    angle: Optional[float] = ...,
    points: int = ...,
    origin: Tuple[float, float] = ...,
    supersample: int = ...,
    reference: Optional[float] = ...,
) -> Dict[str, F64]: ...
def blur(
    planes: Sequence[F64],
    specs: Optional[Sequence[str]] = ...,
    kernel: Optional[F64] = ...,
    kernel_origin: Optional[Tuple[int, int]] = ...,
    alpha: Optional[F64] = ...,
    boundary: str = ...,
    tolerance: Optional[float] = ...,
    engine: Optional[str] = ...,
) -> Tuple[List[F64], Optional[F64], Dict[str, Any]]: ...
def sfr(
    planes: Sequence[F64],
    channel_name: str = ...,
    roi: Optional[Tuple[int, int, int, int]] = ...,
    fit: int = ...,
    coded: bool = ...,
) -> List[Dict[str, Any]]: ...
def check(
    kernel: F64,
    specs: Optional[Sequence[str]] = ...,
    origin: Tuple[float, float] = ...,
    float32: bool = ...,
) -> Dict[str, Any]: ...
def render(
    scene: str,
    reference: Optional[int] = ...,
    seed: int = ...,
    pixel_error: Optional[float] = ...,
    probes: Optional[int] = ...,
    max_variance: float = ...,
    band_displacement: float = ...,
    focal_plane: Optional[float] = ...,
    max_resolution: int = ...,
) -> Dict[str, Any]: ...
def scenes() -> List[Tuple[str, str]]: ...
def decode_codes(codes: npt.NDArray[np.uint16], bits: int) -> Tuple[List[F64], Optional[F64]]: ...
def read_picture(path: str, layer: Optional[str] = ...) -> Dict[str, Any]: ...
def set_memory_budget(size: int | str) -> None: ...
def memory_budget() -> int: ...
