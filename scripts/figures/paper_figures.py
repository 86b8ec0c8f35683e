"""Regenerate the paper's figure set from our own shapes, headlessly, into one folder with an index page.

Synthetic shapes (always): star GISIFs (Figure 1), level sets with histograms (Figures 4–5), SFD
from a source (Figure 9), orbits on the wheel and the star (Figures 10–11), segmentations of the
octopus (Figure 12), the cone point cloud (Figure 3). Shared shapes when ../shared/data is present:
FAUST GISIFs (Figure 2), chameleon cloud (Figure 3), FAUST SFD and segmentation (Figures 9, 12).

``python scripts/figures/paper_figures.py [--out DIR] [--synthetic-only]`` writes PNGs and ``index.md``
(default ``experiments/paper_figures``). The committed gallery is
``python scripts/figures/paper_figures.py --synthetic-only --out docs/gallery``: the shared shapes carry no
licence for redistribution, so their figures are not committed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np

from common import ROOT, SHARED
from gisif import Params, analyze
from gisif.app.fields import named_field
from gisif.app.viewer import render
from gisif.shapes.io import read_shape
from gisif.symmetry.minima import neighbourhood_graph
from gisif.symmetry.applications.orbits import symmetry_orbit
from gisif.synthetic import as_point_cloud, cone, octopus, star, wheel

#: The paper's parameters (fixed ε = 0.1, first m GISIFs): this experiment reproduces the paper's.
PAPER = Params.paper()



def orbit_marks(analysis, source):
    return symmetry_orbit(analysis.sfe, neighbourhood_graph(analysis.shape), source).ids


def histogram_figure(analysis, groups, out: Path) -> None:
    """Figures 4–5: histograms of GISIF values (the level-set structure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(groups), figsize=(3.2 * len(groups), 2.6))
    for ax, g in zip(axes, groups):
        f = named_field(analysis, f"gisif:{g}")
        ax.hist(f.values, bins=50, color="tab:blue")
        ax.set_title(f.label, fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


def synthetic_figures(out: Path) -> list[tuple[str, str]]:
    entries = []
    s = analyze(star(3).shape, params=PAPER)
    render(s.shape, [named_field(s, f"gisif:{g}") for g in (1, 2, 3, 4, 6, 8)], out / "fig01_star_gisifs.png",
           size=(300, 300))
    entries.append(("fig01_star_gisifs.png", "Figure 1: the first GISIFs of the five-point star (D5h)"))
    render(s.shape, [named_field(s, f"gisif:{g}") for g in (2, 5, 9)], out / "fig04_star_levels.png", size=(300, 300),
           cmap="tab20c")
    histogram_figure(s, (2, 5, 9), out / "fig05_star_histograms.png")
    entries.append(("fig04_star_levels.png", "Figures 4–5: level structure of three GISIFs (banded colour map)"))
    entries.append(("fig05_star_histograms.png", "Figures 4–5: histograms of the same GISIFs"))
    source = 100
    render(s.shape, [named_field(s, "sfd", source)], out / "fig09_star_sfd.png", size=(400, 400), colorbar=True,
           marks=orbit_marks(s, source))
    entries.append(("fig09_star_sfd.png", "Figure 9: SFD from one vertex; red: its detected orbit (20 points)"))
    w = analyze(wheel(2).shape, params=PAPER)
    render(w.shape, [named_field(w, "sfd", 40), named_field(w, "sfd", 700)], out / "fig10_wheel_orbits.png",
           size=(380, 380),
           marks=[orbit_marks(w, 40), orbit_marks(w, 700)])
    entries.append(("fig10_wheel_orbits.png", "Figure 10: orbits on the 6-spoke wheel (D6h)"))
    sources = {"tip": int(np.argmax(s.shape.V[:, 0])), "generic": source}
    render(s.shape, [named_field(s, "sfd", v) for v in sources.values()], out / "fig11_star_orbits.png",
           size=(380, 380),
           marks=[orbit_marks(s, v) for v in sources.values()])
    entries.append(("fig11_star_orbits.png", "Figure 11: orbits of an arm tip (5) and a generic point (20)"))
    o = analyze(octopus(2).shape, params=PAPER)
    render(o.shape, [named_field(o, "labels:4"), named_field(o, "labels:8")], out / "fig12_octopus_segments.png",
           view="iso", size=(380, 380))
    entries.append(("fig12_octopus_segments.png", "Figure 12: symmetry-aware segmentation (K = 4, 8) of the octopus"))
    c = analyze(as_point_cloud(cone(2)).shape, params=PAPER)
    render(c.shape, [named_field(c, f"gisif:{g}") for g in (1, 2, 3)], out / "fig03_cone_cloud.png", view="iso",
           size=(300, 300))
    entries.append(("fig03_cone_cloud.png", "Figure 3: GISIFs on the cone point cloud (pbmh operator)"))
    return entries


def shared_figures(out: Path) -> list[tuple[str, str]]:
    entries = []
    faust = SHARED / "meshes" / "faust_000.off"
    if faust.is_file():
        a = analyze(read_shape(faust), params=PAPER)
        render(a.shape, [named_field(a, f"gisif:{g}") for g in (1, 2, 3, 5, 8)], out / "fig02_faust_gisifs.png",
               size=(260, 360))
        entries.append(("fig02_faust_gisifs.png", "Figure 2: GISIFs of FAUST 000"))
        render(a.shape, [named_field(a, "sfd", 412), named_field(a, "labels:6")], out / "fig09_faust_sfd_segments.png",
               size=(300, 400), marks=[orbit_marks(a, 412), None])
        entries.append(("fig09_faust_sfd_segments.png", "Figures 9, 12: SFD from a hand vertex and 6 segments"))
    chameleon = SHARED / "pointclouds" / "chameleon.xyz"
    if chameleon.is_file():
        c = analyze(read_shape(chameleon), params=PAPER)
        render(c.shape, [named_field(c, f"gisif:{g}") for g in (1, 2, 4)], out / "fig03_chameleon.png", view="side",
               size=(320, 320))
        entries.append(("fig03_chameleon.png", "Figure 3: GISIFs of the chameleon point cloud"))
    return entries


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "experiments" / "paper_figures")
    parser.add_argument("--synthetic-only", action="store_true", help="skip the shared shapes")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    entries = synthetic_figures(args.out)
    if not args.synthetic_only:
        entries += shared_figures(args.out)
    lines = ["# Gallery: the paper's figures, regenerated", "",
             "Made by `python scripts/figures/paper_figures.py` with `gisif render` (headless polyscope).", ""]
    lines += [f"## {caption}\n\n![{caption}]({name})\n" for name, caption in entries]
    (args.out / "index.md").write_text("\n".join(lines))
    print(f"wrote {len(entries)} figures and {args.out / 'index.md'}")


if __name__ == "__main__":
    main()
