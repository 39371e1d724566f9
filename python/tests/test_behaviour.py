"""How the module behaves as a Python citizen: Ctrl-C interrupts a long render and leaves the
module usable, long work runs without the GIL, errors carry the command line's messages, and the
docstrings' examples run."""

from __future__ import annotations

import doctest
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
from conftest import run

import blurlab

LONG_RENDER = textwrap.dedent(
    """
    import signal, sys, time
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import blurlab
    print("started", flush=True)
    start = time.monotonic()
    try:
        blurlab.render("fig7", reference=512)
        print("finished", flush=True)
    except KeyboardInterrupt:
        print(f"interrupted {time.monotonic() - start:.2f}", flush=True)
        r = blurlab.render("disc")
        print("usable", r.blurred.shape, flush=True)
    """
)


def test_ctrl_c_interrupts_a_long_render_and_the_module_stays_usable():
    child = subprocess.Popen([sys.executable, "-c", LONG_RENDER], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "started"
    time.sleep(1.0)
    child.send_signal(signal.SIGINT)
    # fig7's reference at 512 time samples takes minutes: a child that prints "interrupted"
    # (not "finished") was stopped by the signal. The timeout only keeps a broken build from
    # hanging the suite; nothing here measures speed.
    out, _ = child.communicate(timeout=600)
    assert "interrupted" in out and "finished" not in out, out
    assert "usable (120, 160, 3)" in out, out


def test_long_work_releases_the_gil():
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    t = threading.Thread(target=count)
    t.start()
    start = time.monotonic()
    blurlab.render("fig7")
    took = time.monotonic() - start
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < start + took]
    # Had the render held the GIL throughout, the counter could not have run during it (at
    # most the one tick it may have begun before the call): two or more show it ran alongside.
    assert len(during) >= 2, (len(during), took)


@pytest.mark.parametrize(
    "args, call",
    [
        (["psf", "uniform:length=nan", "--out", "x.npy"], lambda: blurlab.psf("uniform:length=nan")),
        (["psf", "wobble:size=3", "--out", "x.npy"], lambda: blurlab.psf("wobble:size=3")),
        (["psf", "uniform:length=3,speed=2", "--out", "x.npy"], lambda: blurlab.psf("uniform:length=3,speed=2")),
        (["psf", "disc:radius=1e9", "--out", "x.npy"], lambda: blurlab.psf("disc:radius=1e9")),
        (["psf", "uniform:length=3", "trapezoid:ramp=0.7", "--out", "x.npy"], lambda: blurlab.psf("uniform:length=3", "trapezoid:ramp=0.7")),
        (["render", "no-such-scene", "--out", "o"], lambda: blurlab.render("no-such-scene")),
    ],
)
def test_errors_are_the_command_lines(cli, tmp_path, args, call):
    printed = run(cli, *args, expect=2).stderr.strip()
    with pytest.raises(ValueError) as e:
        call()
    assert printed == f"error: {e.value}"


def test_docstring_examples_run():
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    tests = finder.find(blurlab, "blurlab", globs={"blurlab": blurlab, "np": np})
    assert sum(len(t.examples) for t in tests) >= 4
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0


def test_the_readme_python_example_runs(tmp_path, monkeypatch):
    from conftest import REPO

    text = (REPO / "README.md").read_text()
    start = text.index("```python\n") + len("```python\n")
    code = text[start : text.index("```", start)]
    monkeypatch.chdir(tmp_path)
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["s"].mtf50 is not None and scope["c"].passed and scope["r"].reference is not None


def test_the_memory_budget_refuses_work_up_front():
    before = blurlab.memory_budget()
    try:
        blurlab.set_memory_budget("2MiB")
        assert blurlab.memory_budget() == 2 << 20
        with pytest.raises(ValueError) as e:
            blurlab.blur(np.zeros((1024, 1024)), "uniform:length=9")
        assert "memory budget of 2.0 MiB" in str(e.value) and "blurlab.set_memory_budget" in str(e.value)
        for bad in ["lots", 1000, -1]:
            with pytest.raises(ValueError):
                blurlab.set_memory_budget(bad)
    finally:
        blurlab.set_memory_budget(before)
    assert blurlab.blur(np.zeros((1024, 1024)), "uniform:length=9").image.shape == (1024, 1024)
