"""Fault injection: every item of issue 20 (nothing lost, nothing stale) as a test.

Tiny shapes (sphere(1), star(1), k <= 20) keep this fast; the kill loop and the long
fuzzing runs are in ``scripts/checks/fault_injection.py`` (``docs/experiments/fault_injection.md``).
``GISIF_FUZZ_EXAMPLES`` sets the hypothesis examples per fuzz test (default 100).
"""

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import gisif
from gisif import Params, analyze
from gisif.analysis.pipeline import prepare
from gisif.app.batch import expand_inputs, run
from gisif.app.cli import main
from gisif.errors import (GisifError, InvalidShapeError, OutputExistsError, ParameterError, ResourceError,
                          ShapeFileError)
from gisif.files import claim, to_json
from gisif.npz import write_npz
from gisif.shapes.io import read_shape, write_mesh
from gisif.shapes.shape import Shape
from gisif.spectral import spectrum as spectral
from gisif.spectral.cache import CacheWarning, SpectrumCache, entry_checksum, spectrum_key
from gisif.spectral.operators import laplace_beltrami
from gisif.synthetic import sphere, star
from gisif.system import alive, descendants

from .conftest import needs_viewer
from .runs import K, PARAMS, ROOT, claimed_elsewhere, cli, default_sigint, one_error_line

