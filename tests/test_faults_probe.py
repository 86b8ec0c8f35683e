"""Fault injection, part 2: every defect of the adversarial probe (issue 32) as a reproduction.

Each test is the probe's case, run the way a user would (mostly the ``gisif`` command in a fresh
process), and fails on the code before its fix. Tiny shapes keep it fast.
"""

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gisif import analyze
from gisif.app.batch import expand_inputs, run
from gisif.errors import OutputExistsError, ParameterError, ShapeFileError
from gisif.shapes.io import read_shape, write_mesh
from gisif.spectral.cache import CacheWarning, SpectrumCache
from gisif.synthetic import sphere, star
from gisif.system import alive, descendants

from .conftest import needs
from .runs import K, PARAMS, ROOT, claimed_elsewhere, cli, default_sigint, one_error_line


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
    np.savez(entry, **arrays, info=info, checksum=entry_checksum(arrays, info))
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
    from gisif.files import claim
    from gisif.npz import write_npz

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
        read_analysis(tmp_path / "sphere.npz", shape)


def test_a_json_beside_another_runs_npz_is_refused(tmp_path):
    from gisif.analysis.saved import read_analysis, write_analysis

    shape = sphere(1).shape
    write_analysis(analyze(shape, k=K), tmp_path / "a")
    write_analysis(analyze(shape, k=K), tmp_path / "b")
    (tmp_path / "a" / "sphere.json").write_bytes((tmp_path / "b" / "sphere.json").read_bytes())
    with pytest.raises(ShapeFileError, match="another run"):
        read_analysis(tmp_path / "a" / "sphere.npz", shape)


# -- data loss: temporaries are never written through a link, nothing is chmod-ed ---------------

def test_a_planted_link_is_never_written_through(tmp_path):
    from gisif.files import create

    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    victim.chmod(0o600)
    link = tmp_path / "link"
    link.symlink_to(victim)
    with pytest.raises(FileExistsError):
        create(link)
    assert victim.read_text() == "precious" and stat.S_IMODE(victim.stat().st_mode) == 0o600


def test_temporaries_live_in_a_private_folder_and_nothing_is_chmod_ed(tmp_path, monkeypatch):
    from gisif.files import staged
    from gisif.npz import write_npz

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
    np.savez(npz, **arrays)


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
        read_analysis(npz, shape)


def test_a_zip_bomb_result_is_refused_before_it_is_inflated(saved):
    """A member whose header says 10 million doubles (80 MB inflated from ~80 kB): refused from its header."""
    import tracemalloc

    from gisif.analysis.saved import read_analysis

    shape, npz = saved
    with np.load(npz) as data:
        arrays = {name: data[name] for name in data.files}
    arrays["eigenvalues"] = np.zeros(10_000_000)
    np.savez_compressed(npz, **arrays)
    del arrays
    assert npz.stat().st_size < 2 * 2**20
    tracemalloc.start()
    with pytest.raises(ShapeFileError, match="not a gisif result"):
        read_analysis(npz, shape)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 8 * 2**20


