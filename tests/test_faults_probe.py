"""Fault injection, part 2: every defect of the adversarial probe (issue 32) as a reproduction.

Each test is the probe's case, run the way a user would (mostly the ``gisif`` command in a fresh
process), and fails on the code before its fix. Tiny shapes keep it fast.
"""

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gisif import analyze
from gisif.app.batch import BatchParams, expand_inputs, run
from gisif.errors import OutputExistsError, ParameterError, ShapeFileError
from gisif.files import claim, create, staged, write_npz
from gisif.shapes.io import read_shape, write_mesh
from gisif.spectral.cache import CacheWarning, SpectrumCache
from gisif.synthetic import sphere, star

from .test_faults import K, PARAMS, claimed_elsewhere, cli, one_error_line


@pytest.fixture
def mesh(tmp_path):
    """A small closed mesh file and its bytes."""
    path = tmp_path / "cat.off"
    write_mesh(path, sphere(1).shape)
    return path, path.read_bytes()


# -- data loss: --json=FILE -------------------------------------------------------------------

def test_json_file_never_replaces_the_input(tmp_path, mesh):
    path, before = mesh
    line = one_error_line(cli("analyze", f"--json={path}", path, "--k", K, "--out", tmp_path / "o", "--force"))
    assert "input" in line and path.read_bytes() == before
    assert not (tmp_path / "o" / "cat.npz").exists()  # refused before the solve


def test_json_file_refuses_an_existing_file_without_force(tmp_path):
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    line = one_error_line(cli("synth", "star", "--resolution", 1, f"--json={notes}", "--out", tmp_path / "s.off"))
    assert "notes.txt exists" in line and notes.read_text() == "my notes"
    assert not (tmp_path / "s.off").exists()


def test_json_file_never_replaces_a_fifo_or_device(tmp_path, mesh):
    path, _ = mesh
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    line = one_error_line(cli("analyze", path, "--k", K, "--out", tmp_path / "o", f"--json={fifo}", "--force"))
    assert "not a regular file" in line and stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_json_into_a_folder_names_the_folder_not_a_temporary(tmp_path, mesh):
    path, _ = mesh
    line = one_error_line(cli("analyze", path, "--k", K, "--out", tmp_path / "o", f"--json={tmp_path}"))
    assert "is a folder" in line and ".part" not in line and ".stage" not in line


# -- data loss: the cache touches only its own files --------------------------------------------

def test_cache_clear_of_a_folder_that_is_not_the_cache_removes_nothing(tmp_path, mesh):
    results = tmp_path / "results"
    results.mkdir()
    for name in ("mine.npz", "UPPER.npz", "0123456789abcdef0123456789abcdef.npz"):
        (results / name).write_bytes(b"user data")
    line = one_error_line(cli("cache", "clear", cache=results))
    assert "not a gisif spectrum cache" in line and len(list(results.iterdir())) == 3
    path, _ = mesh
    done = cli("analyze", path, "--k", K, "--out", tmp_path / "o", cache=results)
    assert done.returncode == 0 and "is not used as the spectrum cache" in done.stderr
    assert sorted(p.name for p in results.iterdir()) == sorted(["mine.npz", "UPPER.npz",
                                                                "0123456789abcdef0123456789abcdef.npz"])


def test_eviction_removes_only_entries_and_never_a_live_write(tmp_path, monkeypatch):
    cache = SpectrumCache(tmp_path / "c")
    analyze(sphere(1).shape, k=K, cache=cache)
    (entry,) = cache.entries()
    (cache.directory / "UPPER.npz").write_bytes(b"a user's file")
    live = cache.directory / f"{'f' * 32}.npz"
    live.write_bytes(b"x" * 4096)  # an entry another run is reading right now
    with claimed_elsewhere(live):
        monkeypatch.setenv("GISIF_CACHE_MAX_MB", "0")
        removed = cache.evict(0)
    assert removed == [entry] and live.exists() and (cache.directory / "UPPER.npz").exists()


@pytest.mark.parametrize("value", ["inf", "1e400", "-1", "lots"])
def test_odd_cache_caps_are_no_tracebacks(tmp_path, mesh, value):
    path, _ = mesh
    result = cli("analyze", path, "--k", K, "--out", tmp_path / "o", cache=tmp_path / "c",
                 variables={"GISIF_CACHE_MAX_MB": value})
    assert result.returncode == 0 and "Traceback" not in result.stderr
    assert ("GISIF_CACHE_MAX_MB" in result.stderr) == (value in ("-1", "lots"))


