"""The evaluator and `icskm bench` on the benchmark data (skipped without it)."""

import json

import numpy as np
import pytest

from icskm_core import read_mesh
from icskm_core.bench import Dataset, PairJob, published_errors, read_sym_info, run_bench, write_outputs
from icskm_core.cli import main
from icskm_core.evaluate import ProtocolSamples, errors_allowing_symmetry, geodesic_errors, summarise

pytestmark = pytest.mark.data


def test_published_blended_pooled_figures(data):
    """The data README's pooled Blended figures, recomputed from the Stats blocks."""
    pub = published_errors(data / "published/blended/tosca")
    assert len(pub) == 80 and all(len(e) == 1024 for e in pub.values())
    s = summarise(np.concatenate(list(pub.values())))
    for t, want in ((0.025, 53.3), (0.05, 83.9), (0.1, 96.5), (0.15, 98.0)):
        assert s[f"within_{t:g}"] == pytest.approx(want, abs=0.1)


def test_evaluator_is_honest(data):
    import igl

    X = read_mesh(data / "tosca/meshes/wolf0.off")
    Y = read_mesh(data / "tosca/meshes/wolf1.off")
    pts = ProtocolSamples.for_mesh(X).points
    assert np.all(geodesic_errors(Y, np.arange(X.n_vertices), pts, pts) == 0)
    # a shifted map, against libigl's exact geodesic called directly
    rng = np.random.default_rng(0)
    p2p = rng.permutation(X.n_vertices)
    few = pts[:12]
    e = np.array([], dtype=np.int64)
    direct = np.array([igl.exact_geodesic(Y.V, Y.F, np.array([i]), e, np.array([p2p[i]]), e)[0] for i in few]) / np.sqrt(Y.area)
    np.testing.assert_allclose(geodesic_errors(Y, p2p, few, few, method="exact"), direct, rtol=1e-9)
    heat = geodesic_errors(Y, p2p, few, few, method="heat")
    assert np.median(np.abs(heat - direct) / direct) < 0.05  # heat vs exact: a few per cent


def test_symmetry_allowance_picks_the_mirror(data):
    Y = read_mesh(data / "tosca/meshes/wolf0.off")
    pid = np.loadtxt(data / "tosca/landmarks/wolf.pid", usecols=0).astype(int)
    pairs, _ = read_sym_info(data / "tosca/landmarks/wolf.sym.info")
    from icskm_core.bench import landmark_flip

    mirrored = pid[landmark_flip(len(pid), pairs)]
    p2p = np.arange(Y.n_vertices)
    p2p[pid] = mirrored  # a map that is the mirror image at the landmarks
    err, flipped = errors_allowing_symmetry(Y, p2p, pid, mirrored, pid)
    assert flipped and np.all(err == 0)


def test_bench_cli_resumes_and_writes_outputs(data, tmp_path):
    pairs = tmp_path / "pairs.txt"
    pairs.write_text("wolf0 wolf1\n")
    out = tmp_path / "out"
    args = ["bench", str(data / "tosca"), "--pairs", str(pairs), "-o", str(out), "--iters", "8", "--k", "60", "-q"]
    assert main(args) == 0
    for f in ("per_pair.csv", "curve.csv", "summary.json", "curve.png", "pairs/wolf0_to_wolf1.json"):
        assert (out / f).stat().st_size > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["pairs"] == 1 and summary["points"] == 1024
    assert summary["pooled"]["within_0.1"] > 90
    assert summary["published_blended"]["pairs"] == 1
    # a re-run with the same parameters does not recompute: mark the stored result and see it survive
    stored = out / "pairs/wolf0_to_wolf1.json"
    r = json.loads(stored.read_text())
    r["timings"]["marker"] = 1.0
    stored.write_text(json.dumps(r))
    assert main(args) == 0
    assert json.loads(stored.read_text())["timings"]["marker"] == 1.0
    # other parameters: recomputed
    assert main(args[:-1] + ["--seed", "3", "-q"]) == 0
    assert "marker" not in json.loads(stored.read_text())["timings"]


