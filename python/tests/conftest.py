"""What the tests share: the command line they hold the module equal to, and pictures written as
PNG files (by a few lines of zlib here, so that no imaging package is needed)."""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import zlib
from pathlib import Path
from typing import List

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `blurlab` program of this checkout: `$BLURLAB_BIN`, else the release build (built
    here if it is missing)."""
    given = os.environ.get("BLURLAB_BIN")
    if given:
        return Path(given)
    path = REPO / "target" / "release" / "blurlab"
    if not path.exists():
        cargo = shutil.which("cargo")
        assert cargo, "cargo is needed to build the command line the tests compare with"
        subprocess.run([cargo, "build", "--release", "-q", "-p", "blurlab-cli"], cwd=REPO, check=True)
    return path


def run(cli: Path, *args: object, expect: int = 0) -> subprocess.CompletedProcess:
    """Runs the command line; its exit status must be `expect`."""
    done = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
    assert done.returncode == expect, f"exit {done.returncode}: {done.stderr}"
    return done


def write_png(path: Path, codes: np.ndarray) -> None:
    """`codes` (uint8 or uint16; grey, or RGB in the last axis) as a PNG file, unfiltered."""
    depth = 16 if codes.dtype == np.uint16 else 8
    grey = codes.ndim == 2
    h, w = codes.shape[:2]
    samples = codes.astype(">u2" if depth == 16 else "u1")
    rows = b"".join(b"\x00" + samples[y].tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, depth, 0 if grey else 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def read_csv(path: Path) -> List[List[str]]:
    """A CSV file's rows (header first), `#` comments dropped."""
    return [line.split(",") for line in path.read_text().splitlines() if line and not line.startswith("#")]


def column(rows: List[List[str]], name: str) -> np.ndarray:
    """One column of `read_csv`'s rows as float64 (each value parsed exactly)."""
    k = rows[0].index(name)
    return np.array([float(r[k]) for r in rows[1:]])


def slanted_edge(size: int = 96, angle: float = 5.0, blur: int = 3, noise: float = 0.0, seed: int = 1) -> np.ndarray:
    """An area-sampled slanted edge (dark 0.2, light 0.7), box-blurred along x by `blur` pixels,
    with Gaussian noise of `noise`: linear light, float64."""
    tan = np.tan(np.deg2rad(angle))
    y, x = np.mgrid[0:size, 0:size].astype(float)
    at = size / 2 + (y + 0.5 - size / 2) * tan
    edge = 0.2 + 0.5 * np.clip(x + 1.0 - at, 0.0, 1.0)
    if blur > 1:
        kernel = np.ones(blur) / blur
        edge = np.array([np.convolve(np.pad(r, blur, mode="edge"), kernel, mode="same")[blur:-blur] for r in edge])
    return edge + np.random.default_rng(seed).normal(0.0, noise, edge.shape)
