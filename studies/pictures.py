"""Pictures of the nominal pull-off for reports: the force-displacement curve with the pull-off
marked, the deformed section through the pillar coloured by sigma_zz at the peak (the paper's
Fig. 10), the interface opening and damage map at the peak, an offline webgui scene of the
peak state and, where Chromium is installed, its screenshot.

    python studies/pictures.py [--fast] [--history OUT.h5]

Writes studies/out/pictures/{curve,section,interface}.png, scene.html (and scene.png) from a
nominal wedge run (10 elements along the radius; --fast: 4), or from a given history file.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.simulate import simulate
from ngrve.viz import find_browser, plot_histories, plot_interface, plot_section, screenshot, write_scene

OUT = Path(__file__).resolve().parent / "out" / "pictures"


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--history", help="draw this history file instead of running")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if args.history:
        path = args.history
    else:
        path = OUT / "nominal.h5"
        n = 4 if args.fast else 10
        simulate(load_config(None, [f"mesh.elements_per_radius={n}", f"output.file={path}"]))
    h = open_history(path)
    peak = h.deformed("peak")
    files = {
        "curve": plot_histories([h], OUT / "curve.png"),
        "section": plot_section(peak, OUT / "section.png", window=3 * h.config.geometry.pillar_radius),
        "interface": plot_interface(h, "peak", OUT / "interface.png"),
        "scene": write_scene(peak, OUT / "scene.html"),
    }
    if find_browser():
        files["screenshot"] = screenshot(files["scene"], OUT / "scene.png")
    print(f"pull-off {h.pull_off_force * 1e3:.4f} mN per pillar; pictures in {OUT} "
          f"({time.perf_counter() - t0:.1f} s)")
    for key, value in files.items():
        print(f"  {key:<10} {value}")
    return {"files": files, "pull_off_force": h.pull_off_force}


if __name__ == "__main__":
    main()