def test_a_consistently_forged_cache_entry_is_refused(tmp_path):
    """One eigenvalue copied onto the next with its vector, checksum recomputed: a fake multiplicity."""
    from gisif.spectral.cache import entry_checksum

    shape = star(1).shape
    cache = SpectrumCache(tmp_path / "c")
    honest = analyze(shape, k=K, cache=cache)
    (entry,) = cache.entries()
    with np.load(entry) as data:
        arrays = {name: data[name].copy() for name in ("eigenvalues", "eigenvectors", "mass")}
        info = str(data["info"])
    pair = int(np.flatnonzero(np.diff(arrays["eigenvalues"]) > 1e-6)[2])  # a simple gap: pairs pair, pair+1 differ
    arrays["eigenvalues"][pair + 1] = arrays["eigenvalues"][pair]
    write_npz(entry, {**arrays, "info": info, "checksum": entry_checksum(arrays, info)})
    with pytest.warns(CacheWarning, match="bad"):
        again = analyze(shape, k=K, cache=cache)
    np.testing.assert_allclose(again.spectrum.eigenvalues, honest.spectrum.eigenvalues, atol=1e-9)


# -- data loss: batch names stay inside --out and apart from the batch's own files ---------------

@pytest.mark.parametrize("name", ["..off", ".hidden.off"])
def test_batch_refuses_names_outside_or_hidden(tmp_path, name):
    write_mesh(tmp_path / name, sphere(1).shape)
    with pytest.raises(ParameterError, match="hidden or outside"):
        expand_inputs([str(tmp_path / name)])
    (tmp_path / "keep.npz").write_bytes(b"not the batch's")
    line = one_error_line(cli("batch", tmp_path / name, "--k", K, "--out", tmp_path / "out"))
    assert "hidden or outside" in line and (tmp_path / "keep.npz").read_bytes() == b"not the batch's"


@pytest.mark.parametrize("names", [["summary.off"], ["b.off", "b.manifest.off"]])
def test_batch_refuses_names_that_are_its_own_files(tmp_path, names):
    for name in names:
        write_mesh(tmp_path / "in" / name, sphere(1).shape)
    with pytest.raises(ParameterError, match="would both write"):
        expand_inputs([str(tmp_path / "in")])


def test_batch_never_takes_its_own_outputs_as_inputs(tmp_path, monkeypatch):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        rows = run(["."], "out", PARAMS, jobs=1)
        assert [row["name"] for row in rows] == ["s"]
    assert not (tmp_path / "out" / "out").exists()


def test_batch_never_replaces_results_it_did_not_write(tmp_path, mesh):
    path, _ = mesh
    assert cli("analyze", path, "--k", 2 * K, "--out", tmp_path / "res").returncode == 0
    before = (tmp_path / "res" / "cat.npz").read_bytes()
    result = cli("batch", path, "--k", K, "--out", tmp_path / "res", "--jobs", 1)
    assert result.returncode == 1 and "no batch manifest" in result.stderr
    assert (tmp_path / "res" / "cat.npz").read_bytes() == before
    assert cli("batch", path, "--k", K, "--out", tmp_path / "res", "--jobs", 1, "--force").returncode == 0


@pytest.mark.parametrize("manifest", ["[]", "null", '{"row": 5}', "{}"])
def test_batch_reads_odd_manifests_as_damaged(tmp_path, mesh, manifest):
    path, _ = mesh
    out = tmp_path / "out"
    assert run([str(path)], out, PARAMS, jobs=1)[0]["status"] == "done"
    (out / "cat.manifest.json").write_text(manifest)
    row = run([str(path)], out, PARAMS, jobs=1)[0]
    assert row["status"] == "done" and row["redone"] == "its manifest is damaged"


