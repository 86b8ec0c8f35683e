"""A mirror map, and a field carried through it from one side of the shape to the other.

    python examples/mirror_transfer.py [--k 60]

The synthetic bird has one exact mirror (its vertex permutation is known), so the map gisif finds
from the spectrum alone can be scored. The field carried over is the x coordinate: a function on
the shape, pulled back through the map T as f(T(x)) at x.
"""

import argparse

import numpy as np

import gisif
from gisif.synthetic import bird


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, default=60, help="eigenpairs")
    args = parser.parse_args()

    symmetric = bird(1)
    a = gisif.analyze(symmetric.shape, k=args.k)
    raw, refined = a.mirror(refine_k=2 * args.k)  # each vertex's partner, before and after refinement
    truth = symmetric.perms[1]  # the exact mirror of the synthetic shape
    for name, T in (("raw", raw), ("refined", refined)):
        print(f"{name} map: {np.mean(T == truth):.1%} of the vertices go to their exact mirror image")

    f = a.shape.V[:, 0]
    carried = f[refined]  # f pulled back through the refined map
    error = np.linalg.norm(carried - f[truth]) / np.linalg.norm(f - f.mean())
    print(f"x carried through the refined map: relative error {error:.2e} against the exact mirror")


if __name__ == "__main__":
    main()
