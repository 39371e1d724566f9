"""Times SciPy, OpenCV and FFTW on the cases blurlab wrote (same images, same PSFs, same transform
sizes) and compares outputs.

Usage: peers.py DATA_DIR OUT_MD BLURLAB_CONVOLUTION_BINARY. Called by analysis/peers after
blurlab's own timings. The per-case tables time every tool once after another; the summary and the
FFTW table interleave blurlab (through the binary's `peers-time`) with the peer round by round,
because a shared machine's speed drifts by up to 2x over minutes.
"""
import json
import os
import platform
import sys
import subprocess
import tempfile
import time

import numpy as np
import scipy
import scipy.signal
import cv2
import pyfftw


# The f32 engines the summary times beside the planner's choice.
F32_ENGINES = ("fft32", "overlap-save32")

def median_time(fn, reps=9):
    ts = []
    out = None
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[len(ts) // 2], out


ROUNDS = 7


def fftw_plan(rows, cols, dtype):
    """FFTW's 2-D real forward transform (FFTW_MEASURE plan, one thread), ready to execute."""
    a = pyfftw.empty_aligned((rows, cols), dtype=dtype)
    a[:] = np.random.default_rng(7).random((rows, cols))
    plan = pyfftw.builders.rfft2(a, threads=1, planner_effort="FFTW_MEASURE", overwrite_input=False)
    plan()
    return plan.execute


def blurlab_time(binary, *args):
    """Median seconds of 5 runs (after a warm-up) of one blurlab timing, in its own process."""
    out = subprocess.run([binary, "peers-time", *args], check=True, capture_output=True, text=True)
    return float(out.stdout.strip())


def interleaved(mine, theirs):
    """ROUNDS rounds, each timing blurlab then the peer (medians of 5 each), so that both sides
    of every ratio see the same spell of a shared machine. Returns the median of blurlab's times,
    of the peer's, and the median, lowest and highest of the per-round ratios peer ÷ blurlab."""
    a, b, r = [], [], []
    for _ in range(ROUNDS):
        x = mine()
        y, _ = median_time(theirs, reps=5)
        a.append(x)
        b.append(y)
        r.append(y / x)
    med = lambda v: sorted(v)[len(v) // 2]
    return med(a), med(b), med(r), min(r), max(r)


def threads_label(t):
    return "one thread" if t == "1" else "all threads"


def targets(ratios, transforms):
    """The issue's targets for this report, each met or short by how much, and why where short."""
    out = ["## The targets", ""]
    choice = [x for x in ratios if x["choice"]]
    short = [x for x in choice if x["r"] < 1.2]
    out.append(f"**The planner's choice at least 1.2× faster than filter2D on every case, one thread and all**: "
               f"met in {len(choice) - len(short)} of {len(choice)}."
               + ("" if not short else " Short: " + "; ".join(
                   f"{x['case']} ({x['engine']}, {threads_label(x['threads'])}) {x['r']:.2f}×, "
                   f"{(1 - x['r'] / 1.2) * 100:.0f} % short (rounds {x['lo']:.2f}–{x['hi']:.2f})" for x in short) + "."))
    dense = [x for x in short if x["engine"] in ("fft", "overlap-save")]
    if dense:
        f64 = [t["ratio"] for t in transforms if t["precision"] == "f64"]
        out.append("")
        out.append("Why, on the dense cases: filter2D takes its DFT path there too (OpenCV uses it for kernels "
                   "of about 11 × 11 and larger), so both sides run tiled f64 transforms, and blurlab's raw "
                   f"transform already takes {min(f64):.2f}–{max(f64):.2f} of FFTW's time (table above): "
                   "what is left is the tiles' overlap and the passes around the transforms (copies, "
                   "transposes, the products), not the transform itself. The f32 engines' ratios are in "
                   "the rows under each case; their derived bound (about 3e-3 of the peak, THEORY §7.2) is "
                   "above the default tolerance, so the planner does not take them there.")
    if any(x["engine"] not in ("fft", "overlap-save") for x in short):
        out.append("")
        out.append("A short case run by a summing engine (running, lattice, sparse): its rounds are above; "
                   "no cause is claimed here.")
    disc = [x for x in ratios if x["engine"] in ("fft32", "overlap-save32") and x["case"].startswith("`disc")]
    if disc:
        out.append("")
        cells = "; ".join(f"{x['engine']} {threads_label(x['threads'])} {x['r']:.2f}× ({x['lo']:.2f}–{x['hi']:.2f})"
                          for x in disc)
        fft32 = [x for x in disc if x["engine"] == "fft32"]
        met = all(x["r"] >= 1.2 for x in fft32)
        out.append(f"**fft32 at least 1.2× faster than filter2D on 1024² ⊛ 64² dense**: {'met' if met else 'not met'} "
                   f"({cells}).")
        if not met:
            out.append("Why fft32 is short: it is the full-frame transform, whose 1152² spectra (5.3 MB in f32) "
                       "leave a core's L2, and the kernel's spectrum is a third full-frame transform; "
                       "overlap-save32 computes the same f32 convolution on 324² tiles that stay in cache.")
    if transforms:
        worst = max(transforms, key=lambda t: t["ratio"])
        out.append("")
        out.append(f"**The 2-D real transform within 1.3× of FFTW at the engines' sizes**: "
                   f"{'met' if worst['ratio'] <= 1.3 else 'not met'}, the worst ratio {worst['ratio']:.2f} "
                   f"({worst['size']}, {worst['precision']}).")
    out.append("")
    return out


def main(data, out_md, binary):
    meta = json.load(open(os.path.join(data, "cases.json")))
    cases = meta["cases"]
    lines = [
        "# blurlab against SciPy, OpenCV and FFTW",
        "",
        "Generated by `analysis/peers` (it builds its own virtual environment). Same images (random, "
        "values in [0, 1)) and the same PSFs (blurlab's rasterised kernels) for every tool; zero "
        "boundaries; output the same size as the input, anchored at the PSF's origin. Times are "
        "medians of 9 runs in one session on this machine "
        f"({os.cpu_count()} logical CPUs, Python {platform.python_version()}, NumPy {np.__version__}, "
        f"SciPy {scipy.__version__}, OpenCV {cv2.__version__}, pyFFTW {pyfftw.__version__}).",
        "",
        "Threads: SciPy's `fftconvolve`/`oaconvolve`/`convolve` run on one thread (scipy.fft's default "
        "`workers=1`); OpenCV is timed with `cv2.setNumThreads(1)` and with its default thread count; "
        "blurlab with one rayon thread and with all. *max diff* is the largest |output − blurlab's "
        "direct f64 sum| (relative to the image's peak, which is < 1). *planner* marks the engine "
        "`blurlab blur` picks at its default tolerance with the shipped cost constants.",
        "",
    ]
    summary = []
    ratios = []
    for c in cases:
        name = c["name"]
        img = np.load(os.path.join(data, f"{name}-image.npy"))
        psf = np.load(os.path.join(data, f"{name}-psf.npy"))
        ref = np.load(os.path.join(data, f"{name}-blurlab.npy"))
        ax, ay = c["anchor"]
        kh, kw = psf.shape
        h, w = img.shape

        def crop(full):
            return full[ay:ay + h, ax:ax + w]

        peers = {}
        peers["scipy.signal.fftconvolve"] = lambda: crop(scipy.signal.fftconvolve(img, psf, mode="full"))
        peers["scipy.signal.oaconvolve"] = lambda: crop(scipy.signal.oaconvolve(img, psf, mode="full"))
        if kh * kw <= 2000:  # SciPy's direct sum takes ~20 s at 1848 cells on 1024²
            peers["scipy.signal.convolve(direct)"] = lambda: crop(scipy.signal.convolve(img, psf, mode="full", method="direct"))
        flipped = np.ascontiguousarray(psf[::-1, ::-1])
        anchor = (kw - 1 - ax, kh - 1 - ay)

        def cv(threads):
            def run():
                cv2.setNumThreads(threads)
                return cv2.filter2D(img, -1, flipped, anchor=anchor, borderType=cv2.BORDER_CONSTANT)
            return run

        peers["cv2.filter2D (1 thread)"] = cv(1)
        peers["cv2.filter2D (default threads)"] = cv(-1)
        choice = c["planner"]["choice"]
        lines += [f"## `{c['spec']}` on {c['size']}² ({kw}×{kh} PSF)", "",
                  "| tool | time | ratio to blurlab fft (1 thread) | max diff |", "|---|---|---|---|"]
        base = c["timings"]["fft"]["one_thread_s"]
        for engine, t in c["timings"].items():
            mine = np.load(os.path.join(data, f"{name}-{engine}.npy"))
            diff = float(np.max(np.abs(mine - ref)))
            mark = " (planner)" if engine == choice else ""
            for label, key in [("1 thread", "one_thread_s"), (f"{c['threads']} threads", "all_threads_s")]:
                lines.append(f"| blurlab {engine}{mark} ({label}) | {t[key] * 1e3:.2f} ms | {t[key] / base:.2f} | {diff:.2e} |")
        measured = {}
        for label, fn in peers.items():
            t, out = median_time(fn)
            measured[label] = t
            diff = float(np.max(np.abs(out - ref)))
            lines.append(f"| {label} | {t * 1e3:.2f} ms | {t / base:.2f} | {diff:.2e} |")
        lines.append("")
        engines = [choice] + [e for e in F32_ENGINES if e in c["timings"] and e != choice]
        for engine in engines:
            cells = []
            for threads, cv_threads in (("1", 1), ("all", -1)):
                tb, tc, r, lo, hi = interleaved(lambda: blurlab_time(binary, "case", name, engine, threads), cv(cv_threads))
                cells.append(f"{tb * 1e3:.2f} ms | {tc * 1e3:.2f} ms | **{r:.2f}×** ({lo:.2f}–{hi:.2f})")
                ratios.append({"case": f"`{c['spec']}` on {c['size']}²", "engine": engine,
                               "choice": engine == choice, "threads": threads, "r": r, "lo": lo, "hi": hi})
            label = f"`{c['spec']}` on {c['size']}²" if engine == choice else f"↳ same case, {engine}"
            summary.append(f"| {label} | {engine} | " + " | ".join(cells) + " |")
    lines += ["## Summary: cv2.filter2D's time ÷ blurlab's", "",
              f"At the default tolerance ({cases[0]['planner']['tolerance']:g} of the peak) the planner's choice; "
              "the f32 engines as well (fft32, full frame; overlap-save32, cache-sized tiles), whose derived "
              "error bounds are far above their measured errors, so the planner picks them only at loose "
              "tolerances. Above 1 blurlab is faster. "
              f"Interleaved: {ROUNDS} rounds, each timing blurlab (in its own process, median of 5 after a "
              "warm-up) and then filter2D (median of 5); the ratio is the median of the rounds' ratios, "
              "with the lowest and highest in brackets, and the times are the medians of the rounds.", "",
              "| case | blurlab engine | blurlab, 1 thread | filter2D, 1 thread | ratio, 1 thread "
              "| blurlab, all threads | filter2D, all threads | ratio, all threads |",
              "|---|---|---|---|---|---|---|---|"] + summary + [""]
    lines += ["## The raw 2-D real transform against FFTW", "",
              "One thread, forward real-to-complex 2-D transform of a random array at the sizes blurlab's "
              "engines use on these cases (overlap-save tiles, 512² + 33, 1024² + 64, 2048² + 256), "
              "FFTW with `FFTW_MEASURE` plans through pyFFTW (`execute()` on prepared aligned arrays). "
              f"Interleaved as in the summary ({ROUNDS} rounds of blurlab then FFTW, medians of 5 each). "
              "Ratio = blurlab ÷ FFTW, the median of the rounds' ratios with the lowest and highest "
              "(below 1.3 meets the issue's target).", "",
              "| size (rows × columns) | blurlab f64 | FFTW f64 | ratio f64 | blurlab f32 | FFTW f32 | ratio f32 |",
              "|---|---|---|---|---|---|---|"]
    transforms = []
    for t in meta["transforms"]:
        n, m = t["rows"], t["columns"]
        cells = []
        for precision, dtype in (("f64", "float64"), ("f32", "float32")):
            plan = fftw_plan(n, m, dtype)
            tb, tw, r, lo, hi = interleaved(lambda: blurlab_time(binary, "transform", str(n), str(m), precision), plan)
            # interleaved gives peer ÷ blurlab; this table states blurlab ÷ FFTW.
            cells.append(f"{tb * 1e3:.3f} ms | {tw * 1e3:.3f} ms | **{1 / r:.2f}** ({1 / hi:.2f}–{1 / lo:.2f})")
            transforms.append({"size": f"{n} × {m}", "precision": precision, "ratio": 1 / r})
        lines.append(f"| {n} × {m} | " + " | ".join(cells) + " |")
    lines.append("")
    lines += targets(ratios, transforms)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(out_md)) or ".")
    with os.fdopen(fd, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, out_md)
    print(f"wrote {out_md}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