@pytest.mark.parametrize("perms", [np.vstack([np.arange(42), np.r_[np.arange(41), 42]]), np.zeros(42, dtype=int),
                                   np.zeros((0, 42), dtype=int),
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



# -- hangs and orphans ---------------------------------------------------------------------------

def _sliced_analysis(tmp_path):
    """The spectrum of a 40,962-vertex sphere as two slices in two forked processes (``scripts/checks/slicing.py``,
    which forks as a batch pool does), once both slices run; and their process ids."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "scripts" / "checks")])}
    code = ("from gisif.synthetic import sphere; from gisif.spectral.operators import laplace_beltrami; "
            "from slicing import sliced_spectrum; "
            "sliced_spectrum(*laplace_beltrami(sphere(6).shape), 100, 2, 2)")
    run_ = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=default_sigint)
    deadline, slices = time.time() + 120, set()
    while time.time() < deadline and len(slices) < 2 and run_.poll() is None:
        slices = descendants(run_.pid)
        time.sleep(0.05)
    assert len(slices) >= 2, "the solve did not run as slices"
    return run_, slices


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL])
def test_a_stopped_sliced_solve_stops_its_slices_at_once(tmp_path, signum):
    run_, slices = _sliced_analysis(tmp_path)
    start = time.time()
    run_.send_signal(signum)
    _, stderr = run_.communicate(timeout=60)
    deadline = time.time() + 5
    while alive(slices) and time.time() < deadline:
        time.sleep(0.05)
    assert alive(slices) == [] and time.time() - start < 5
    assert run_.returncode == -signum


@pytest.mark.slow
def test_a_killed_batch_worker_fails_at_most_its_own_shape(tmp_path):
    folder = tmp_path / "in"
    for i in range(6):
        write_mesh(folder / f"s{i}.off", sphere(3).shape if i % 2 else star(2).shape)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    batch = subprocess.Popen([sys.executable, "-m", "gisif", "batch", str(folder), "--k", "60", "--out",
                              str(tmp_path / "out"), "--jobs", "2", "--no-cache"], stderr=subprocess.PIPE, text=True,
                             env=env)
    deadline, workers = time.time() + 60, set()
    while time.time() < deadline and not workers:
        workers = descendants(batch.pid)
        time.sleep(0.05)
    time.sleep(1.0)  # the workers have started their first shapes
    os.kill(min(workers), signal.SIGKILL)
    _, stderr = batch.communicate(timeout=300)
    rows = json.loads((tmp_path / "out" / "summary.json").read_text())["shapes"]
    assert sum(row["status"] == "done" for row in rows) >= 5, stderr
    assert {row["status"] for row in rows} <= {"done", "failed"} and batch.returncode in (0, 1)


@pytest.mark.slow
def test_a_stopped_dask_batch_keeps_what_finished_and_writes_only_inside_out(tmp_path):
    pytest.importorskip("distributed")

    folder, out, scratch = tmp_path / "in", tmp_path / "out", tmp_path / "tmp"
    scratch.mkdir()
    for i in range(8):
        write_mesh(folder / f"s{i}.off", sphere(3).shape)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(scratch)}
    batch = subprocess.Popen([sys.executable, "-m", "gisif", "batch", str(folder), "--k", "60", "--out", str(out),
                              "--dask-workers", "2", "--no-cache"], stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(out.glob("*.manifest.json"))) < 2:
        time.sleep(0.05)
    batch.send_signal(signal.SIGTERM)
    _, stderr = batch.communicate(timeout=60)
    lines = stderr.strip().splitlines()
    assert batch.returncode == 143 and lines[-1].startswith("gisif: stopped by SIGTERM"), stderr
    assert all(line.startswith("gisif batch:") for line in lines[:-1]), stderr  # progress only, no worker notes
    kept = len(list(out.glob("*.manifest.json")))
    assert f"{kept} of 8 shapes finished and kept" in stderr or kept > 2
    rows = json.loads((out / "summary.json").read_text())["shapes"]
    assert sum(row["status"] == "done" for row in rows) == kept
    assert list(scratch.iterdir()) == [] and not list(out.glob(".dask-*"))


# -- tracebacks instead of one line ------------------------------------------------------------------

@pytest.mark.parametrize("args, expected", [
    (["batch", "S", "--out", "o", "--jobs", "99999999999999999999", "--k", K], None),
    pytest.param(["batch", "S", "--out", "o", "--scheduler", "not a url"], "--scheduler 'not a url' is not an address",
                 marks=needs("batch", "distributed")),
    (["segment", "S", "--clusters", 2, "--smoothing", "1e300", "--out", "o"], "[0, 1]"),
    (["synth", "sphere", "--resolution", "1000000000", "--out", "x.off"], "smaller --resolution"),
    (["synth", "star", "--resolution", "1000000000", "--out", "x.off"], "smaller --resolution"),
])
def test_odd_options_end_in_one_line_or_work(tmp_path, args, expected):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    result = cli(*[tmp_path / "s.off" if a == "S" else a for a in args], cwd=tmp_path, timeout=60)
    if expected is None:
        assert result.returncode == 0 and "Traceback" not in result.stderr
    else:
        assert expected in one_error_line(result)


def test_a_closed_or_full_stdout_is_no_traceback(tmp_path, mesh):
    path, _ = mesh
    closed = subprocess.run(f"'{sys.executable}' -m gisif analyze '{path}' --k {K} --out '{tmp_path / 'a'}' >&-",
                            shell=True, capture_output=True, text=True, env=_env())
    assert closed.returncode == 0 and "Traceback" not in closed.stderr and (tmp_path / "a" / "cat.npz").is_file()
    with open("/dev/full", "w") as full:
        result = subprocess.run([sys.executable, "-m", "gisif", "analyze", str(path), "--k", str(K), "--out",
                                 str(tmp_path / "b")], stdout=full, stderr=subprocess.PIPE, text=True, env=_env())
    assert result.returncode == 2 and "standard output" in result.stderr and "--out" not in result.stderr
    assert (tmp_path / "b" / "cat.json").is_file()


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.mark.parametrize("faces, match", [
    (lambda F: F.astype(str), "must be integers"), (lambda F: [[0, 1, 2**63]] + F.tolist()[1:], "outside"),
    (lambda F: [[0, 1, 2**64 + 3]] + F.tolist()[1:], "must be integers"),
    (lambda F: [[0, 1, 2], [1, 2]] + F.tolist()[2:], "different lengths")])
def test_odd_face_arrays_are_typed_errors(faces, match):
    from gisif.errors import InvalidShapeError

    shape = sphere(1).shape
    with pytest.raises(InvalidShapeError, match=match):
        analyze(shape.V, faces(shape.F), k=8)


def test_names_that_look_like_options_or_hold_newlines_stay_as_they_are(tmp_path):
    for name in ("k=5.off", "a\nb.off"):
        write_mesh(tmp_path / name, sphere(1).shape)
    assert cli("analyze", tmp_path / "k=5.off", "--k", K, "--out", tmp_path / "o").returncode == 0
    line = one_error_line(cli("analyze", tmp_path / "k=5.off", "--k", K, "--out", tmp_path / "o"))
    assert "o/k=5.npz exists" in line and "--force" in line
    line = one_error_line(cli("analyze", tmp_path / "a\nb.off", "--k", 1000, "--out", tmp_path / "o"))
    assert "'a\\nb'" in line and "--k 1000" in line


def test_a_solve_that_cannot_fit_is_refused_before_the_operators(monkeypatch):
    from gisif.analysis import pipeline
    from gisif.errors import ResourceError
    from gisif.spectral import spectrum

    monkeypatch.setattr(spectrum, "available_memory_bytes", lambda: 1000)
    monkeypatch.setattr(pipeline, "laplace_beltrami", lambda *a, **k: pytest.fail("the operators were built"))
    with pytest.raises(ResourceError, match="GiB"):
        analyze(sphere(2).shape, k=K)


# -- wrong results accepted silently: readers ----------------------------------------------------------

def test_points_on_a_line_are_no_surface():
    from gisif.errors import InvalidShapeError

    points = np.column_stack([np.linspace(0, 1, 500), np.zeros(500), np.zeros(500)])
    with pytest.raises(InvalidShapeError, match="lie on a line"):
        analyze(points, k=8)


def test_a_complex_npy_is_refused(tmp_path):
    np.save(tmp_path / "c.npy", np.random.default_rng(0).random((50, 3)) + 1j)
    with pytest.raises(ShapeFileError, match="real numbers"):
        read_shape(tmp_path / "c.npy")


def test_ply_face_ids_must_be_integers_and_long_headers_are_read(tmp_path):
    header = "ply\nformat ascii 1.0\n{comment}element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    (tmp_path / "f.ply").write_text(header.format(comment="") + "element face 1\nproperty list uchar float "
                                    "vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2.7\n")
    with pytest.raises(ShapeFileError, match="integers"):
        read_shape(tmp_path / "f.ply")
    long = header.format(comment="comment " + "x" * 70_000 + "\n") + "end_header\n0 0 0\n1 0 0\n0 1 0\n"
    (tmp_path / "c.ply").write_text(long)
    assert read_shape(tmp_path / "c.ply").n_vertices == 3


def test_an_older_untagged_cache_of_entries_only_is_adopted(tmp_path):
    cache = SpectrumCache(tmp_path / "c")
    shape = sphere(1).shape
    analyze(shape, k=K, cache=cache)
    (cache.directory / "CACHEDIR.TAG").unlink()  # as an older gisif left it
    assert cache.entries() == []
    analyze(shape, k=K + 2, cache=cache)
    assert cache.owned() and len(cache.entries()) == 2
