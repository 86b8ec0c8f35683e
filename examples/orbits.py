"""Symmetry orbits: the points of a shape that its symmetries carry a vertex to.

    python examples/orbits.py [--k 60]

On the synthetic five-point star (group D5h, 20 elements) the detected orbit of a vertex is
compared with its exact orbit, the images of the vertex under the known vertex permutations.
"""

import argparse

import numpy as np

import gisif
from gisif.synthetic import star


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--k", type=int, default=60, help="eigenpairs")
    args = parser.parse_args()

    symmetric = star(2)
    a = gisif.analyze(symmetric.shape, k=args.k)
    tip = int(np.argmax(symmetric.shape.V[:, 0]))  # an arm's tip: an orbit of 5
    for source in (tip, 100, 400):
        found = set(a.orbit(source).ids.tolist())
        exact = set(symmetric.perms[:, source].tolist())
        print(f"vertex {source}: {len(found)} points found, {len(exact)} in its exact orbit, "
              f"{len(found & exact)} in both")


if __name__ == "__main__":
    main()
