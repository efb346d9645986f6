"""The offline design-map page (ngrve.design.page): the Pareto front, and the page in a real browser.

A small synthetic design map (3 tissues x 2 radii x a 3x3 grid of h/r and s/r, two failed runs
and one that stopped before separation) is written as one HTML file and opened in headless
Chromium (Debian's, driven by playwright): no console or page errors, no network request, the
tissue slider changes which traces are shown, hovering a map cell shows its figures. The
screenshot is kept as studies/report/design_page.png. `.ci/run` installs chromium and sets
NGRVE_REQUIRE_BROWSER=1, so there a missing browser fails instead of skipping.
"""

import math
import os
import re
from pathlib import Path

import pytest

from ngrve.design.page import DIV_ID, FAILED_LABEL, pareto_front, write_page
from ngrve.viz import find_browser

REPORT = Path(__file__).resolve().parents[1] / "studies" / "report"
TISSUES = {"neural": 0.001, "bowel": 0.01, "aorta": 0.1}  # E, MPa
TABLE2 = [{"r": 0.128, "h_over_r": 1.0, "s_over_r": 2.0, "label": "5"},
          {"r": 0.128, "h_over_r": 2.0, "s_over_r": 1.0, "label": "3"}]


def test_pareto_front_minimises_x_and_maximises_y():
    xs = [1.0, 2.0, 3.0, 2.5, 1.5, 4.0, math.nan]
    ys = [1.0, 3.0, 5.0, 2.0, 0.5, 5.0, 9.0]
    # (2.5, 2) is beaten by (2, 3); (1.5, 0.5) by (1, 1); (4, 5) by (3, 5); NaN is left out
    assert pareto_front(xs, ys) == [0, 1, 2]
    assert pareto_front([], []) == []
    assert pareto_front([1.0, 1.0], [2.0, 2.0]) == [0]  # of duplicates, one


def _points():
    points = []
    for tissue, E in TISSUES.items():
        for r in (0.064, 0.128):
            for h in (0.5, 1.0, 2.0):
                for s in (1.0, 2.0, 4.0):
                    failed = tissue == "neural" and h == 2.0 and s == 4.0
                    stopped = tissue == "bowel" and r == 0.064 and h == 0.5 and s == 1.0
                    sigma = math.nan if failed else E * 0.2 * h / s * (1 + r)
                    points.append(dict(
                        tissue=tissue, E=E, r=r, h_over_r=h, s_over_r=s,
                        status="failed" if failed else "done", ok=not (failed or stopped),
                        reason="solver diverged" if failed else "step budget" if stopped else "separated",
                        pull_off_stress=sigma, pull_off_stress_over_E=sigma / E,
                        work_of_separation=None if failed else 1e-5 * h,
                        stretch_preload=math.nan if failed else 1.05 + 0.01 * h,
                        stretch_peak=math.nan if failed else 1.1 + 0.1 * h + 0.05 / s,
                        mises_preload=0.1 * E, mises_peak=0.3 * E,
                        contact_fraction=0.4, backing_fraction=0.1 if s > 1 else 0.0,
                        accuracy="reading"))
    return points


def test_page_is_self_contained(tmp_path):
    html = write_page(_points(), tmp_path / "page.html", table2=TABLE2)
    text = Path(html).read_text(encoding="utf-8")
    assert "<script src" not in text and f'id="{DIV_ID}"' in text
    # plotly.js itself names map-tile servers and a topojson CDN as defaults (never fetched by
    # this page, which the browser test checks); outside the library no CDN may appear
    ours = re.sub(r"<script>/\*\*\s*\* plotly\.js v.*?</script>", "", text, flags=re.S)
    assert len(ours) < 0.5 * len(text)  # the library was found and cut out
    assert "cdn." not in ours and "http://" not in ours.replace("http://www.w3.org", "")


BROWSER = find_browser()


@pytest.mark.xdist_group("browser")
@pytest.mark.skipif(BROWSER is None and not os.environ.get("NGRVE_REQUIRE_BROWSER"),
                    reason="no Chromium on this machine")
def test_page_in_headless_chromium(tmp_path):
    sync_playwright = pytest.importorskip("playwright.sync_api").sync_playwright
    assert BROWSER is not None, "NGRVE_REQUIRE_BROWSER is set but no Chromium was found"
    html = write_page(_points(), tmp_path / "page.html", table2=TABLE2)
    errors, requests = [], []
    visible = f"() => document.getElementById('{DIV_ID}').data.map(t => t.visible === true)"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=BROWSER, args=["--no-sandbox", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.on("console", lambda m: m.type == "error" and errors.append(m.text))
            page.on("pageerror", lambda e: errors.append(str(e)))

            def offline(route):
                if not route.request.url.startswith(("file:", "data:", "blob:")):
                    requests.append(route.request.url)
                    return route.abort()
                return route.continue_()

            page.route("**/*", offline)
            page.goto(Path(html).as_uri())
            page.wait_for_selector(f"#{DIV_ID} .main-svg")
            before = page.evaluate(visible)
            title = page.locator(f"#{DIV_ID} .gtitle").text_content()
            assert "neural" in title and any(before) and not all(before)
            assert FAILED_LABEL in page.locator(f"#{DIV_ID} .legend").text_content()
            shot_before = page.screenshot()

            # hover a map cell of the first tissue: its figures appear
            box = page.locator(f"#{DIV_ID} .scatterlayer .trace .points path").first.bounding_box()
            page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)  # plotly's drag layer takes the events
            hover = page.wait_for_selector(f"#{DIV_ID} .hoverlayer .hovertext")
            assert "pull-off stress (kPa)" in hover.text_content()
            assert "backing fraction" in hover.text_content()
            page.mouse.move(1, 1)

            # the slider to the second tissue: click its tick on the rail
            page.locator(f"#{DIV_ID} .slider-tick-rect").nth(1).click(force=True)
            page.wait_for_function("([id, prev]) => document.getElementById(id).data"
                                   ".some((t, i) => (t.visible === true) !== prev[i])", arg=[DIV_ID, before])
            after = page.evaluate(visible)
            assert after != before and any(after)
            assert "bowel" in page.locator(f"#{DIV_ID} .gtitle").text_content()
            shot_after = page.screenshot()
            assert shot_after != shot_before
            REPORT.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(REPORT / "design_page.png"))
        finally:
            browser.close()
    assert not errors, errors
    assert not requests, requests
