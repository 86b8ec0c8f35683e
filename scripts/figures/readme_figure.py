"""Draw the README picture with ``gisif render``: four GISIFs of the synthetic five-point star.

The groups are the paper's (``--paper``), as in the README's caption.

``python scripts/figures/readme_figure.py [--out docs/star_gisifs.png]`` (headless, polyscope EGL).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

from common import ROOT
from gisif.app.cli import main as gisif



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "star_gisifs.png")
    args = parser.parse_args()
    fields = [arg for g in (1, 2, 3, 6) for arg in ("--field", f"gisif:{g}")]
    status = gisif(["render", str(ROOT / "data_synthetic" / "star.off"), *fields, "--grid", "--width", "360",
                    "--height", "360", "--paper", "--no-cache", "--force", "--out", str(args.out)])
    raise SystemExit(status)


if __name__ == "__main__":
    main()