def test_batch_checks_every_output_even_when_the_manifest_forgets_one(tmp_path, mesh):
    path, _ = mesh
    out = tmp_path / "out"
    assert run([str(path)], out, PARAMS, jobs=1)[0]["status"] == "done"
    record = json.loads((out / "cat.manifest.json").read_text())
    del record["outputs"]["npz"]
    (out / "cat.manifest.json").write_text(json.dumps(record))
    data = bytearray((out / "cat.npz").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (out / "cat.npz").write_bytes(bytes(data))
    assert run([str(path)], out, PARAMS, jobs=1)[0]["status"] == "done"


# -- data loss: every command claims its outputs before it computes ------------------------------

@pytest.mark.parametrize("command", [
    ["mirror", "--out", "O/m.npz"], ["symmetries", "--out", "O/m.npz"], ["segment", "--clusters", 2, "--out", "O"],
    ["orbits", "--source", 0, "--out", "O/m.npz"], ["evaluate", "--symmetry", "S.symmetry.npz", "--out", "O/m.npz"],
    ["groups", "--out", "O/m.npz"],
])
def test_a_command_refuses_a_claimed_output_before_it_computes(tmp_path, command):
    from gisif.synthetic import write_symmetric_shape

    write_symmetric_shape(tmp_path / "s.off", sphere(1))
    args = [str(a).replace("O/", f"{tmp_path}/o/").replace("S.", f"{tmp_path}/s.off.") for a in command]
    if args[-1] == "O":
        args[-1] = str(tmp_path / "o")
    target = tmp_path / "o" / ("s.segments.ply" if command[0] == "segment" else "m.npz")
    with claimed_elsewhere(target):
        line = one_error_line(cli(command[0], tmp_path / "s.off", "--k", K, *args[1:], cache=tmp_path / "c"))
    assert "another gisif run" in line
    assert not (tmp_path / "c").exists()  # no spectrum was computed (the cache would hold it)


def test_a_file_created_during_a_run_is_not_replaced_without_force(tmp_path):
    target = tmp_path / "m.npz"
    with claim([target]):
        target.write_bytes(b"another program's")
        with pytest.raises(OutputExistsError, match="exists"):
            write_npz(target, {"x": np.zeros(2)})
    assert target.read_bytes() == b"another program's"


def test_a_folder_in_the_way_leaves_the_old_set_whole(tmp_path, mesh):
    path, _ = mesh
    out = tmp_path / "o"
    assert cli("analyze", path, "--k", K, "--out", out).returncode == 0
    old = {name: (out / name).read_bytes() for name in ("cat.npz", "cat.json")}
    (out / "cat.ply").unlink()
    (out / "cat.ply").mkdir()
    line = one_error_line(cli("analyze", path, "--k", 2 * K, "--out", out, "--force"))
    assert "cat.ply" in line and "folder" in line
    assert {name: (out / name).read_bytes() for name in old} == old


def test_a_commit_cut_between_renames_leaves_a_set_that_reads_as_incomplete(tmp_path, monkeypatch):
    shape = sphere(1).shape
    first = analyze(shape, k=K)
    second = analyze(shape, k=K + 4)
    from gisif.analysis.saved import read_analysis, write_analysis

    write_analysis(first, tmp_path)
    renames = []
    real_replace = os.replace

    def replace_then_die(src, dst):
        if renames:
            raise KeyboardInterrupt  # SIGKILL-like: after the first rename
        renames.append(dst)
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace_then_die)
    with pytest.raises(KeyboardInterrupt):
        write_analysis(second, tmp_path, force=True)
    monkeypatch.setattr(os, "replace", real_replace)
    assert not (tmp_path / "sphere.json").exists()  # the manifest went first
    with pytest.raises(ShapeFileError, match="missing"):
        read_analysis(shape, tmp_path / "sphere.npz")


def test_a_json_beside_another_runs_npz_is_refused(tmp_path):
    from gisif.analysis.saved import read_analysis, write_analysis

    shape = sphere(1).shape
    write_analysis(analyze(shape, k=K), tmp_path / "a")
    write_analysis(analyze(shape, k=K), tmp_path / "b")
    (tmp_path / "a" / "sphere.json").write_bytes((tmp_path / "b" / "sphere.json").read_bytes())
    with pytest.raises(ShapeFileError, match="another run"):
        read_analysis(shape, tmp_path / "a" / "sphere.npz")


# -- data loss: temporaries are never written through a link, nothing is chmod-ed ---------------