def test_bench_on_a_dask_local_cluster(data, tmp_path):
    distributed = pytest.importorskip("distributed")
    ds = Dataset.open(data / "tosca")
    jobs = [PairJob(str(ds.root), "wolf0", "wolf1", init="landmarks:5", options={"k": 40, "iters": 5, "k_start": 10})]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        results = list(run_bench(jobs, tmp_path, dask_address=cluster.scheduler_address))
    assert len(results) == 1 and results[0]["summary"]["within_0.1"] > 90
    assert (tmp_path / "pairs/wolf0_to_wolf1.json").exists()
    summary = write_outputs(results, tmp_path, label="dask", plot=False)
    assert summary["points"] == 1024


def test_bench_pyfm_zoomout_peer(data, tmp_path):
    pytest.importorskip("pyFM")
    ds = Dataset.open(data / "tosca")
    job = PairJob(str(ds.root), "wolf0", "wolf1", method="pyfm-zoomout", init="landmarks:5", options={"k": 60})
    r = next(run_bench([job], tmp_path))
    assert r["summary"]["within_0.1"] > 80


def test_non_isometric_pair_with_half_the_landmarks(data, tmp_path):
    """dog -> horse share the animal landmark scheme: half initialise, the other half evaluate."""
    ds = Dataset.open(data / "tosca")
    job = PairJob(str(ds.root), "wolf0", "cat0", init="pid-half", options={"k": 40, "iters": 5, "k_start": 10})
    r = next(run_bench([job], tmp_path))
    pid = np.loadtxt(data / "tosca/landmarks/wolf.pid", usecols=0)
    assert r["truth"] == "pid-half" and len(r["errors"]) == len(pid) // 2
    assert r["summary"]["within_0.25"] > 50  # a sanity floor: a random map scores far lower


def test_bench_allow_symmetry_mirrors_the_truth_by_sym_info_or_by_a_computed_self_map(data, tmp_path):
    from icskm_core.bench import _mirrored_truth, landmark_flip
    from icskm_core.io import read_pid

    ds = Dataset.open(data / "tosca")
    # landmark truth: each evaluated landmark's partner under the class's .sym.info
    job = PairJob(str(ds.root), "wolf0", "cat0", init="pid-half", allow_symmetry=True)
    pid_cat = read_pid(data / "tosca/landmarks/cat.pid")
    pairs, _ = read_sym_info(data / "tosca/landmarks/cat.sym.info")
    truth = pid_cat[1::2]
    got, how = _mirrored_truth(job, ds, None, truth)
    assert how == "sym.info"
    np.testing.assert_array_equal(got, pid_cat[landmark_flip(len(pid_cat), pairs)][1::2])
    # dense truth: the target's own symmetry; a left/right landmark pair lands near its partner
    Y = read_mesh(data / "tosca/meshes/wolf1.off")
    pid_w = read_pid(data / "tosca/landmarks/wolf.pid")
    wpairs, _ = read_sym_info(data / "tosca/landmarks/wolf.sym.info")
    job = PairJob(str(ds.root), "wolf0", "wolf1", allow_symmetry=True)
    got, how = _mirrored_truth(job, ds, Y, pid_w)
    assert how == "computed self-map"
    partner = pid_w[landmark_flip(len(pid_w), wpairs)]
    d = np.linalg.norm(Y.V[got] - Y.V[partner], axis=1) / np.sqrt(Y.area)
    assert np.mean(d < 0.05) >= 0.9
    # and through run_pair: a correct map keeps the truth as given
    r = next(run_bench([PairJob(str(ds.root), "wolf0", "wolf1", allow_symmetry=True,
                                options={"k": 40, "iters": 5, "k_start": 10})], tmp_path))
    assert r["flipped"] is False and r["mirror"] == "computed self-map"
    assert r["summary"]["within_0.05"] > 90
