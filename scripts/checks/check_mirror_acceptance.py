"""Check: the mirror acceptance as a classifier, fitted on one half of the shared shapes and scored on the other.

Reads ``benchmarks/mirror_candidates.json`` (``check_mirror_candidates.py``: every refined candidate and every final
map of the mirror search on the 73 shared FAUST/TOSCA shapes, with its ground-truth hit rate and the
ground-truth-free signals of ``gisif.symmetry.maps.measures.map_signals``). A map is right when its hit rate is at
least ``GOOD_HIT_RATE``. For each half (by FAUST subject and TOSCA class, ``common.shape_half``): an L2-regularized
logistic regression over ``gisif.symmetry.mirror.acceptance.FEATURES`` (standardized) is fitted on that half's
refined candidates and final maps that pass the report's other tests (``eligible``: the maps it decides about);
its threshold is the lowest probability at which none of that half's wrong final maps is accepted (at least 0.5);
then the other half's final maps are classified: right maps accepted, wrong maps accepted (false accepts), the
ROC's area, and the rule of the run that made the table (``accepted``) beside it. The coefficients fitted on
half 0 are the library's (``gisif.symmetry.mirror.acceptance``): this prints them in that form.

``--train "noise 10%" remesh`` fits on the fitting half's perturbed shapes too (``check_mirror_candidates.py
--condition``: ``benchmarks/mirror_candidates_noise10.json``, ``_remesh.json``), and every condition whose table
exists is scored on the other half.

Writes ``benchmarks/mirror_acceptance.json`` (``mirror_acceptance_noise10_remesh.json`` with
``--train "noise 10%" remesh``).
``python scripts/checks/check_mirror_acceptance.py [--train CONDITION ...]``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/: common.py

import numpy as np
from common import CONDITIONS, GOOD_HIT_RATE, ROOT, candidates_file, condition_slug

from gisif.symmetry.mirror.acceptance import FEATURES
from gisif.symmetry.params import MirrorParams

#: The L2 weight of the logistic regression (on standardized features).
RIDGE = 1.0


#: The keys of the candidates' table that hold each feature (its ``involution`` is the share within a band).
KEYS = {"involution": "involution_exact"}


def design(maps: list[dict]) -> np.ndarray:
    return np.array([[m[KEYS.get(f, f)] for f in FEATURES] for m in maps], dtype=float)


def fit(X: np.ndarray, y: np.ndarray, ridge: float = RIDGE, steps: int = 50) -> tuple[np.ndarray, float]:
    """Logistic regression by Newton's method: weights and intercept."""
    A = np.hstack([X, np.ones((len(X), 1))])
    w = np.zeros(A.shape[1])
    penalty = np.diag([ridge] * X.shape[1] + [0.0])
    for _ in range(steps):
        p = 1 / (1 + np.exp(-A @ w))
        gradient = A.T @ (p - y) + penalty @ w
        hessian = A.T @ (A * (p * (1 - p))[:, None]) + penalty
        w -= np.linalg.solve(hessian, gradient)
    return w[:-1], float(w[-1])


def roc_area(scores: np.ndarray, right: np.ndarray) -> float:
    """The probability that a right map scores above a wrong one (ties count half)."""
    pos, neg = scores[right], scores[~right]
    if not len(pos) or not len(neg):
        return float("nan")
    return float(np.mean((pos[:, None] > neg[None, :]) + 0.5 * (pos[:, None] == neg[None, :])))


def half_rows(rows: list[dict], half: int) -> list[dict]:
    return [r for r in rows if r["half"] == half]


def eligible(m: dict) -> bool:
    """Whether a map passes the report's other tests (it reverses the orientation, moves most of the area): the
    maps the classifier decides about, so the ones it is fitted on."""
    defaults = MirrorParams()
    return m["orientation"] <= defaults.max_orientation and m["fixed"] <= defaults.max_fixed


