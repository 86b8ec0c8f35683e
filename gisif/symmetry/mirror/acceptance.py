"""Whether a mirror map is accepted: a logistic classifier over ground-truth-free signals of the map, fitted on one
half of the shared FAUST/TOSCA shapes (by subject and class) and checked on the other
(``scripts/checks/check_mirror_acceptance.py``; the numbers and the ROC: docs/experiments/mirror_acceptance.md).

A partial symmetry (legs swapped, an arm reflected onto itself) can distort less than the true mirror of a bent
pose, so no one signal separates them; together the eigenspace residual (a partial symmetry mixes the low
eigenspaces), the share of vertices the map sends back to themselves, the tears, the orientation and the
distortion do. ``acceptance`` gives the probability and the signal that counts most against the map.
"""

from __future__ import annotations

import numpy as np

#: The signals of ``gisif.symmetry.maps.measures.map_signals`` the classifier reads, in the order of the constants.
FEATURES = ("orientation", "distortion", "involution", "tear", "residual")
#: How each signal reads in a rejection (``acceptance``).
WORDS = {"orientation": "it reverses too little of the orientation", "distortion": "it distorts distances too much",
         "involution": "too few vertices come back to themselves under the map applied twice",
         "tear": "it tears the surface (neighbours sent far apart)",
         "residual": "it does not keep the low eigenspaces (as a partial symmetry does not)"}
#: Standardization (mean, scale per feature), weights, intercept and threshold (the lowest probability at which no
#: wrong final map of the fitting half is accepted), fitted on half 0 of the shared shapes (by FAUST subject and TOSCA
#: class): ``python scripts/checks/check_mirror_acceptance.py`` prints them.
MEAN = (-0.90941, 0.015526, 0.695706, 0.001082, 0.281562)
SCALE = (0.070154, 0.019241, 0.133907, 0.003098, 0.167361)
WEIGHTS = (-0.1033, -1.117, 1.2659, -0.2029, -0.6468)
INTERCEPT = 3.5492
THRESHOLD = 0.8617


def acceptance(signals: dict) -> tuple[float, str]:
    """The classifier's probability that a map with these ``signals`` is its shape's mirror, and the feature that
    counts most against it (its ``WORDS`` with the value).

    Examples
    --------
    >>> p, worst = acceptance({"orientation": -1.0, "distortion": 0.005, "involution": 0.8, "tear": 0.0,
    ...                        "residual": 0.1})
    >>> p > THRESHOLD
    True
    """
    x = np.array([signals[name] for name in FEATURES], dtype=float)
    contributions = np.array(WEIGHTS) * (x - np.array(MEAN)) / np.array(SCALE)
    probability = float(1 / (1 + np.exp(-(contributions.sum() + INTERCEPT))))
    worst = int(np.argmin(contributions))
    return probability, f"{WORDS[FEATURES[worst]]} ({FEATURES[worst]} {x[worst]:.3g})"
