"""gisif batch: local pool and Dask give the same results; failures are isolated; reruns resume."""

import json
import shutil

import numpy as np
import pytest

from gisif import Params
from gisif.app.batch import BatchParams, expand_inputs, run
from gisif.app.cli import main

from .conftest import SHARED, SYNTHETIC, needs_batch

PARAMS = BatchParams(Params(k=30, m=8), evaluate=True)


@pytest.fixture(scope="module")
def collection(tmp_path_factory):
    """Six synthetic shapes with symmetry sidecars, plus a shared FAUST shape with its .vts pair if present."""
    folder = tmp_path_factory.mktemp("shapes")
    for name in ("star", "wheel", "cup", "creature", "octopus", "torus"):
        for suffix in (".off", ".off.symmetry.npz"):
            shutil.copy(SYNTHETIC / f"{name}{suffix}", folder / f"{name}{suffix}")
    faust = SHARED / "meshes" / "faust_000.off"
    if faust.is_file():
        shutil.copy(faust, folder)
        for suffix in (".vts", ".sym.vts"):
            shutil.copy(SHARED / "symmetry" / f"faust_000{suffix}", folder)
    return folder


def results(out_dir):
    return {p.stem: np.load(p)["gisifs"] for p in sorted(out_dir.glob("*.npz"))}


@needs_batch
def test_local_pool_and_dask_agree(collection, tmp_path):
    local = run([str(collection)], tmp_path / "local", PARAMS, jobs=2)
    dask = run([str(collection)], tmp_path / "dask", PARAMS, dask_workers=2)
    assert len(local) >= 6 and all(r["status"] == "done" for r in local + dask)
    a, b = results(tmp_path / "local"), results(tmp_path / "dask")
    assert a.keys() == b.keys() and len(a) == len(local)
    for name in a:
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-12 * abs(a[name]).max())
    exact = [r for r in local if r["name"] != "faust_000"]
    assert all(r["scores"]["invariance_max"] < 1e-8 for r in exact)  # exact symmetries: invariant GISIFs


def test_sequential_matches_pool(collection, tmp_path):
    rows = run([str(collection / "star.off"), str(collection / "cup.off")], tmp_path / "seq", PARAMS, jobs=1)
    pool = run([str(collection / "star.off"), str(collection / "cup.off")], tmp_path / "pool", PARAMS, jobs=2)
    assert [r["status"] for r in rows + pool] == ["done"] * 4
    for name, f in results(tmp_path / "seq").items():
        np.testing.assert_allclose(f, results(tmp_path / "pool")[name], atol=1e-12 * abs(f).max())


def test_one_broken_file_fails_alone(collection, tmp_path, capsys):
    mixed = tmp_path / "mixed"
    shutil.copytree(collection, mixed)
    (mixed / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n")
    status = main(["batch", str(mixed), "--out", str(tmp_path / "out"), "--k", "20", "--m", "5", "--jobs", "2"])
    assert status == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["shapes"]
    failed = [r for r in summary if r["status"] == "failed"]
    assert [r["name"] for r in failed] == ["broken"] and "truncated" in failed[0]["error"]
    assert sum(r["status"] == "done" for r in summary) == len(summary) - 1
    assert (tmp_path / "out" / "summary.csv").read_text().count("\n") == len(summary) + 1


def test_rerun_skips_and_interrupted_run_resumes(collection, tmp_path):
    out = tmp_path / "out"
    shapes = sorted(str(p) for p in collection.glob("*.off"))
    run(shapes[:3], out, PARAMS, jobs=1)  # a run stopped after three shapes
    rows = run(shapes, out, PARAMS, jobs=2)
    assert [r["status"] for r in rows[:3]] == ["skipped"] * 3
    assert all(r["status"] == "done" for r in rows[3:])
    assert all(r["status"] == "skipped" for r in run(shapes, out, PARAMS, jobs=2))
    (out / f"{rows[0]['name']}.ply").unlink()  # a result set left incomplete is redone
    assert run(shapes[:1], out, PARAMS, jobs=1)[0]["status"] == "done"
    changed = run(shapes[:1], out, BatchParams(Params(k=31, m=8)), jobs=1)  # other parameters: redone
    assert changed[0]["status"] == "done"


def test_expand_inputs_globs_and_errors(collection):
    assert len(expand_inputs([str(collection / "*.off")])) >= 6
    from gisif.errors import ParameterError

    with pytest.raises(ParameterError, match="no such file"):
        expand_inputs([str(collection / "nothing*.obj")])


@needs_batch
def test_existing_scheduler_address(collection, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        rows = run([str(collection / "star.off")], tmp_path, PARAMS, scheduler=cluster.scheduler_address)
    assert rows[0]["status"] == "done"


def test_an_edited_manifest_row_is_not_reported(tmp_path):
    """Issue 35, item 6: a manifest's row edited to other numbers is not trusted; the shape is redone."""
    from gisif.shapes.io import write_mesh
    from gisif.synthetic import sphere

    path = tmp_path / "cat.off"
    write_mesh(path, sphere(1).shape)
    params = BatchParams(Params(k=12, m=4))
    first = run([str(path)], tmp_path / "out", params, jobs=1)[0]
    record_path = tmp_path / "out" / "cat.manifest.json"
    record = json.loads(record_path.read_text())
    record["row"].update(vertices=7, groups=999)
    record_path.write_text(json.dumps(record))
    again = run([str(path)], tmp_path / "out", params, jobs=1)[0]
    assert again["status"] == "done" and "row" in again["redone"]
    assert (again["vertices"], again["groups"]) == (first["vertices"], first["groups"])
    assert run([str(path)], tmp_path / "out", params, jobs=1)[0]["status"] == "skipped"
