"""GISIFs and the spectral descriptors that are linear combinations of them.

Every descriptor here has the form ``D(x) = Σ_j w(λ_j) φ_j(x)²``. Within a
group of equal eigenvalues ``w`` is constant, so ``D = Σ_g w(λ_g) f_g`` with
``f_g`` the group's GISIF: HKS, WKS and the auto-diffusion function are linear
combinations of GISIFs. Each descriptor is offered both ways — from the
spectrum (``hks``) and from the GISIFs (``hks_from_gisifs``) — and the two agree
exactly when the groups hold exactly equal eigenvalues (e.g. on a mesh with an
exact symmetry). For groups of nearly equal eigenvalues they differ by at most
``max |w(λ_j) − w(λ_g)|`` times the GISIF.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..array_checks import group_ranges, real_array
from ..checks import instance, number
from ..errors import ParameterError, named
from ..spectral.spectrum import Spectrum
from .groups import multiplicities

LN10 = np.log(10.0)

#: Number of HKS times and WKS energies by default (Sun et al.'s and Aubry et al.'s choice).
SCALES = 100


def group_indicator(groups: np.ndarray, k: int) -> sp.csr_matrix:
    """(k, g) 0/1 matrix whose column g marks the eigenpairs of group g."""
    rows = np.concatenate([np.arange(a, b) for a, b in groups])
    cols = np.repeat(np.arange(len(groups)), multiplicities(groups))
    return sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(k, len(groups)))


def gisifs(eigenvectors: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """GISIF of each group: ``f_g = Σ_{j ∈ g} φ_j²``.

    Parameters
    ----------
    eigenvectors : (n, k) S-orthonormal eigenvectors
    groups : (g, 2) half-open index ranges

    Returns
    -------
    (n, g) float array
        Invariant under every intrinsic symmetry whose eigenspaces are the groups,
        and under any orthonormal change of basis inside a group.

    Examples
    --------
    >>> import numpy as np
    >>> Phi = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> gisifs(Phi, np.array([[0, 2]])).ravel().tolist()
    [1.0, 1.0]
    """
    eigenvectors = real_array(eigenvectors, "eigenvectors", 2)
    groups = group_ranges(groups, "groups", eigenvectors.shape[1])
    return np.asarray((eigenvectors**2) @ group_indicator(groups, eigenvectors.shape[1]))


# -- weights w(λ) --------------------------------------------------------------------------


def hks_times(eigenvalues: np.ndarray, count: int = SCALES) -> np.ndarray:
    """Sun et al. 2009: ``count`` log-spaced times from ``4 ln10/λ_max`` to ``4 ln10/λ₁``."""
    return np.geomspace(4 * LN10 / eigenvalues[-1], 4 * LN10 / eigenvalues[1], count)


def hks_weights(eigenvalues: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(k, T) heat-kernel weights ``exp(−λ t)``."""
    return np.exp(-np.outer(eigenvalues, times))


def wks_energies(eigenvalues: np.ndarray, count: int = SCALES, variance: float = 6.0) -> tuple[np.ndarray, float]:
    """Aubry et al. 2011 released defaults: log-energies and the Gaussian width ``σ = variance × step``.

    The energies run from ``log λ₁`` to ``max(log λ)/1.02`` as in the authors' code,
    with ``log λ₀`` clamped at ``log 1e-6``. Like the original, this assumes a shape
    of roughly unit size (``log λ_max > 0``).
    """
    log_e = np.log(np.maximum(np.abs(eigenvalues), 1e-6))
    energies = np.linspace(log_e[1], log_e.max() / 1.02, count)
    return energies, float(variance * (energies[1] - energies[0]))


def wks_weights(eigenvalues: np.ndarray, counts: np.ndarray, energies: np.ndarray, sigma: float) -> np.ndarray:
    """(k, E) wave-kernel weights, Gaussians in ``log λ`` normalized over the spectrum.

    ``counts`` gives each eigenvalue's multiplicity (ones for a plain spectrum),
    so the normalization ``C(e) = Σ_j w_j(e)`` is the same either way.
    """
    log_e = np.log(np.maximum(np.abs(eigenvalues), 1e-6))
    raw = np.exp(-((energies[None, :] - log_e[:, None]) ** 2) / (2 * sigma**2))
    return raw / (counts @ raw)


