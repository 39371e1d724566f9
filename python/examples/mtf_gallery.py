"""The MTF gallery's "uniform motion at 30°, 20 px" figure (reports/mtf/uniform-30.png), from
Python with matplotlib: the continuous |H|, the analytic pixel-grid |P| and the numeric |FFT| of
the rasterised PSF along the motion, and below, the gap between the last two against its
computed bound.

    pip install "./python[examples]"
    python3 python/examples/mtf_gallery.py            # writes uniform-30.png here

It checks what the figure shows before drawing it: every gap within its bound.
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import blurlab  # noqa: E402

SPEC = "uniform:length=20,angle=30"


def main(out: str = "uniform-30.png") -> None:
    # The gallery's section: 256 frequencies along the motion (30°) to the baseband's edge.
    m = blurlab.mtf_section(SPEC, points=256)
    gap = np.abs(m.numeric - m.grid)
    assert np.all(gap <= m.bound), "a gap beyond its bound"
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.4), height_ratios=[3, 2])
    top.plot(m.f, m.analytic, color="tab:blue", lw=2.5, label="analytic |H| (continuous)")
    top.plot(m.f, m.grid, color="tab:orange", lw=2, label="analytic pixel-grid |P|")
    top.plot(m.f, m.numeric, "o", ms=3.5, mfc="tab:orange", mec="black", mew=0.8, label="numeric |FFT| of rasterised PSF")
    top.set(title="uniform motion at 30°, 20 px", ylabel="MTF |H|", xlabel="frequency along 30° (cycles per pixel)")
    top.set_xlim(0, m.f[-1])
    top.set_ylim(0, 1.05)
    top.grid(True, which="both", alpha=0.4)
    top.legend(loc="upper right")
    # Exact zeros have no logarithm: not drawn, as in the gallery.
    shown = np.where(gap > 0, gap, np.nan)
    bottom.semilogy(m.f, shown, color="tab:red", lw=1.5, label="|numeric − grid|")
    bottom.semilogy(m.f, m.bound, color="tab:green", lw=2.5, label="bound")
    bottom.set(xlabel="frequency along 30° (cycles per pixel)", ylabel="error (exact zeros not drawn)")
    bottom.set_xlim(0, m.f[-1])
    bottom.grid(True, which="both", alpha=0.4)
    bottom.legend(loc="lower left")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"wrote {out}: {len(m.f)} frequencies, largest gap {np.nanmax(gap):.2e} against a bound of {m.bound.max():.2e}")


if __name__ == "__main__":
    main(*sys.argv[1:2])
