"""Measurements behind the experiment scripts: sparsity of GISIFs and how much a function family carries."""

from __future__ import annotations

import numpy as np


def sparsity(fields: np.ndarray, level: float = 0.05) -> np.ndarray:
    """Per column, the fraction of vertices below ``level`` × the column's maximum (the paper's "sparse").

    Examples
    --------
    >>> sparsity(np.array([[1.0], [0.01], [0.02], [0.5]])).tolist()
    [0.5]
    """
    return (fields < level * fields.max(axis=0)).mean(axis=0)


def standardized(fields: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Columns centred and scaled to unit variance under the area weights."""
    w = mass / mass.sum()
    centred = fields - w @ fields
    std = np.sqrt(w @ centred**2)
    keep = std > 1e-12 * np.abs(fields).max()
    return centred[:, keep] / std[keep]


def mean_abs_correlation(fields: np.ndarray, mass: np.ndarray) -> float:
    """Mean |correlation| (area-weighted) over all pairs of distinct columns.

    Examples
    --------
    >>> x = np.linspace(0, 1, 50)
    >>> round(mean_abs_correlation(np.column_stack([x, 2 * x + 1]), np.ones(50)), 6)
    1.0
    """
    Z = standardized(fields, mass)
    w = mass / mass.sum()
    C = Z.T @ (w[:, None] * Z)
    off = ~np.eye(len(C), dtype=bool)
    return float(np.abs(C[off]).mean())


def effective_rank(fields: np.ndarray, mass: np.ndarray) -> float:
    """Effective rank (Roy & Vetterli 2007): exp of the entropy of the normalized singular values.

    Computed on the standardized, area-weighted columns, so it counts how many
    independent functions a family carries regardless of their scales.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> round(effective_rank(rng.normal(size=(2000, 3)), np.ones(2000)), 1)
    3.0
    """
    Z = standardized(fields, mass) * np.sqrt(mass / mass.sum())[:, None]
    s = np.linalg.svd(Z, compute_uv=False)
    p = s / s.sum()
    p = p[p > 0]
    return float(np.exp(-(p * np.log(p)).sum()))


def matched_gisif_correlations(original, perturbed, nearest: np.ndarray, count: int = 20,
                               window: int = 3) -> np.ndarray:
    """Correlation of each of the first ``count`` non-constant GISIFs with its perturbed counterpart.

    ``nearest`` maps every vertex of the original to a vertex of the perturbed
    shape. The perturbed GISIF of a group sums the squares over the original
    group's index range (a perturbation may split or merge a near-repeated
    eigenvalue), and each original GISIF is matched to one at most ``window``
    groups away by an optimal assignment (a perturbation may swap close eigenvalues).
    """
    from scipy.optimize import linear_sum_assignment

    from ..invariants.descriptors import gisifs

    groups = original.groups[1:count + 1 + window]
    groups = groups[groups[:, 1] <= perturbed.spectrum.k]
    moved = gisifs(perturbed.spectrum.eigenvectors, groups)[nearest]
    ours = original.gisifs[:, 1:1 + len(groups)]
    g = len(groups)
    corr = np.corrcoef(ours.T, moved.T)[:g, g:]
    far = np.abs(np.subtract.outer(np.arange(g), np.arange(g))) > window
    rows, cols = linear_sum_assignment(np.where(far, 1e6, -corr))
    return corr[rows, cols][:count]
