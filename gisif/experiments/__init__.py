"""Experiments: scores against ground truth, perturbations, the AGD/MGD baselines, statistics of field families."""
