"""Every array a user might pass: float32, float64, uint8, uint16, Fortran order, non-contiguous
and reversed views give what the C-ordered float64 copy gives; everything else is refused with a
ValueError that names the argument."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import slanted_edge

import blurlab

EDGE = slanted_edge(80, 6.0, noise=0.002)


def views(a: np.ndarray):
    """The same values in other layouts: Fortran order, a strided view, a reversed view of a
    reversed copy."""
    fortran = np.asfortranarray(a)
    big = np.zeros((a.shape[0] * 2, a.shape[1] * 3) + a.shape[2:], dtype=a.dtype)
    big[::2, ::3] = a
    strided = big[::2, ::3]
    reversed_twice = np.ascontiguousarray(a[::-1, ::-1])[::-1, ::-1]
    return {"fortran": fortran, "strided": strided, "reversed": reversed_twice}


@pytest.mark.parametrize("layout", ["fortran", "strided", "reversed"])
def test_layouts_give_the_c_ordered_result(layout):
    a = views(EDGE)[layout]
    assert not a.flags.c_contiguous
    want = blurlab.sfr(EDGE)
    got = blurlab.sfr(a)
    assert np.array_equal(want.sfr, got.sfr) and want.angle == got.angle
    assert np.array_equal(blurlab.blur(a, "uniform:length=5").image, blurlab.blur(EDGE, "uniform:length=5").image)


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
@pytest.mark.parametrize("layout", ["fortran", "strided", "reversed"])
def test_integer_codes_in_any_layout(dtype, layout):
    codes = (EDGE * np.iinfo(dtype).max).astype(dtype)
    assert np.array_equal(blurlab.sfr(views(codes)[layout]).sfr, blurlab.sfr(codes).sfr)


def test_float32_is_its_float64_values():
    a32 = EDGE.astype(np.float32)
    assert np.array_equal(blurlab.sfr(a32).sfr, blurlab.sfr(a32.astype(np.float64)).sfr)


def test_codes_are_decoded_from_srgb_and_linear_takes_them_as_they_are():
    codes = np.array([[0, 64, 128, 255]], dtype=np.uint8)
    decoded = blurlab.blur(codes, kernel=[[1.0]], engine="direct").image
    v = codes / 255.0
    srgb = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    assert np.allclose(decoded, srgb, rtol=1e-6, atol=1e-9)
    linear = blurlab.blur(codes, kernel=[[1.0]], engine="direct", linear=True).image
    assert np.array_equal(linear, v)


def test_colour_and_alpha_channels():
    rgb = np.stack([EDGE, EDGE * 0.5, EDGE * 0.25], axis=-1)
    out = blurlab.blur(rgb, "uniform:length=7").image
    assert out.shape == rgb.shape
    for k in range(3):
        assert np.array_equal(out[..., k], blurlab.blur(rgb[..., k], "uniform:length=7").image)
    rgba = np.concatenate([rgb, np.ones(EDGE.shape + (1,))], axis=-1)
    # Opaque everywhere: premultiplying by 1 changes nothing.
    assert np.allclose(blurlab.blur(rgba, "uniform:length=7").image[..., :3], out, rtol=0, atol=1e-15)
    # Each colour channel measured on its own; y is the Rec. 709 luminance.
    assert blurlab.sfr(rgb, channel="g").mtf50 == blurlab.sfr(rgb[..., 1]).mtf50


@pytest.mark.parametrize(
    "value, message",
    [
        (np.zeros((16, 16), dtype=np.int64), "`image` dtype int64"),
        (np.zeros((16, 16), dtype=np.complex128), "`image` dtype complex128"),
        (np.zeros((16, 16), dtype=bool), "`image` dtype bool"),
        (np.array([["a", "b"]]), "`image` dtype <U1"),
        (np.zeros((16, 16, 5)), "`image` shape (16, 16, 5)"),
        (np.zeros((4,)), "`image` shape (4,)"),
        (np.zeros((0, 16)), "`image` shape (0, 16"),
        (np.full((16, 16), np.nan), "invalid `image` = NaN"),
        ([[1, 2], [3]], "invalid `image`"),
    ],
)
def test_bad_arrays_are_refused_naming_the_argument(value, message):
    with pytest.raises(ValueError) as e:
        blurlab.blur(value, "uniform:length=3")
    assert message in str(e.value)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: blurlab.sfr(EDGE, roi=(-1, 0, 16, 16)), "invalid `roi`"),
        (lambda: blurlab.sfr(EDGE, roi=(0, 0, 16)), "invalid `roi`"),
        (lambda: blurlab.sfr(EDGE, roi=(0, 0, 1.5, 16)), "invalid `roi`"),
        (lambda: blurlab.sfr(EDGE, roi=(2**64 - 1, 0, 16, 16)), "`roi`"),
        (lambda: blurlab.sfr(EDGE, channel="q"), "invalid `channel`"),
        (lambda: blurlab.sfr(EDGE, pitch=-3), "invalid `pitch`"),
        (lambda: blurlab.sfr(np.zeros((64, 64))), "invalid `image`"),
        (lambda: blurlab.check(np.zeros((3, 3, 3))), "`kernel` shape"),
        (lambda: blurlab.check(np.array([[1j]])), "`kernel` dtype"),
        (lambda: blurlab.blur(EDGE), "invalid `kernel`"),
        (lambda: blurlab.blur(EDGE, "uniform:length=3", kernel=[[1.0]]), "invalid `kernel`"),
        (lambda: blurlab.blur(EDGE, kernel=[[1.0]], boundary="mirror"), "invalid `boundary` = mirror"),
        (lambda: blurlab.blur(EDGE, kernel=[[1.0]], engine="fast"), "invalid `engine` = fast"),
        (lambda: blurlab.blur(EDGE, kernel=[[1.0]], kernel_origin=(3, 0)), "kernel_origin"),
        (lambda: blurlab.transfer("uniform:length=3", f=[np.nan]), "invalid `f`"),
        (lambda: blurlab.psf(), "invalid `specs`"),
        (lambda: blurlab.psf(3), "invalid `specs`"),
        (lambda: blurlab.render("no-such-scene"), "no-such-scene"),
        (lambda: blurlab.render("disc", reference=0), "invalid `reference` = 0"),
        (lambda: blurlab.render("disc", focal_plane=float("nan")), "invalid `focal_plane` = NaN"),
    ],
)
def test_bad_arguments_are_refused_naming_them(call, message):
    with pytest.raises(ValueError) as e:
        call()
    assert message in str(e.value)
