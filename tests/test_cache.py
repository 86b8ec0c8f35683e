import numpy as np
import pytest

from gisif.analysis.pipeline import analyze
from gisif.app.cli import main
from gisif.errors import ParameterError
from gisif.spectral.cache import CacheWarning, SpectrumCache, spectrum_key
from gisif.synthetic import star

from .conftest import SYNTHETIC


def test_second_analysis_reuses_the_spectrum(tmp_path):
    cache = SpectrumCache(tmp_path)
    shape = star(2).shape
    first = analyze(shape, k=30, cache=cache)
    assert "cached" not in first.spectrum.info
    second = analyze(shape, k=30, eps=0.5, cache=cache)
    assert second.spectrum.info["cached"] is True
    np.testing.assert_array_equal(first.spectrum.eigenvectors, second.spectrum.eigenvectors)
    third = analyze(shape, k=31, cache=cache)  # another k is another key
    assert "cached" not in third.spectrum.info


def test_key_depends_on_geometry_and_settings():
    shape = star(1).shape
    moved = type(shape)(shape.V * 1.0001, shape.F)
    assert spectrum_key(shape, k=5, mass="voronoi") != spectrum_key(moved, k=5, mass="voronoi")
    assert spectrum_key(shape, k=5, mass="voronoi") != spectrum_key(shape, k=5, mass="barycentric")


def test_damaged_entry_is_ignored(tmp_path):
    cache = SpectrumCache(tmp_path)
    key = "0" * 32
    cache._adopt()  # a new cache folder, tagged
    cache.path(key).write_bytes(b"not an npz")
    with pytest.warns(CacheWarning, match="bad"):
        assert cache.get(key) is None
    assert not cache.path(key).exists()


def test_a_key_is_a_cache_key(tmp_path):
    with pytest.raises(ParameterError, match="32 hex digits"):
        SpectrumCache(tmp_path).path("../../etc/passwd")


def test_cli_cache_and_no_cache(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("GISIF_CACHE_DIR", str(tmp_path / "cache"))
    args = ["analyze", str(SYNTHETIC / "star.off"), "--k", "20", "--m", "5"]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert len(SpectrumCache(tmp_path / "cache").entries()) == 1
    assert main(args + ["--out", str(tmp_path / "b"), "--no-cache"]) == 0
    assert len(SpectrumCache(tmp_path / "cache").entries()) == 1
