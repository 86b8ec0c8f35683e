"""Shared fixtures: synthetic shapes (always there) and the real shapes of ../shared/data (skip when absent)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from gisif.analysis.pipeline import analyze
from gisif.synthetic import sphere, star

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
SYNTHETIC = ROOT / "data_synthetic"


def needs(extra: str, module: str):
    """Skip the test where ``gisif[extra]`` (which brings ``module``) is not installed: the core-only CI run."""
    return pytest.mark.skipif(importlib.util.find_spec(module) is None, reason=f"needs the {extra} extra ({module})")


needs_viewer = needs("viewer", "polyscope")
needs_perturb = needs("perturb", "pymeshlab")
needs_batch = needs("batch", "distributed")


def shared_file(relative: str) -> Path:
    """A file under ../shared/data, or skip the test when it is absent (a user's clone)."""
    path = SHARED / relative
    if not path.is_file():
        pytest.skip(f"{path} is not available")
    return path


@pytest.fixture(scope="session")
def sphere_analysis():
    """Unit icosphere with 2562 vertices, default pipeline."""
    return analyze(sphere(4).shape, k=100)


@pytest.fixture(scope="session")
def exact_star():
    return star(3)


@pytest.fixture(scope="session")
def star_analysis(exact_star):
    """The exact D5h star, grouped at exact degeneracy (eps far below any discretization split), first 15 GISIFs."""
    return analyze(exact_star.shape, k=100, eps=1e-6, select="first")


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Keep the CLI's spectrum cache out of the user's home during tests."""
    import os

    os.environ["GISIF_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
