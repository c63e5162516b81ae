"""The Princeton protocol over a dataset: per-pair jobs, pooled results.

A dataset folder is laid out like the benchmark's (``meshes/NAME.off``,
``landmarks/CLASS.pid`` / ``.sym.info``, ``pairs.txt`` with ``src tgt`` per
line).  :func:`run_pair` is one self-contained job (picklable arguments,
JSON-ready result), so the same function runs in-process, in a local
process pool, or on a Dask cluster.  :func:`run_bench` drives the jobs,
writes every pair's result atomically as soon as it arrives (a re-run skips
pairs already done with the same parameters) and :func:`write_outputs`
pools them into the CSV/JSON/PNG outputs.

No Qt, no VTK; matplotlib (Agg) only when a plot is asked for.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import logging
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from .errors import InputError
from .evaluate import THRESHOLDS, ProtocolSamples, cumulative_curve, errors_allowing_symmetry, geodesic_errors, summarise
from .io import atomic_write_text, read_pid

log = logging.getLogger(__name__)

__all__ = [
    "Dataset", "PairJob", "run_pair", "run_pair_safely", "failed_result", "run_bench", "write_outputs",
    "published_errors", "read_sym_info", "parse_init",
]

METHODS = ("icskm", "icp", "pyfm-zoomout")
# bump when the landmark draw, the protocol's samples or the geodesic evaluator change: every
# stored result of a peer method (pyFM) is then recomputed; ICSKM results follow the package version
PROTOCOL_REVISION = 1


# ---------------------------------------------------------------- the dataset

def mesh_class(name: str) -> str:
    """Class of a benchmark shape: its name without the trailing pose number."""
    return re.sub(r"\d+$", "", name) or name


@dataclass(frozen=True)
class Dataset:
    """A benchmark-style folder (see the module docstring)."""

    root: Path

    @classmethod
    def open(cls, root) -> "Dataset":
        root = Path(root)
        if not (root / "meshes").is_dir():
            raise InputError("not a dataset folder: it has no meshes/ subfolder", root)
        return cls(root)

    def mesh_path(self, name: str) -> Path:
        for ext in (".off", ".obj", ".ply", ".stl"):
            p = self.root / "meshes" / f"{name}{ext}"
            if p.exists():
                return p
        raise InputError(f"no mesh named {name!r} in {self.root / 'meshes'}")

    def landmark_file(self, name: str, suffix: str) -> Path | None:
        """``landmarks/<class><suffix>``; a dataset with one class (SCAPE) has a single file."""
        folder = self.root / "landmarks"
        p = folder / f"{mesh_class(name)}{suffix}"
        if p.exists():
            return p
        found = sorted(folder.glob(f"*{suffix}")) if folder.is_dir() else []
        return found[0] if len(found) == 1 else None

    def pairs(self, pairs_file=None) -> list[tuple[str, str]]:
        path = Path(pairs_file) if pairs_file else self.root / "pairs.txt"
        if not path.exists():
            raise InputError("pairs file not found", path)
        out = []
        for no, line in enumerate(path.read_text().splitlines(), 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 2:
                raise InputError(f"line {no}: expected 'src tgt', got {line!r}", path)
            out.append((parts[0], parts[1]))
        if not out:
            raise InputError("the pairs file lists no pairs", path)
        return out


def read_sym_info(path) -> tuple[np.ndarray, np.ndarray]:
    """Parse ``<class>.sym.info``: ``(pairs (p, 2), axis (a,))`` of landmark numbers.

    Pairs ``i j`` swap under the left/right symmetry; after a blank line come
    the landmarks on the symmetry axis.
    """
    text = Path(path).read_text()
    blocks = re.split(r"\n\s*\n", text.strip(), maxsplit=1)
    pairs = [tuple(map(int, ln.split()[:2])) for ln in blocks[0].splitlines() if len(ln.split()) >= 2]
    axis = [int(ln.split()[0]) for ln in blocks[1].splitlines() if ln.strip()] if len(blocks) > 1 else []
    return np.array(pairs, np.int64).reshape(-1, 2), np.array(axis, np.int64)


def landmark_flip(n_points: int, sym_pairs: np.ndarray) -> np.ndarray:
    """Permutation of landmark numbers under the symmetry (axis points fixed)."""
    perm = np.arange(n_points)
    perm[sym_pairs[:, 0]] = sym_pairs[:, 1]
    perm[sym_pairs[:, 1]] = sym_pairs[:, 0]
    return perm


# ---------------------------------------------------------------- one pair

def parse_init(spec: str) -> tuple[str, int]:
    """``auto`` -> ("auto", 0); ``landmarks:K`` -> ("landmarks", K); ``pid-half`` -> ("pid-half", 0)."""
    if spec in ("auto", "pid-half"):
        return spec, 0
    m = re.fullmatch(r"landmarks:(\d+)", spec)
    if m and int(m.group(1)) >= 3:
        return "landmarks", int(m.group(1))
    raise InputError(f"--init must be auto, landmarks:K (K >= 3) or pid-half, got {spec!r}")


@dataclass(frozen=True)
class PairJob:
    """Everything one pair needs; plain data so it pickles to any worker."""

    root: str
    source: str
    target: str
    method: str = "icskm"
    init: str = "auto"
    preset: str = "default"
    options: dict = field(default_factory=dict)  # overrides of the preset
    seed: int = 0
    samples: int = 1024
    geodesic: str = "heat"
    cache: bool = True
    allow_symmetry: bool = False  # also score against the mirrored truth (chosen once per pair)

    @property
    def key(self) -> str:
        return f"{self.source}_to_{self.target}"

    def params(self) -> dict:
        """What the result depends on, code versions included: an upgrade recomputes.

        An ICSKM result depends on this package's version.  A pyFM result
        depends on pyFM's version and on this package only through the
        protocol (landmark draw, samples, geodesic evaluator):
        :data:`PROTOCOL_REVISION` stands for those, so that an upgrade of the
        engine does not rerun a peer whose figures it cannot change.
        """
        from . import __version__

        d = asdict(self)
        for k in ("root", "source", "target", "cache"):
            d.pop(k)
        if not d["allow_symmetry"]:
            d.pop("allow_symmetry")  # results stored before the option existed keep their key
        if self.method == "pyfm-zoomout":
            d.pop("preset")  # ICSKM's presets do not apply to the peer
            d["version"] = f"pyfmaps {_pyfm_version()}, protocol {PROTOCOL_REVISION}"
        else:
            d["version"] = __version__
        return d

    def params_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.params(), sort_keys=True).encode()).hexdigest()[:16]


def _ground_truth(job: PairJob, ds: Dataset, X, Y, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, str]:
    """(points, truth, init_pairs, kind) of a pair.

    Within a class (same vertex count and order) the truth is the identity
    at the protocol's farthest-point samples.  Across classes it is the
    landmark correspondence of the ``.pid`` files: ``pid-half`` initialises
    from every other landmark and evaluates on the rest.
    """
    kind, K = parse_init(job.init)
    same = X.n_vertices == Y.n_vertices and mesh_class(job.source) == mesh_class(job.target)
    if kind == "pid-half" or not same:
        fx, fy = ds.landmark_file(job.source, ".pid"), ds.landmark_file(job.target, ".pid")
        if fx is None or fy is None:
            raise InputError(f"{job.key}: the shapes differ and no .pid landmarks give a ground truth")
        px, py = read_pid(fx), read_pid(fy)
        if len(px) != len(py):
            raise InputError(f"{job.key}: the landmark schemes differ ({len(px)} and {len(py)} points)")
        if kind != "pid-half":
            raise InputError(f"{job.key}: across classes only --init pid-half is meaningful (half the landmarks initialise, half evaluate)")
        init_idx = np.arange(0, len(px), 2)
        eval_idx = np.arange(1, len(px), 2)
        return px[eval_idx], py[eval_idx], np.stack([px[init_idx], py[init_idx]], 1), "pid-half"
    points = ProtocolSamples.for_mesh(X, job.samples).points
    truth = points.copy()
    pairs = None
    if kind == "landmarks":
        lm = rng.choice(X.n_vertices, size=K, replace=False)
        pairs = np.stack([lm, lm], 1)
    return points, truth, pairs, "identity"


def run_pair(job: PairJob) -> dict:
    """Match one pair and evaluate it; returns a JSON-ready dict.

    Keys: ``key``, ``source``, ``target``, ``n_source``, ``n_target``,
    ``errors`` (per evaluated point), ``summary``, ``timings`` (seconds per
    phase), ``truth`` (identity or pid-half), ``params``, ``params_hash``;
    with restarts, ``restarts`` (each run's seed and pullback residual) and
    ``kept_run``.
    """
    from .geodesic import DistanceSolver
    from .mesh import read_mesh
    from .pipeline import match
    from .presets import PRESETS
    from dataclasses import replace

    t0 = time.perf_counter()
    ds = Dataset(Path(job.root))
    X = read_mesh(ds.mesh_path(job.source))
    Y = read_mesh(ds.mesh_path(job.target))
    rng = np.random.default_rng([job.seed, _stable(job.key)])
    points, truth, pairs, truth_kind = _ground_truth(job, ds, X, Y, rng)
    kind, _ = parse_init(job.init)
    timings: dict = {"read": time.perf_counter() - t0}
    runs: dict = {}
    if job.method == "pyfm-zoomout":
        if pairs is None:
            raise InputError("pyfm-zoomout needs landmarks: use --init landmarks:K or pid-half")
        t = time.perf_counter()
        p2p = pyfm_zoomout(X, Y, pairs, k=int(job.options.get("k", 200)))
        timings["match"] = time.perf_counter() - t
    else:
        overrides = dict(job.options)
        preset = PRESETS[job.preset]
        if "k" in overrides and "k_start" not in overrides:
            preset = preset.with_k(overrides.pop("k"))
        opts = replace(preset, seed=job.seed, **overrides)
        if job.method == "icp":
            opts = replace(opts, method="icp")
        t = time.perf_counter()
        import multiprocessing

        # in a --jobs/--dask worker the pairs already share the cores: no spectrum processes of its own
        res = match(X, Y, opts, landmarks=pairs, init="auto" if kind == "auto" else "landmarks", cache=job.cache,
                    parallel=multiprocessing.parent_process() is None, inverse=False)
        p2p = res.p2p_xy
        runs = {k: res.init_info[k] for k in ("restarts", "kept_run") if k in res.init_info}
        timings.update({k: v for k, v in res.timings.items() if k != "total"})
        timings["match"] = time.perf_counter() - t
    t = time.perf_counter()
    solver = DistanceSolver(Y.V, Y.F, job.geodesic)
    flipped = None
    if job.allow_symmetry:
        truth_flipped, how = _mirrored_truth(job, ds, Y, truth)
        timings["symmetry"] = time.perf_counter() - t
        t = time.perf_counter()
        err, flipped = errors_allowing_symmetry(Y, p2p, truth, truth_flipped, points, solver=solver)
    else:
        err = geodesic_errors(Y, p2p, truth, points, solver=solver)
    timings["evaluate"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    return {
        "key": job.key, "source": job.source, "target": job.target,
        "n_source": X.n_vertices, "n_target": Y.n_vertices,
        "truth": truth_kind, "errors": [round(float(e), 7) for e in err],
        "summary": summarise(err), "timings": timings,
        **({"flipped": flipped, "mirror": how} if flipped is not None else {}),
        **runs,
        "params": job.params(), "params_hash": job.params_hash(),
    }


def _mirrored_truth(job: PairJob, ds: Dataset, Y, truth: np.ndarray) -> tuple[np.ndarray, str]:
    """The truth's mirror image and where the symmetry came from.

    Landmark truth (pid-half) is mirrored by the class's ``.sym.info`` pairs;
    a dense truth by the target's own intrinsic symmetry, computed
    (:func:`~icskm_core.symmetry.symmetry_map`), since the datasets give no
    dense symmetry map.
    """
    kind, _ = parse_init(job.init)
    if kind == "pid-half":
        f_sym, f_pid = ds.landmark_file(job.target, ".sym.info"), ds.landmark_file(job.target, ".pid")
        if f_sym is None:
            raise InputError(f"{job.key}: --allow-symmetry with pid-half needs landmarks/<class>.sym.info")
        sym_pairs, _ = read_sym_info(f_sym)
        pid = read_pid(f_pid)
        perm = landmark_flip(len(pid), sym_pairs)
        where = {int(v): i for i, v in enumerate(pid)}
        return np.array([pid[perm[where[int(v)]]] for v in truth]), "sym.info"
    from .symmetry import symmetry_map

    sym = symmetry_map(Y, cache=job.cache, seed=job.seed)
    return sym.p2p[truth], "computed self-map"


def _pyfm_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pyfmaps")
    except PackageNotFoundError:
        return "absent"


def _stable(s: str) -> int:
    return int.from_bytes(hashlib.sha256(s.encode()).digest()[:4], "little")


def pyfm_zoomout(X, Y, pairs: np.ndarray, *, k: int = 200, k_init: int = 30, step: int = 5) -> np.ndarray:
    """pyFM's pipeline as a user would run it: WKS descriptors with the
    landmarks, a k_init functional map, ZoomOut to ``k``.  Returns p2p X -> Y.

    pyFM (PyPI ``pyfmaps``) is an optional dependency: ``pip install .[bench]``.
    """
    try:
        from pyFM.functional import FunctionalMapping
        from pyFM.mesh import TriMesh
    except ImportError:
        raise InputError("pyfm-zoomout needs pyFM: pip install 'icskm-studio[bench]' (PyPI pyfmaps)") from None
    # pyFM's p2p_21 maps mesh2 -> mesh1, so mesh1 = target, mesh2 = source
    m1, m2 = _pyfm_mesh(TriMesh, Y, k), _pyfm_mesh(TriMesh, X, k)
    model = FunctionalMapping(m1, m2)
    lm = np.stack([pairs[:, 1], pairs[:, 0]], 1)
    model.preprocess(n_descr=100, descr_type="WKS", landmarks=lm, subsample_step=5, k_process=k)
    model.fit(K=(k_init, k_init), w_descr=1e0, w_lap=1e-2, w_dcomm=1e-1, w_orient=0)
    nit = max(0, (k - k_init) // step)
    FM = model.zoomout_refine(nit=nit, step=step)
    return np.asarray(model.get_p2p(FM=FM), np.int64)


_PYFM_MESHES: dict = {}  # this process's pyFM meshes with their spectra, by content: a pair at several counts


def _pyfm_mesh(TriMesh, mesh, k: int):
    """A pyFM TriMesh of ``mesh`` with its Laplacian spectrum (k), computed once per process: pyFM's own
    eigensolve dominates a ZoomOut run (about 4 minutes a TOSCA pair on the 2-core VM), and the same pair
    is matched from 3, 5, 10, 20 and 50 landmarks (``benchmarks/landmark_counts.py``)."""
    import hashlib

    key = (hashlib.sha256(np.ascontiguousarray(mesh.V).tobytes() + np.ascontiguousarray(mesh.F).tobytes()).hexdigest(), k)
    if key not in _PYFM_MESHES:
        if len(_PYFM_MESHES) >= 4:
            _PYFM_MESHES.pop(next(iter(_PYFM_MESHES)))
        m = TriMesh(np.asarray(mesh.V), np.asarray(mesh.F), area_normalize=True, center=True)
        m.process(k)
        _PYFM_MESHES[key] = m
    return _PYFM_MESHES[key]


# ---------------------------------------------------------------- many pairs

def result_path(out_dir, job: PairJob) -> Path:
    return Path(out_dir) / "pairs" / f"{job.key}.json"


def load_done(out_dir, job: PairJob) -> dict | None:
    """A finished result of this job with the same parameters, or None."""
    p = result_path(out_dir, job)
    try:
        r = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    return r if r.get("params_hash") == job.params_hash() and len(r.get("errors", [])) else None


def run_bench(jobs: list[PairJob], out_dir, *, n_jobs: int = 1, dask_address: str | None = None) -> Iterator[dict]:
    """Run the jobs not done yet; yield every pair's result (done ones first).

    Each result is written to ``OUT/pairs/<src>_to_<tgt>.json`` atomically as
    it arrives, so an interrupted run loses only the pairs in flight.

    Parameters
    ----------
    n_jobs : int
        Local worker processes (each pinned to one BLAS thread when > 1).
    dask_address : str, optional
        Address of a running ``dask.distributed`` scheduler; the workers
        must see the dataset at the same path.
    """
    todo = []
    for j in jobs:
        r = load_done(out_dir, j)
        if r is None:
            todo.append(j)
        else:
            yield r
    if todo:
        log.info("%d pairs to run, %d already done", len(todo), len(jobs) - len(todo))
    for r in _execute(todo, n_jobs, dask_address):
        if "failed" not in r:  # a failed pair is not stored: a re-run tries it again
            atomic_write_text(result_path(out_dir, _job_of(r, todo)), json.dumps(r) + "\n")
        yield r


def _job_of(result: dict, jobs: list[PairJob]) -> PairJob:
    return next(j for j in jobs if j.key == result["key"])


def failed_result(job: PairJob, exc: BaseException) -> dict:
    """The row of a pair that could not be run: its key and the reason, in one line.

    A user error (an unreadable mesh, no ground truth) keeps its message; any
    other exception is named by its type too, and logged with its traceback.
    """
    if isinstance(exc, InputError):
        reason = str(exc)
    else:
        reason = f"{type(exc).__name__}: {exc}".strip().splitlines()[0]
        log.error("%s failed", job.key, exc_info=(type(exc), exc, exc.__traceback__))
    return {"key": job.key, "source": job.source, "target": job.target, "failed": reason,
            "params": job.params(), "params_hash": job.params_hash()}


def run_pair_safely(job: PairJob) -> dict:
    """:func:`run_pair`, with any failure returned as :func:`failed_result` (the workers run this)."""
    try:
        return run_pair(job)
    except Exception as exc:  # one pair's failure must not end a batch of hundreds; it becomes a row
        return failed_result(job, exc)


def _init_worker():
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover - threadpoolctl comes with scikit-learn / scipy stacks
        pass


def _execute(jobs: list[PairJob], n_jobs: int, dask_address: str | None) -> Iterable[dict]:
    if not jobs:
        return
    if dask_address:
        from distributed import Client, as_completed

        with Client(dask_address, timeout="20s") as client:
            futures = client.map(run_pair_safely, jobs, pure=False)
            job_of = dict(zip(futures, jobs))
            for fut in as_completed(futures):
                try:
                    yield fut.result()
                except Exception as exc:  # a worker lost, or the result could not travel back
                    yield failed_result(job_of[fut], exc)
        return
    if n_jobs <= 1:
        for j in jobs:
            yield run_pair_safely(j)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = mp.get_context("spawn")  # fork under BLAS threads is unsafe
    with ProcessPoolExecutor(n_jobs, mp_context=ctx, initializer=_init_worker) as pool:
        futs = {pool.submit(run_pair_safely, j): j for j in jobs}
        for f in as_completed(futs):
            try:
                yield f.result()
            except Exception as exc:  # the worker process died (out of memory, a crash in native code)
                yield failed_result(futs[f], exc)


# ---------------------------------------------------------------- published results

def published_errors(folder, pairs: Iterable[tuple[str, str]] | None = None, *, block: str = "Stats") -> dict[str, np.ndarray]:
    """Per-sample errors of the published ``BenchResult_*_<src>_to_<tgt>.txt`` files.

    Parameters
    ----------
    folder : path
        e.g. ``published/blended/tosca``.
    pairs : optional
        Restrict to these (src, tgt); default all files.
    block : "Stats" or "StatsWithFlip"
    """
    folder = Path(folder)
    out = {}
    wanted = None if pairs is None else {f"{s}_to_{t}" for s, t in pairs}
    for f in sorted(folder.glob("BenchResult_*_to_*.txt")):
        key = re.sub(r"^BenchResult_[^_]+_", "", f.stem)
        if wanted is not None and key not in wanted:
            continue
        errs = _parse_block(f.read_text(), block)
        if errs is not None:
            out[key] = errs
    return out


def _parse_block(text: str, block: str) -> np.ndarray | None:
    m = re.search(rf"^{block}:\s*$(.*?)(?=^\S|\Z)", text, flags=re.M | re.S)
    if not m:
        return None
    e = re.search(r"PerSampleErrors\s*\[([^\]]*)\]", m.group(1))
    if not e:
        return None
    return np.array([float(v) for v in e.group(1).split(",") if v.strip()])


# ---------------------------------------------------------------- outputs

def pooled(results: list[dict]) -> np.ndarray:
    return np.concatenate([np.asarray(r["errors"], float) for r in results]) if results else np.zeros(0)


def write_outputs(results: list[dict], out_dir, *, label: str, published: dict[str, np.ndarray] | None = None,
                  plot: bool = True) -> dict:
    """Write ``per_pair.csv``, ``curve.csv``, ``summary.json`` and ``curve.png``.

    Failed pairs (:func:`failed_result`) are rows of ``per_pair.csv`` with
    status ``failed`` and their reason, and are listed in the summary's
    ``failed``; the curve and the pooled figures count the others.
    Returns the summary.
    """
    out_dir = Path(out_dir)
    failed = sorted((r for r in results if "failed" in r), key=lambda r: r["key"])
    results = sorted((r for r in results if "failed" not in r), key=lambda r: r["key"])
    phases = sorted({k for r in results for k in r["timings"]})
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["source", "target", "status", "n_source", "n_target", "mean"] + [f"within_{t:g}" for t in THRESHOLDS]
               + [f"seconds_{p}" for p in phases] + ["reason"])
    for r in results:
        s = r["summary"]
        w.writerow([r["source"], r["target"], "ok", r["n_source"], r["n_target"], f"{s['mean']:.5f}"]
                   + [f"{s[f'within_{t:g}']:.2f}" for t in THRESHOLDS]
                   + [f"{r['timings'].get(p, 0.0):.2f}" for p in phases] + [""])
    for r in failed:
        w.writerow([r["source"], r["target"], "failed"] + [""] * (3 + len(THRESHOLDS) + len(phases)) + [r["failed"]])
    atomic_write_text(out_dir / "per_pair.csv", buf.getvalue())

    err = pooled(results)
    t, ours = cumulative_curve(err)
    curves = {label: ours}
    pub_summary = None
    if published:
        pe = np.concatenate(list(published.values()))
        curves["Blended (published)"] = cumulative_curve(pe)[1]
        pub_summary = summarise(pe) | {"pairs": len(published)}
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["error"] + list(curves))
    for i, ti in enumerate(t):
        w.writerow([f"{ti:.4f}"] + [f"{c[i]:.3f}" for c in curves.values()])
    atomic_write_text(out_dir / "curve.csv", buf.getvalue())

    summary = {
        "label": label,
        "pairs": len(results),
        "points": int(err.size),
        "pooled": summarise(err),
        "seconds_per_phase": {p: float(sum(r["timings"].get(p, 0.0) for r in results)) for p in phases},
        "vertices": {r["key"]: [r["n_source"], r["n_target"]] for r in results},
        "params": results[0]["params"] if results else {},
        "published_blended": pub_summary,
        "failed": [{"key": r["key"], "reason": r["failed"]} for r in failed],
    }
    if any("flipped" in r for r in results):
        summary["flipped_pairs"] = sorted(r["key"] for r in results if r.get("flipped"))
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=1) + "\n")
    if plot and results:
        plot_curves(t, curves, out_dir / "curve.png", title=f"{label}: {len(results)} pairs")
    return summary


def plot_curves(t: np.ndarray, curves: dict[str, np.ndarray], path, *, title: str = "") -> None:
    """Cumulative error curves in the style of the paper's Fig. 1 (PNG, atomic)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 3.8), dpi=120)
    ax = fig.add_subplot()
    for name, c in curves.items():
        ax.plot(t, c, lw=2 if "published" not in name else 1.5, ls="-" if "published" not in name else "--", label=name)
    ax.set_xlim(0, t[-1])
    ax.set_ylim(0, 100)
    ax.set_xlabel("geodesic error / sqrt(area)")
    ax.set_ylabel("% correspondences")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    from .io import atomic_write_bytes

    atomic_write_bytes(path, buf.getvalue())
