"""Offline webgui scenes rendered in a real browser (headless Chromium, software WebGL).

A coarse nominal wedge run (4 elements along the radius) is drawn at its peak pull-off as a
self-contained HTML scene (viewer inlined, no network), deformed and undeformed; the
screenshots must show the model (non-white pixels), the colour bar (its hue steps along the
top rows) and differ between the deformed and undeformed states. `.ci/run` installs Debian's
chromium and sets NGRVE_REQUIRE_BROWSER=1, so there a missing browser fails instead of
skipping.
"""

import os

import numpy as np
import pytest

from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.simulate import simulate
from ngrve.viz import find_browser, screenshot, write_scene

# on one test worker, in file order: its screenshots share one run, a module fixture (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("browser")

BROWSER = find_browser()
if BROWSER is None and not os.environ.get("NGRVE_REQUIRE_BROWSER"):
    pytest.skip("no Chromium on this machine", allow_module_level=True)


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("browser")
    out = folder / "run.h5"
    simulate(load_config(None, ["mesh.elements_per_radius=4", f"output.file={out}"]))
    state = open_history(out).deformed("peak")
    images = {}
    for deformed in (True, False):
        html = write_scene(state, folder / f"scene-{deformed}.html", deformed=deformed)
        text = open(html, encoding="utf-8").read()
        assert "cdn.jsdelivr" not in text and "<script src" not in text  # self-contained
        png = screenshot(html, folder / f"scene-{deformed}.png", 800, 600, browser=BROWSER)
        import matplotlib.image

        images[deformed] = matplotlib.image.imread(png)[..., :3]
    return images


def test_scene_shows_the_model(shots):
    img = shots[True]
    assert img.shape[:2] == (600, 800)
    not_white = np.any(img < 0.95, axis=-1)
    assert not_white.mean() > 0.03, not_white.mean()


def test_scene_has_a_colour_bar(shots):
    top = shots[True][:40, :400]
    saturation = top.max(axis=-1) - top.min(axis=-1)
    coloured = top[saturation > 0.5]
    hues = {tuple(np.round(c * 4) / 4) for c in coloured}
    assert len(hues) >= 5, hues


def test_deformed_differs_from_undeformed(shots):
    changed = np.any(np.abs(shots[True] - shots[False]) > 0.1, axis=-1)
    assert changed.mean() > 0.005, changed.mean()