def trained(rows: list[dict]) -> dict:
    """Standardization, weights, intercept and threshold fitted on the eligible refined candidates and final maps of
    ``rows``."""
    maps = [c["refined"] for r in rows for h in r["hypotheses"] for c in h["candidates"]] + [r["final"] for r in rows]
    maps = [m for m in maps if eligible(m)]
    X = design(maps)
    y = np.array([m["hit"] >= GOOD_HIT_RATE for m in maps], dtype=float)
    mean, scale = X.mean(axis=0), X.std(axis=0) + 1e-12
    weights, intercept = fit((X - mean) / scale, y)
    finals = design([r["final"] for r in rows])
    p = 1 / (1 + np.exp(-(((finals - mean) / scale) @ weights + intercept)))
    wrong = np.array([r["final"]["hit"] < GOOD_HIT_RATE for r in rows])
    threshold = max(0.5, float(np.nextafter(p[wrong].max(), 1)) if wrong.any() else 0.5)
    return {"mean": mean.tolist(), "scale": scale.tolist(), "weights": weights.tolist(), "intercept": intercept,
            "threshold": threshold}


def scored(model: dict, rows: list[dict]) -> dict:
    X = design([r["final"] for r in rows])
    z = ((X - np.array(model["mean"])) / np.array(model["scale"])) @ np.array(model["weights"]) + model["intercept"]
    p = 1 / (1 + np.exp(-z))
    right = np.array([r["final"]["hit"] >= GOOD_HIT_RATE for r in rows])
    accepted = p >= model["threshold"]
    now = np.array([r["accepted"] for r in rows])
    return {"shapes": len(rows), "right": int(right.sum()), "wrong": int((~right).sum()),
            "accepted_right": int((accepted & right).sum()), "false_accepts": int((accepted & ~right).sum()),
            "rejected_right": int((~accepted & right).sum()), "roc_area": round(roc_area(p, right), 4),
            "current_false_accepts": int((now & ~right).sum()), "current_rejected_right": int((~now & right).sum()),
            "accepted_hit_mean": round(float(np.mean([r["final"]["hit"] for r, a in zip(rows, accepted) if a])), 4),
            "wrong_shapes": [r["shape"] for r in rows if r["final"]["hit"] < GOOD_HIT_RATE],
            "false_accepted": [r["shape"] for r, a, g in zip(rows, accepted, right) if a and not g]}


def tables() -> dict[str, list[dict]]:
    """The candidates' tables there are, by condition (``check_mirror_candidates.py``'s files)."""
    found = {}
    for condition in CONDITIONS:
        path = ROOT / "benchmarks" / candidates_file(condition)
        if path.is_file():
            found[condition] = json.loads(path.read_text())
    return found


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", nargs="*", default=[], choices=CONDITIONS[1:], metavar="C",
                        help="fit on the fitting half's shapes under these perturbations too (default clean only)")
    args = parser.parse_args()
    rows = tables()
    missing = [c for c in ["clean", *args.train] if c not in rows]
    if missing:
        raise SystemExit(f"no candidates' table for {', '.join(missing)}: run check_mirror_candidates.py --condition")
    results = {}
    for fitted, tested in ((0, 1), (1, 0)):
        model = trained([r for c in ["clean", *args.train] for r in half_rows(rows[c], fitted)])
        result = {"model": model, "trained on": ["clean", *args.train],
                  f"half {tested}": scored(model, half_rows(rows["clean"], tested)),
                  f"half {fitted} (training)": scored(model, half_rows(rows["clean"], fitted))}
        for condition in (c for c in rows if c != "clean"):
            for half in (tested, fitted):
                if half_rows(rows[condition], half):
                    label = f"half {half}{' (training)' * (half == fitted and condition in args.train)}, {condition}"
                    result[label] = scored(model, half_rows(rows[condition], half))
        results[f"fitted on half {fitted}"] = result
        for label, score in result.items():
            if label.startswith(f"half {tested}"):
                print(f"fitted on half {fitted}, {label}: {json.dumps(score)}")
    model = results["fitted on half 0"]["model"]
    print("library form (fitted on half 0):")
    print(f"MEAN = {tuple(round(v, 6) for v in model['mean'])}")
    print(f"SCALE = {tuple(round(v, 6) for v in model['scale'])}")
    print(f"WEIGHTS = {tuple(round(v, 4) for v in model['weights'])}")
    print(f"INTERCEPT = {model['intercept']:.4f}\nTHRESHOLD = {model['threshold']:.4f}")
    name = "mirror_acceptance" + "".join("_" + condition_slug(c) for c in args.train)
    (ROOT / "benchmarks" / f"{name}.json").write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
