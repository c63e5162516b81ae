"""`icskm bench` survives a pair it cannot run (issue 18): a failed row, every output, the exit code."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from icskm_core.cli import main
from icskm_core.mesh import write_off
from icskm_core.shapes import bend, icosphere


@pytest.fixture
def dataset(tmp_path):
    root = tmp_path / "ds"
    (root / "meshes").mkdir(parents=True)
    V, F = icosphere(3)
    V = np.asarray(V) * [2.0, 1.0, 0.7]
    for i, t in enumerate((0.0, 0.4, 0.8)):
        write_off(root / "meshes" / f"blob{i}.off", bend(V, t), F)
    (root / "meshes" / "blob3.off").write_text("NOT AN OFF FILE\n")
    write_off(root / "meshes" / "ball0.off", *icosphere(2))  # another class, another vertex count, no landmarks
    (root / "pairs.txt").write_text("blob0 blob1\nblob0 blob3\nblob1 blob2\nblob0 nosuchmesh\nblob0 ball0\n")
    return root


def _rows(out):
    with open(out / "per_pair.csv") as f:
        return {f"{r['source']}_to_{r['target']}": r for r in csv.DictReader(f)}


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_bad_pairs_become_rows_and_the_others_finish(dataset, tmp_path, capsys, jobs):
    out = tmp_path / f"out{jobs}"
    args = ["bench", str(dataset), "-o", str(out), "--k", "20", "--iters", "3", "--jobs", jobs, "--no-cache"]
    assert main(args) == 0  # some pairs ran: success unless --strict
    err = capsys.readouterr().err
    assert "3 failed]" in err and "3 of 5 pairs failed" in err
    assert "Traceback" not in err
    for f in ("per_pair.csv", "curve.csv", "summary.json", "curve.png"):
        assert (out / f).stat().st_size > 0
    rows = _rows(out)
    assert {k for k, r in rows.items() if r["status"] == "ok"} == {"blob0_to_blob1", "blob1_to_blob2"}
    assert "blob3.off" in rows["blob0_to_blob3"]["reason"] and "OFF" in rows["blob0_to_blob3"]["reason"]
    assert "nosuchmesh" in rows["blob0_to_nosuchmesh"]["reason"]
    assert "landmarks" in rows["blob0_to_ball0"]["reason"]  # no truth across classes without .pid files
    summary = json.loads((out / "summary.json").read_text())
    assert summary["pairs"] == 2 and summary["points"] > 0
    assert sorted(f["key"] for f in summary["failed"]) == ["blob0_to_ball0", "blob0_to_blob3", "blob0_to_nosuchmesh"]
    # only the pairs that ran are stored: a re-run retries the failed ones, and --strict makes them an error
    assert sorted(p.name for p in (out / "pairs").iterdir()) == ["blob0_to_blob1.json", "blob1_to_blob2.json"]
    assert main(args + ["--strict", "-q"]) == 1


def test_every_pair_failed_is_an_error(dataset, tmp_path, capsys):
    pairs = tmp_path / "bad_pairs.txt"
    pairs.write_text("blob0 blob3\n")
    out = tmp_path / "out"
    assert main(["bench", str(dataset), "--pairs", str(pairs), "-o", str(out), "-q"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["pairs"] == 0 and len(summary["failed"]) == 1
    assert "1 of 1 pairs failed" in capsys.readouterr().err


def test_a_dask_cluster_survives_a_bad_pair_too(dataset, tmp_path):
    distributed = pytest.importorskip("distributed")
    from icskm_core.bench import Dataset, PairJob, run_bench, write_outputs

    ds = Dataset.open(dataset)
    opts = {"k": 20, "iters": 3, "k_start": 10}
    jobs = [PairJob(str(ds.root), "blob0", "blob1", options=opts, cache=False),
            PairJob(str(ds.root), "blob0", "blob3", options=opts, cache=False)]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        results = list(run_bench(jobs, tmp_path, dask_address=cluster.scheduler_address))
    assert sorted("failed" in r for r in results) == [False, True]
    summary = write_outputs(results, tmp_path, label="dask", plot=False)
    assert summary["pairs"] == 1 and [f["key"] for f in summary["failed"]] == ["blob0_to_blob3"]