def test_a_planted_link_is_never_written_through(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    victim.chmod(0o600)
    link = tmp_path / "link"
    link.symlink_to(victim)
    with pytest.raises(FileExistsError):
        create(link)
    assert victim.read_text() == "precious" and stat.S_IMODE(victim.stat().st_mode) == 0o600


def test_temporaries_live_in_a_private_folder_and_nothing_is_chmod_ed(tmp_path, monkeypatch):
    def no_chmod(*args, **kwargs):
        raise AssertionError("chmod by name")

    monkeypatch.setattr(os, "chmod", no_chmod)
    target = tmp_path / "a.npz"
    with staged([target]) as (tmp,):
        assert stat.S_IMODE(tmp.parent.stat().st_mode) == 0o700 and tmp.parent.parent == tmp_path
        write_npz(tmp, {"x": np.zeros(2)}, atomic=False)
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask


# -- wrong results accepted silently -------------------------------------------------------------

@pytest.fixture
def saved(tmp_path):
    """A result written by ``write_analysis`` and its shape."""
    from gisif.analysis.saved import write_analysis

    shape = star(1).shape
    write_analysis(analyze(shape, k=K), tmp_path)
    return shape, tmp_path / "star.npz"


def _tamper(npz: Path, **changes) -> None:
    with np.load(npz) as data:
        arrays = {name: data[name] for name in data.files}
    arrays.update(changes)
    npz.unlink()
    write_npz(npz, arrays)


@pytest.mark.parametrize("change", [
    "groups out of range", "groups reversed", "sfe_columns out of range", "5 eigenvectors", "mass length",
    "json k", "negative mass", "gisifs edited", "unsorted eigenvalues", "sfe_columns repeated"])
def test_a_tampered_result_is_refused(saved, change):
    from gisif.analysis.saved import read_analysis

    shape, npz = saved
    with np.load(npz) as data:
        groups, vectors, mass = data["groups"], data["eigenvectors"], data["mass"]
        values, columns, fields = data["eigenvalues"], data["sfe_columns"], data["gisifs"]
    if change == "json k":
        record = json.loads(npz.with_suffix(".json").read_text())
        record["parameters"]["k"] += 1
        npz.with_suffix(".json").write_text(json.dumps(record))
    else:
        _tamper(npz, **{
            "groups out of range": lambda: {"groups": groups + 5},
            "groups reversed": lambda: {"groups": groups[::-1]},
            "sfe_columns out of range": lambda: {"sfe_columns": columns + len(groups)},
            "5 eigenvectors": lambda: {"eigenvectors": vectors[:, :5]},
            "mass length": lambda: {"mass": mass[:-1]},
            "negative mass": lambda: {"mass": -mass},
            "gisifs edited": lambda: {"gisifs": fields * 1.5},
            "unsorted eigenvalues": lambda: {"eigenvalues": values[::-1]},
            "sfe_columns repeated": lambda: {"sfe_columns": np.repeat(columns[:1], len(columns))},
        }[change]())
    with pytest.raises(ShapeFileError, match="not a gisif result|holds"):
        read_analysis(shape, npz)


def test_a_zip_bomb_result_is_refused_before_it_is_inflated(saved):
    """A member whose header says 10 million doubles (80 MB inflated from ~80 kB): refused from its header."""
    import tracemalloc

    from gisif.analysis.saved import read_analysis

    shape, npz = saved
    with np.load(npz) as data:
        arrays = {name: data[name] for name in data.files}
    npz.unlink()
    arrays["eigenvalues"] = np.zeros(10_000_000)
    write_npz(npz, arrays, compressed=True)
    del arrays
    assert npz.stat().st_size < 2 * 2**20
    tracemalloc.start()
    with pytest.raises(ShapeFileError, match="not a gisif result"):
        read_analysis(shape, npz)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 8 * 2**20


@pytest.mark.parametrize("perms", [np.array([[0, 1, 42]]), np.zeros(42, dtype=int), np.zeros((0, 42), dtype=int),
                                   np.zeros((1, 42, 2), dtype=int), np.full((2, 42), -1), np.zeros((2, 42)) + 0.5,
                                   np.zeros((2, 42), dtype=int)])
def test_evaluate_refuses_symmetry_files_that_are_not_maps_of_the_shape(tmp_path, perms):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    count = len(perms) if perms.ndim else 1
    np.savez(tmp_path / "g.npz", perms=perms, matrices=np.zeros((count, 3, 3)), names=np.array(["e"] * count))
    line = one_error_line(cli("evaluate", tmp_path / "s.off", "--k", K, "--symmetry", tmp_path / "g.npz"))
    assert "g.npz" in line


@pytest.mark.parametrize("body", ["", "# only a comment\n", "1\n2.7\n", "1\n-3\n"])
def test_evaluate_refuses_pair_files_that_are_not_ids(tmp_path, body):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    (tmp_path / "a.vts").write_text(body)
    (tmp_path / "b.vts").write_text("1\n2\n")
    line = one_error_line(cli("evaluate", tmp_path / "s.off", "--k", K, "--pairs", tmp_path / "a.vts",
                              tmp_path / "b.vts"))
    assert "a.vts" in line