def adf_weights(eigenvalues: np.ndarray, t: float, fiedler: float) -> np.ndarray:
    """(k, 1) auto-diffusion weights ``exp(−t λ/λ₁)``, zero for the constant (λ₀ = 0) mode.

    Gebal et al. 2009 measure time in units of ``1/λ₁`` so the ADF does not depend on scale.
    """
    w = np.exp(-t * eigenvalues / fiedler)
    w[eigenvalues < 1e-8 * fiedler] = 0.0
    return w[:, None]


# -- descriptors from the spectrum and from the GISIFs ----------------------------------------


def _direct(spectrum: Spectrum, weights: np.ndarray) -> np.ndarray:
    return (spectrum.eigenvectors**2) @ weights


def _spectrum(spectrum) -> Spectrum:
    """``spectrum`` if it is a ``Spectrum`` of at least two eigenpairs (the descriptors' scales need λ₁)."""
    instance(spectrum, Spectrum, "spectrum", "a gisif Spectrum (gisif.eigenpairs or Analysis.spectrum)")
    if spectrum.k < 2:
        raise ParameterError(f"{named('spectrum')} has {spectrum.k} eigenpair; the descriptors need at least 2")
    return spectrum


def hks(spectrum: Spectrum, times: np.ndarray | None = None) -> np.ndarray:
    """Heat kernel signature ``Σ_j exp(−λ_j t) φ_j²``, (n, T).

    Examples
    --------
    >>> from gisif.synthetic import sphere
    >>> from gisif.analysis.pipeline import analyze
    >>> a = analyze(sphere(2).shape, k=20)
    >>> hks(a.spectrum).shape
    (162, 100)
    """
    spectrum = _spectrum(spectrum)
    times = hks_times(spectrum.eigenvalues) if times is None else real_array(times, "times", 1, low=0, strict=True)
    return _direct(spectrum, hks_weights(spectrum.eigenvalues, times))


def hks_from_gisifs(fields: np.ndarray, values: np.ndarray, times: np.ndarray) -> np.ndarray:
    """HKS as the GISIF combination ``Σ_g exp(−λ_g t) f_g``; ``values`` are the group eigenvalues."""
    return fields @ hks_weights(values, np.asarray(times, dtype=float))


def wks(spectrum: Spectrum, energies: np.ndarray | None = None, sigma: float | None = None) -> np.ndarray:
    """Wave kernel signature (Aubry et al. 2011), (n, E), at log-energies ``energies`` with Gaussian width
    ``sigma`` (> 0), each by their defaults when not given."""
    spectrum = _spectrum(spectrum)
    default_energies, default_sigma = wks_energies(spectrum.eigenvalues)
    energies = default_energies if energies is None else real_array(energies, "energies", 1)
    sigma = default_sigma if sigma is None else number(sigma, "sigma", low=0, strict=True)
    counts = np.ones(spectrum.k)
    return _direct(spectrum, wks_weights(spectrum.eigenvalues, counts, energies, sigma))


def wks_from_gisifs(fields: np.ndarray, values: np.ndarray, counts: np.ndarray, energies, sigma: float) -> np.ndarray:
    """WKS as a GISIF combination; ``counts`` are the group multiplicities."""
    return fields @ wks_weights(values, np.asarray(counts, dtype=float), np.asarray(energies), sigma)


def adf(spectrum: Spectrum, t: float = 0.1) -> np.ndarray:
    """Auto-diffusion function (Gebal et al. 2009) ``Σ_{j≥1} exp(−t λ_j/λ₁) φ_j²``, (n,), at time ``t`` > 0."""
    spectrum = _spectrum(spectrum)
    t = number(t, "t", low=0, strict=True)
    fiedler = spectrum.eigenvalues[1]
    return _direct(spectrum, adf_weights(spectrum.eigenvalues, t, fiedler))[:, 0]


def adf_from_gisifs(fields: np.ndarray, values: np.ndarray, t: float = 0.1) -> np.ndarray:
    """ADF as a GISIF combination; λ₁ is the first non-zero group eigenvalue."""
    fiedler = values[values > 1e-8 * values.max()][0]
    return (fields @ adf_weights(values, t, fiedler))[:, 0]
