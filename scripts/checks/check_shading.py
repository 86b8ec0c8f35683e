"""Check: how far a rendered surface's colours lie from the colour bar, for polyscope's lit materials and for the mild
light of ``gisif render`` (issue 38: under the default clay material a surface colour was not on the bar).

For the bundled star, creature, cup and octopus (k = 20, GISIF 1, viridis, 300 × 300 pixels, front view), each
surface pixel's CIE76 ΔE to the nearest of 64 viridis colours: its median and the share of pixels within ΔE 10,
for polyscope's materials (clay is its default) and for the flat colours darkened by the lighting of a grey clay pass
by up to ``light`` (``gisif.app.viewer.LIGHT``, chosen from this table as the largest value that keeps 90% of the
pixels of every shape within ΔE 10). Results: ``benchmarks/shading.{csv,json}``.

Run: ``python scripts/checks/check_shading.py [--out benchmarks]`` (needs EGL).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import ROOT, experiment_parser, write_rows

from gisif.analysis.pipeline import analyze
from gisif.app import viewer
from gisif.app.fields import colors, named_field
from gisif.app.figures import cielab
from gisif.shapes.io import read_shape

SHAPES = ("star", "creature", "cup", "octopus")
MATERIALS = ("clay", "wax", "candy", "ceramic")
LIGHTS = (0.15, 0.25, 0.35)
SIZE = (300, 300)


def distances(image: np.ndarray, bar: np.ndarray) -> np.ndarray:
    """ΔE of each surface pixel (not white background) of ``image`` to its nearest colour of ``bar`` (CIELAB)."""
    surface = (image < 0.97).any(axis=2)
    lab = cielab(image[surface])
    return np.sqrt(((lab[:, None, :] - bar[None, :, :]) ** 2).sum(axis=-1)).min(axis=1)


def main() -> int:
    import matplotlib

    args = experiment_parser(__doc__, ROOT / "benchmarks").parse_args()
    bar = cielab(matplotlib.colormaps["viridis"](np.linspace(0, 1, 64))[:, :3])
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        analyses = {name: analyze(read_shape(ROOT / "data_synthetic" / f"{name}.off"), k=20) for name in SHAPES}
    for name, a in analyses.items():
        f = named_field(a, "gisif:1")
        grey = np.tile(viewer.SHADING_GREY, (a.shape.n_vertices, 1))
        flat = viewer._shot(a.shape, colors(f), "front", SIZE, None, None, "flat")
        lit = viewer._shot(a.shape, grey, "front", SIZE, None, None, "clay")
        pictures = {material: viewer._shot(a.shape, colors(f), "front", SIZE, None, None, material)
                    for material in MATERIALS}
        pictures.update({f"flat, light {light}": np.clip(flat * (1 - light * (1 - viewer._shading(lit))), 0, 1)
                         for light in LIGHTS})
        for how, image in pictures.items():
            d = distances(image, bar)
            rows.append({"shape": name, "shading": how, "median_delta_e": round(float(np.median(d)), 2),
                         "within_10": round(float(np.mean(d < 10)), 3)})
            print(f"{name:9s} {how:18s} median ΔE {rows[-1]['median_delta_e']:5.1f}, within ΔE 10: "
                  f"{rows[-1]['within_10']:.3f}", flush=True)
    write_rows(rows, args.out, "shading")
    return 0


if __name__ == "__main__":
    sys.exit(main())
