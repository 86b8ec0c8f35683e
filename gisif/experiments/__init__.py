"""Experiments: scores against ground truth, perturbations, statistics of fields."""