FUZZ = settings(max_examples=int(os.environ.get("GISIF_FUZZ_EXAMPLES", "100")), deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@pytest.fixture
def shapes_dir(tmp_path):
    """Issue item 1's folder: a/cat.off (star), b/cat.off (sphere), cat.ply (another sphere)."""
    root = tmp_path / "in1"
    (root / "a").mkdir(parents=True)
    (root / "b").mkdir()
    write_mesh(root / "a" / "cat.off", star(1).shape)
    write_mesh(root / "b" / "cat.off", sphere(1).shape)
    write_mesh(root / "cat.ply", sphere(2).shape)
    return root


# 1. batch outputs collide

def test_batch_names_keep_the_path_inside_the_folder(shapes_dir, tmp_path):
    rows = run([str(shapes_dir)], tmp_path / "out", PARAMS, jobs=1)
    assert [r["status"] for r in rows] == ["done"] * 3
    assert sorted(r["name"] for r in rows) == ["a/cat", "b/cat", "cat"]
    sizes = {r["name"]: np.load(tmp_path / "out" / f"{r['name']}.npz")["gisifs"].shape[0] for r in rows}
    assert sizes == {"a/cat": star(1).shape.n_vertices, "b/cat": 42, "cat": 162}


def test_batch_refuses_two_inputs_with_one_name(tmp_path):
    write_mesh(tmp_path / "cat.off", star(1).shape)
    write_mesh(tmp_path / "cat.obj", sphere(1).shape)
    with pytest.raises(ParameterError, match=r"cat\.obj and .*cat\.off"):
        expand_inputs([str(tmp_path)])


# 2. resume trusts stale and broken results

@pytest.mark.parametrize("damage", ["replace input", "truncate npz", "empty ply", "edit json"])
def test_resume_redoes_stale_or_damaged_results(shapes_dir, tmp_path, damage):
    out = tmp_path / "out"
    inputs = [str(shapes_dir / "b" / "cat.off")]
    assert run(inputs, out, PARAMS, jobs=1)[0]["status"] == "done"
    assert run(inputs, out, PARAMS, jobs=1)[0]["status"] == "skipped"
    if damage == "replace input":
        write_mesh(shapes_dir / "b" / "cat.off", star(1).shape, force=True)
    elif damage == "truncate npz":
        data = (out / "cat.npz").read_bytes()
        (out / "cat.npz").write_bytes(data[: len(data) // 2])
    elif damage == "empty ply":
        (out / "cat.ply").write_bytes(b"")
    else:
        (out / "cat.json").write_text("{}")
    row = run(inputs, out, PARAMS, jobs=1)[0]
    assert row["status"] == "done" and row["redone"]
    assert np.load(out / "cat.npz")["gisifs"].shape[0] == read_shape(inputs[0]).n_vertices
    assert run(inputs, out, PARAMS, jobs=1)[0]["status"] == "skipped"


def test_cli_batch_says_what_it_redoes(shapes_dir, tmp_path):
    out = tmp_path / "out"
    args = ["batch", str(shapes_dir / "b"), "--k", K, "--m", 4, "--out", out, "--jobs", 1]
    assert cli(*args).returncode == 0
    write_mesh(shapes_dir / "b" / "cat.off", star(1).shape, force=True)
    result = cli(*args)
    assert result.returncode == 0 and "redone:" in result.stderr and "the input changed" in result.stderr


# 3. the cache

@pytest.fixture(scope="module")
def problem():
    shape = sphere(1).shape
    L, s = laplace_beltrami(shape)
    return shape, L, s


@pytest.fixture
def cached(tmp_path):
    """A cache holding the spectrum of sphere(1), and that shape."""
    cache = SpectrumCache(tmp_path / "cache")
    shape = sphere(1).shape
    analyze(shape, k=K, cache=cache)
    (entry,) = cache.entries()
    return cache, shape, entry


def _rewrite(entry: Path, change) -> None:
    """Rewrite an entry with changed arrays and a fresh, matching checksum (a well-formed wrong entry)."""
    with np.load(entry) as data:
        arrays = {name: data[name].copy() for name in ("eigenvalues", "eigenvectors", "mass")}
        info = str(data["info"])
    arrays, info = change(arrays, info)
    write_npz(entry, {**arrays, "info": info, "checksum": entry_checksum(arrays, info)})


def _scale_eigenvalues(arrays, info):
    return {**arrays, "eigenvalues": arrays["eigenvalues"] * 1.5}, info


def _drop_a_row(arrays, info):
    return {**arrays, "eigenvectors": arrays["eigenvectors"][:-1], "mass": arrays["mass"][:-1]}, info


def _uncertified(arrays, info):
    return arrays, json.dumps({**json.loads(info), "complete": False})


@pytest.mark.parametrize("damage", ["truncate", "empty", "flip a byte", "altered eigenvalues", "a row missing",
                                    "not certified"])
def test_bad_cache_entry_is_recomputed_with_a_warning(cached, damage):
    cache, shape, entry = cached
    data = entry.read_bytes()
    if damage == "truncate":
        entry.write_bytes(data[: len(data) // 2])
    elif damage == "empty":
        entry.write_bytes(b"")
    elif damage == "flip a byte":
        entry.write_bytes(data[:-200] + bytes([data[-200] ^ 0x55]) + data[-199:])
    else:
        _rewrite(entry, {"altered eigenvalues": _scale_eigenvalues, "a row missing": _drop_a_row,
                         "not certified": _uncertified}[damage])
    fresh = analyze(shape, k=K)
    with pytest.warns(CacheWarning, match="bad"):
        again = analyze(shape, k=K, cache=cache)
    assert "cached" not in again.spectrum.info
    np.testing.assert_allclose(again.spectrum.eigenvalues, fresh.spectrum.eigenvalues, atol=1e-8)
    assert analyze(shape, k=K, cache=cache).spectrum.info["cached"] is True  # the entry was rewritten


def test_key_hashes_shapes_and_dtypes():
    mesh = star(1).shape
    raw = mesh.V.tobytes() + mesh.F.tobytes()  # the old key hashed exactly these bytes
    cloud = Shape(np.frombuffer(raw, dtype=np.float64).reshape(-1, 3).copy(), None)
    assert cloud.V.tobytes() == raw
    assert spectrum_key(mesh, k=5) != spectrum_key(cloud, k=5)
    assert spectrum_key(mesh, k=5) != spectrum_key(Shape(mesh.V, None), k=5)


def test_cache_write_failures_are_warnings(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.warns(CacheWarning, match="could not write"):
        result = analyze(sphere(1).shape, k=K, cache=SpectrumCache(blocker / "cache"))
    assert result.spectrum.k == K


def test_cache_size_cap_evicts_least_recently_used(tmp_path, monkeypatch, problem):
    from gisif.spectral.cache import cached_eigenpairs

    shape, L, s = problem
    cache = SpectrumCache(tmp_path)
    for k in (6, 7, 8):
        cached_eigenpairs(shape, L, s, k, "cotangent", "voronoi", cache)
        time.sleep(0.02)
    one = max(p.stat().st_size for p in cache.entries())
    monkeypatch.setenv("GISIF_CACHE_MAX_MB", str(2.5 * one / 2**20))
    cached_eigenpairs(shape, L, s, 6, "cotangent", "voronoi", cache)  # used again: now the most recent
    cached_eigenpairs(shape, L, s, 9, "cotangent", "voronoi", cache)
    assert len(cache.entries()) == 2 and cache.entries()[0].stem == spectrum_key(shape, operator="cotangent",
                                                                                  mass="voronoi", k=6)
    assert cache.clear() == 2 and cache.entries() == []


def test_cli_cache_problems_are_one_warning_line(tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    result = cli("analyze", tmp_path / "s.off", "--k", K, "--out", tmp_path / "o", cache=blocker)
    assert result.returncode == 0, result.stderr
    assert [line for line in result.stderr.splitlines() if "cache" in line][0].startswith("warning: could not write")
    info = cli("cache", "info", cache=tmp_path / "c")
    assert info.returncode == 0 and "0 entries" in info.stdout


# 4. concurrent runs overwrite without --force

def test_a_second_claim_on_the_same_outputs_fails_until_its_holder_dies(tmp_path):
    outputs = [tmp_path / "bunny.npz", tmp_path / "bunny.ply"]
    with claimed_elsewhere(outputs[1]) as holder:
        with pytest.raises(OutputExistsError, match="another gisif run"):
            with claim(outputs):
                pass
        assert list(tmp_path.glob("*.npz")) == []
        holder.kill()  # SIGKILL: its lock file stays, the kernel releases the lock
        holder.wait()
        assert (tmp_path / ".bunny.ply.claim").exists()
        with claim(outputs):
            pass
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_claim_is_judged_by_its_lock_not_a_process_id(tmp_path):
    """A claim file naming a live process (another pid namespace's run, or a reused pid) does not block; a locked
    claim blocks whatever process id it names."""
    target = tmp_path / "s.npz"
    (tmp_path / ".s.npz.claim").write_text(f"pid {os.getpid()} on another host")
    with claim([target]):
        pass
    with claimed_elsewhere(target):
        (tmp_path / ".s.npz.claim").read_text()
        with pytest.raises(OutputExistsError, match="another gisif run"):
            with claim([target]):
                pass


def test_cli_fails_in_one_line_while_another_run_writes(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    with claimed_elsewhere(tmp_path / "dk" / "s.npz"):
        line = one_error_line(cli("analyze", tmp_path / "s.off", "--k", K, "--out", tmp_path / "dk"))
    assert "another gisif run" in line and not (tmp_path / "dk" / "s.npz").exists()


# 5. interrupted writes leave temporary files

def test_stages_of_dead_runs_are_cleaned_and_live_ones_kept(tmp_path):
    dead = [tmp_path / ".in.npz.ab_12x.stage", tmp_path / ".in.json.cd34.stage"]
    live = tmp_path / ".other.npz.ef56.stage"
    write_mesh(tmp_path / "in.off", sphere(1).shape)
    with claimed_elsewhere(tmp_path / "other.npz"):  # its stage folder below is a live run's
        for stage in dead + [live]:
            stage.mkdir()
            (stage / "half.npz").write_bytes(b"x" * 100)
        assert main(["analyze", str(tmp_path / "in.off"), "--k", str(K), "--out", str(tmp_path)]) == 0
        assert not any(p.exists() for p in dead) and live.exists()
    left = sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("."))
    assert left == [".other.npz.claim", live.name]  # the killed holder's: free, removed by the next claim of it


# 6. interrupting a batch

def _batch_until_first_result(tmp_path):
    """A running ``gisif batch --jobs 2`` of twelve shapes (each about half a second: the signal must find the
    batch still running), once its first shape is done; and its workers."""
    folder = tmp_path / "in"
    folder.mkdir()
    for i in range(12):
        write_mesh(folder / f"s{i}.off", star(2).shape if i % 2 else sphere(3).shape)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    batch = subprocess.Popen([sys.executable, "-m", "gisif", "batch", str(folder), "--k", "60", "--out", str(out),
                              "--jobs", "2", "--no-cache"], stderr=subprocess.PIPE, text=True, env=env,
                             start_new_session=True, preexec_fn=default_sigint)
    workers: set[int] = set()
    deadline = time.time() + 90
    while time.time() < deadline and not list(out.glob("*.manifest.json")):
        workers |= descendants(batch.pid)
        time.sleep(0.05)
    return batch, workers | descendants(batch.pid), folder, out, env


@pytest.mark.slow
def test_sigkill_of_a_batch_takes_its_workers_along(tmp_path):
    batch, workers, *_ = _batch_until_first_result(tmp_path)
    assert workers
    batch.kill()
    batch.communicate(timeout=30)
    deadline = time.time() + 10
    while alive(workers) and time.time() < deadline:
        time.sleep(0.1)
    assert alive(workers) == []


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_stops_a_batch_keeps_results_and_leaves_no_workers(tmp_path, signum):
    batch, workers, folder, out, env = _batch_until_first_result(tmp_path)
    start = time.time()
    if signum == signal.SIGINT:
        os.killpg(batch.pid, signum)  # Ctrl-C reaches the whole process group, workers included
    else:
        batch.send_signal(signum)
    _, stderr = batch.communicate(timeout=30)
    assert time.time() - start < 10
    assert batch.returncode == 128 + signum, stderr
    assert "Traceback" not in stderr and stderr.strip().splitlines()[-1].startswith("gisif: stopped by")
    time.sleep(0.5)
    assert alive(workers) == []
    summary = json.loads((out / "summary.json").read_text())["shapes"]
    finished = [r for r in summary if r["status"] == "done"]
    assert all((out / f"{r['name']}.manifest.json").is_file() for r in finished)
    assert {r["status"] for r in summary} <= {"done", "interrupted"}
    kept = list(out.glob("*.manifest.json"))  # a shape a worker finished just before the signal: kept on disk
    assert kept and len(kept) >= len(finished)  # (its row may still say interrupted: the result was in transit)
    rerun = subprocess.run([sys.executable, "-m", "gisif", "batch", str(folder), "--k", "60", "--out", str(out),
                            "--jobs", "2", "--no-cache"], capture_output=True, text=True, env=env, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    rows = json.loads((out / "summary.json").read_text())["shapes"]
    assert sum(r["status"] == "skipped" for r in rows) >= len(kept)


@pytest.mark.slow
def test_ctrl_c_and_closed_pipe_print_no_traceback(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(4).shape)  # k = 300 on 2562 vertices: a solve of a second or more
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run_ = subprocess.Popen([sys.executable, "-m", "gisif", "analyze", str(tmp_path / "s.off"), "--k", "300",
                             "--out", str(tmp_path / "o"), "--no-cache"], stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=default_sigint)
    deadline = time.time() + 120
    while time.time() < deadline and not list((tmp_path / "o").glob(".s.npz.claim")):
        time.sleep(0.05)  # the claim is taken just before the solve, so Ctrl-C arrives during it
    run_.send_signal(signal.SIGINT)
    _, stderr = run_.communicate(timeout=30)
    assert run_.returncode == 130 and "Traceback" not in stderr and "stopped by SIGINT" in stderr
    piped = subprocess.run(f"'{sys.executable}' -m gisif groups '{tmp_path / 's.off'}' --k 20 | head -1", shell=True,
                           capture_output=True, text=True, env=env, timeout=120)
    assert "Traceback" not in piped.stderr and "BrokenPipe" not in piped.stderr


# 7. output problems end in tracebacks

@pytest.mark.parametrize("command", ["analyze", "segment", "batch"])
def test_out_naming_an_existing_file_is_one_error_line(tmp_path, command):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    (tmp_path / "taken").write_text("")
    extra = ["--clusters", "2"] if command == "segment" else []
    line = one_error_line(cli(command, tmp_path / "s.off", "--k", K, "--m", 4, *extra, "--out", tmp_path / "taken"))
    assert "taken" in line


@pytest.mark.parametrize("args", [
    ["analyze", "S", "--k", K, "--out", "/proc/gisif-out"],
    ["segment", "S", "--k", K, "--m", 4, "--clusters", 2, "--out", "/proc/gisif-out"],
    ["groups", "S", "--k", K, "--json-out", "/proc/gisif-out/g.json"],
    ["orbits", "S", "--k", K, "--source", 0, "--out", "/proc/gisif-out/o.json"],
    ["batch", "S", "--k", K, "--out", "/proc/gisif-out"],
    ["perturb", "S", "--noise", 0.1, "--out", "/proc/gisif-out/p.off"],
    ["synth", "star", "--resolution", 1, "--out", "/proc/gisif-out/s.off"],
])
def test_unwritable_output_folder_is_one_error_line(tmp_path, args):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    line = one_error_line(cli(*[tmp_path / "s.off" if a == "S" else a for a in args]))
    assert "/proc/gisif-out" in line


# 8. parameters not validated

@pytest.mark.parametrize("args, expected", [
    (["analyze", "S", "--eps", "inf"], "[0, 10]"),
    (["analyze", "S", "--eps", "1e6"], "[0, 10]"),
    (["analyze", "S", "--k", "0"], ">= 1"),
    (["perturb", "S", "--points", "-5", "--out", "p.ply"], "[4, "),
    (["perturb", "S", "--noise", "nan", "--out", "p.off"], "finite"),
    (["evaluate", "S", "--symmetry", "x.npz", "--sources", "-3"], ">= 1"),
    (["evaluate", "S", "--symmetry", "x.npz", "--sources", "0"], ">= 1"),
    (["synth", "sphere", "--resolution", "-1", "--out", "x.off"], ">= 1"),
    (["synth", "sphere", "--resolution", "100", "--out", "x.off"], "smaller --resolution"),
    (["batch", "S", "--out", "o", "--jobs", "-1"], ">= 1"),
    (["render", "S", "--field", "x", "--width", "0", "--out", "r.png"], "[16, 8192]"),
    (["render", "S", "--field", "x", "--width", "100000", "--out", "r.png"], "[16, 8192]"),
])
def test_numeric_options_are_refused_with_their_range(tmp_path, args, expected):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    args = [str(tmp_path / "s.off") if a == "S" else a for a in args]
    line = one_error_line(cli(*args, cwd=tmp_path))
    assert expected in line


def test_view_of_a_truncated_results_file_is_one_error_line(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    assert main(["analyze", str(tmp_path / "s.off"), "--k", str(K), "--out", str(tmp_path / "o")]) == 0
    npz = tmp_path / "o" / "s.npz"
    npz.write_bytes(npz.read_bytes()[:500])
    with pytest.raises(ShapeFileError, match="not a gisif result"):
        gisif.read_analysis(npz, read_shape(tmp_path / "s.off"))


def test_json_never_holds_nan():
    text = to_json({"score": float("nan"), "values": np.array([np.inf, 1.0])})
    assert json.loads(text) == {"score": None, "values": [None, 1.0]} and "NaN" not in text


# 9. resource limits

def test_memory_check_honours_the_address_space_limit():
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, resource.RLIM_INFINITY));"
            "from gisif.spectral.spectrum import available_memory_bytes, check_memory;"
            "print(available_memory_bytes() < 2 * 2**30);"
            "check_memory(300_000, 3000)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=60)
    assert result.stdout.strip() == "True" and "ResourceError" in result.stderr


def test_cgroup_limits_are_read(tmp_path):
    from gisif import system

    (tmp_path / "memory.max").write_text("1000000\n")
    (tmp_path / "memory.current").write_text("400000\n")
    assert system._limit_room(str(tmp_path), "memory.max", "memory.current") == 600000
    (tmp_path / "memory.max").write_text("max\n")
    assert system._limit_room(str(tmp_path), "memory.max", "memory.current") is None


def test_large_requests_print_an_estimate(capsys):
    from gisif.app.cli.runner import print_estimate

    print_estimate(28_000, 5001)
    assert "GiB" in capsys.readouterr().err
    print_estimate(2_000, 20)
    assert capsys.readouterr().err == ""


def test_resource_error_is_typed(monkeypatch):
    monkeypatch.setattr(spectral, "available_memory_bytes", lambda: 2**20)
    with pytest.raises(ResourceError, match="GiB"):
        spectral.check_memory(100_000, 1000)


# 10. messages that mislead

def test_a_tiny_or_huge_shape_is_analyzed_like_at_scale_one():
    base = star(1).shape
    expected = analyze(base, k=20).multiplicities.tolist()
    for scale in (1e-150, 1e40):
        result = analyze(Shape(base.V * scale, base.F), k=20)
        assert result.multiplicities.tolist() == expected
        assert result.spectrum.info["scale"] == pytest.approx(scale, rel=1)


def test_repair_of_a_tiny_shape_keeps_its_faces():
    pytest.importorskip("pymeshlab")
    from gisif.shapes.repair import repair

    s = sphere(2).shape
    fixed, _ = repair(Shape(s.V * 1e-150, s.F))
    assert len(fixed.F) == len(s.F)
    np.testing.assert_allclose(fixed.V, s.V * 1e-150, rtol=1e-6)


def test_after_repair_the_message_does_not_suggest_repair(monkeypatch):
    import gisif.shapes.repair

    s = sphere(1).shape
    a, b, _ = s.F[0]
    V = np.vstack([s.V, (s.V[a] + s.V[b]) / 2])  # a collinear zero-area triangle on an edge
    F = np.vstack([s.F, [[a, len(s.V), b]]])
    with pytest.raises(InvalidShapeError, match="pass repair=True"):
        prepare(Shape(V, F), k=10)
    monkeypatch.setattr(gisif.shapes.repair, "repair", lambda shape: (shape, {"steps": []}))  # a repair that fails
    with pytest.raises(InvalidShapeError) as caught:
        prepare(Shape(V, F), k=10, repair=True)
    assert "repair=True" not in str(caught.value) and "could not fix" in str(caught.value)


def test_k_advice_is_not_off_by_one():
    s = sphere(1).shape  # 42 vertices
    with pytest.raises(InvalidShapeError, match="pass k <= 40"):
        analyze(s, k=41)
    assert analyze(s, k=40).spectrum.k == 40


def test_folders_and_fifos_are_named_for_what_they_are(tmp_path):
    with pytest.raises(ShapeFileError, match="is a folder"):
        read_shape(tmp_path)
    os.mkfifo(tmp_path / "pipe.off")
    with pytest.raises(ShapeFileError, match="not a regular file"):
        read_shape(tmp_path / "pipe.off")


def test_argument_errors_are_one_line():
    line = one_error_line(cli("analyze", "x.off", "--k", "ten"))
    assert "--k" in line and "usage" not in line


# 11. library calls with untyped exceptions

@pytest.mark.parametrize("call, error", [
    (lambda s: analyze(None), ParameterError),
    (lambda s: analyze((s.V, s.F)), InvalidShapeError),
    (lambda s: analyze(s, k="10"), ParameterError),
    (lambda s: analyze(s, k=10.5), ParameterError),
    (lambda s: analyze(s, m=None), ParameterError),
    (lambda s: analyze(s, eps=float("inf")), ParameterError),
    (lambda s: analyze(s, cache="path"), ParameterError),
    (lambda s: analyze(s, k=True), ParameterError),
    (lambda s: analyze(s.V + 0j, s.F), InvalidShapeError),
])
def test_library_arguments_raise_typed_errors(call, error):
    with pytest.raises(error):
        call(sphere(1).shape)


def test_library_accepts_numpy_integers_and_arrays():
    s = sphere(1).shape
    result = analyze(s, k=np.int64(10))
    assert type(result.params.k) is int and json.loads(to_json(result.params.to_json()))["k"] == 10
    assert analyze(s.V, s.F, k=10).spectrum.k == 10


# 12. render, zero faces, perturb onto its input

@needs_viewer
def test_render_refuses_other_picture_formats(tmp_path):
    write_mesh(tmp_path / "s.off", sphere(1).shape)
    assert "PNG" in one_error_line(cli("render", tmp_path / "s.off", "--field", "x", "--out", tmp_path / "r.jpg"))


def test_a_mesh_file_without_faces_is_a_point_cloud_with_a_note(tmp_path):
    cloud = tmp_path / "cloud.off"
    cloud.write_text("OFF\n4 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n")
    with pytest.warns(gisif.GisifWarning, match="without faces"):
        assert read_shape(cloud).is_point_cloud


def test_perturb_never_overwrites_its_input(tmp_path):
    write_mesh(tmp_path / "p.off", sphere(1).shape)
    before = (tmp_path / "p.off").read_bytes()
    line = one_error_line(cli("perturb", tmp_path / "p.off", "--noise", "0.1", "--out", tmp_path / "p.off", "--force"))
    assert "input" in line and (tmp_path / "p.off").read_bytes() == before


# property-based fuzzing: readers, parameters, cache

HEADERS = {".off": b"OFF\n", ".obj": b"v 0 0 0\n", ".ply": b"ply\nformat ascii 1.0\nelement vertex 3\n", ".xyz": b""}


@FUZZ
@given(suffix=st.sampled_from(sorted(HEADERS)), body=st.binary(max_size=300))
def test_fuzz_readers_fail_only_with_typed_errors(tmp_path, suffix, body):
    path = tmp_path / f"f{suffix}"
    path.write_bytes(HEADERS[suffix] + body)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gisif.GisifWarning)
        try:
            read_shape(path)
        except (ShapeFileError, InvalidShapeError):
            pass


VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10, 10**6), st.floats(allow_nan=True),
                   st.text(max_size=5), st.just(np.int64(7)), st.just(np.float32(2.5)), st.complex_numbers())


@FUZZ
@given(field=st.sampled_from(["k", "m", "eps", "select", "mass", "operator"]), value=VALUES)
def test_fuzz_parameters_are_valid_or_refused(field, value):
    try:
        params = Params(**{field: value})
    except ParameterError as exc:
        assert field in exc.arguments
        return
    json.loads(to_json(params.to_json()))  # valid JSON, no NaN
    assert isinstance(params.k, int) and isinstance(params.m, int)


@FUZZ
@given(offset=st.integers(0, 10**6), xor=st.integers(1, 255), cut=st.booleans())
def test_fuzz_cache_damage_is_detected(tmp_path_factory, problem, offset, xor, cut):
    from gisif.spectral.cache import cached_eigenpairs

    shape, L, s = problem
    cache = SpectrumCache(tmp_path_factory.mktemp("c"))
    first = cached_eigenpairs(shape, L, s, 8, "cotangent", "voronoi", cache)
    (entry,) = cache.entries()
    data = bytearray(entry.read_bytes())
    offset %= len(data)
    if cut:
        data = data[:offset]
    else:
        data[offset] ^= xor
    entry.write_bytes(bytes(data))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CacheWarning)
        again = cached_eigenpairs(shape, L, s, 8, "cotangent", "voronoi", cache)
    np.testing.assert_allclose(again.eigenvalues, first.eigenvalues, atol=1e-8)
    assert again.eigenvectors.shape == first.eigenvectors.shape


def test_every_error_is_a_gisif_error():
    assert all(issubclass(e, GisifError) for e in (ParameterError, InvalidShapeError, ShapeFileError,
                                                   OutputExistsError, ResourceError))
