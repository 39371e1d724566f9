"""The module's results are the command line's: the same PSF bits and sidecar, the same MTF
section, the same SFR curve and ESF, the same blurred picture, the same verdict, the same render."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import column, read_csv, run, slanted_edge, write_png

import blurlab
from blurlab._results import sci


def srgb_codes(linear: np.ndarray, bits: int) -> np.ndarray:
    """Linear light encoded as sRGB codes of `bits` bits."""
    c = np.clip(linear, 0.0, 1.0)
    v = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    top = (1 << bits) - 1
    return np.round(v * top).astype(np.uint16 if bits == 16 else np.uint8)


@pytest.mark.parametrize(
    "specs, flags, kwargs",
    [
        (["uniform:length=12,angle=30", "trapezoid:ramp=0.2"], [], {}),
        (["disc:radius=3.3"], ["--origin", "0.25,0.75", "--supersample", "3"], dict(origin=(0.25, 0.75), supersample=3)),
        (["accel:length=30"], [], {}),
        (["harmonic:amplitude=6,period=1,angle=45", "disc:radius=1.5"], [], {}),
    ],
)
def test_psf_weights_and_sidecar_are_the_cli_files(cli, tmp_path, specs, flags, kwargs):
    out = tmp_path / "p.npy"
    run(cli, "psf", *specs, "--out", out, *flags)
    p = blurlab.psf(*specs, **kwargs)
    want = np.load(out)
    assert want.dtype == p.weights.dtype == np.float64
    assert want.shape == p.weights.shape
    assert np.array_equal(want, p.weights), "the same bits"
    assert json.loads(out.with_suffix(".json").read_text()) == p.sidecar
    assert p.origin == tuple(p.sidecar["origin"]) and p.sum == p.sidecar["sum"]


def test_mtf_section_is_the_cli_csv(cli, tmp_path):
    specs = ["uniform:length=12,angle=30", "disc:radius=2"]
    run(cli, "mtf", *specs, "--out", tmp_path / "m.png", "--csv", tmp_path / "m.csv", "--points", 40)
    rows = read_csv(tmp_path / "m.csv")
    m = blurlab.mtf_section(*specs, points=40)
    for name in ["u", "v", "analytic", "grid", "numeric", "bound"]:
        assert np.array_equal(column(rows, name), getattr(m, name)), name


@pytest.mark.parametrize("bits, roi", [(16, None), (8, None), (16, (20, 10, 56, 70))])
def test_sfr_of_codes_is_the_cli_curve_and_esf(cli, tmp_path, bits, roi):
    codes = srgb_codes(slanted_edge(noise=0.004), bits)
    png = tmp_path / "edge.png"
    write_png(png, codes)
    flags = [] if roi is None else ["--roi", ",".join(map(str, roi))]
    run(cli, "sfr", png, "--csv", tmp_path / "c.csv", "--esf", tmp_path / "e.csv", *flags)
    s = blurlab.sfr(codes, roi=roi)
    curve = read_csv(tmp_path / "c.csv")
    assert np.array_equal(column(curve, "frequency"), s.frequency)
    assert np.array_equal(column(curve, "sfr"), s.sfr)
    assert np.array_equal(column(curve, "noise_sd"), s.noise_sd)
    esf = read_csv(tmp_path / "e.csv")
    assert np.array_equal(column(esf, "distance_px"), s.esf[0])
    assert np.array_equal(column(esf, "esf"), s.esf[1])
    # The picture read from the file is the picture decoded from the codes.
    assert np.array_equal(blurlab.read_picture(png), blurlab.blur(codes, kernel=[[1.0]], engine="direct").image)


def test_sfr_figures_are_the_cli_summary(cli, tmp_path):
    codes = srgb_codes(slanted_edge(blur=5), 16)
    png = tmp_path / "edge.png"
    write_png(png, codes)
    printed = run(cli, "sfr", png).stdout
    s = blurlab.sfr(codes)
    assert f"{s.angle:.3f}°" in printed
    assert f"MTF50 {s.mtf50:.4f}" in printed and f"MTF10 {s.mtf10:.4f}" in printed
    assert f"noise σ {sci(s.noise, 2)}" in printed


def test_blurred_picture_is_the_cli_output(cli, tmp_path):
    rgb = np.stack([slanted_edge(64, 4.0), slanted_edge(64, 7.0), slanted_edge(64, 10.0)], axis=-1)
    codes = srgb_codes(rgb, 16)
    png = tmp_path / "in.png"
    write_png(png, codes)
    out = tmp_path / "out.exr"
    run(cli, "blur", png, "--psf", "uniform:length=9,angle=20", "--engine", "direct", "--boundary", "clamp", "--out", out)
    b = blurlab.blur(codes, "uniform:length=9,angle=20", engine="direct", boundary="clamp")
    assert b.plan.engine == "direct"
    assert b.image.shape == rgb.shape
    assert np.array_equal(blurlab.read_picture(out), b.image.astype(np.float32).astype(np.float64))


def test_check_verdicts_are_the_cli_lines(cli, tmp_path):
    npy = tmp_path / "k.npy"
    run(cli, "psf", "uniform:length=12,angle=30", "--out", npy)
    kernel = np.load(npy)
    printed = run(cli, "check", npy).stdout
    c = blurlab.check(kernel)
    assert c.passed and f"verdict: {c.verdict}" in printed
    assert c.fits[0].family == "uniform" and abs(c.fits[0].extent[0] - 12) < 1e-6
    printed = run(cli, "check", npy, "--model", "uniform:length=13,angle=30", expect=1).stdout
    c = blurlab.check(kernel, "uniform:length=13,angle=30")
    assert not c.passed and f"verdict: {c.verdict}" in printed
    assert c.fits and c.fits[0].family == "uniform"


def test_render_is_the_cli_folder(cli, tmp_path):
    out = tmp_path / "disc"
    run(cli, "render", "disc", "--out", out)
    r = blurlab.render("disc")
    for layer in ["blurred", "instantaneous"]:
        want = blurlab.read_picture(out / "render.exr", layer=layer)
        assert np.array_equal(want, getattr(r, layer).astype(np.float32).astype(np.float64)), layer
    summary = json.loads((out / "summary.json").read_text())
    assert summary["layers"] == r.summary["layers"] and summary["width"] == r.summary["width"]
