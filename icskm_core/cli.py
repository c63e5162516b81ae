"""The ``icskm`` command line.

``icskm match``, ``icskm eval``, ``icskm bench``, ``icskm symmetry``,
``icskm cache``.  User errors print one
line ``icskm: error: ...`` on stderr and exit with status 2; progress goes
to stderr unless ``--quiet``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from .errors import InputError
from .icskm import SAMPLING

log = logging.getLogger("icskm")

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2, like every other user error
        self.print_usage(sys.stderr)
        sys.stderr.write(f"icskm: error: {message}\n")
        raise SystemExit(EXIT_USAGE)


def _int_at_least(lo: int, what: str):
    def parse(s):
        try:
            v = int(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {s!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected a {what} integer, got {s!r}")
        return v

    return parse


_positive_int = _int_at_least(1, "positive")
_nonneg_int = _int_at_least(0, "non-negative")


def _nonneg_float(s):
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {s!r}") from None
    if not np.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {s!r}")
    return v


def _add_algorithm_args(p):
    from .presets import PRESETS, describe_presets

    g = p.add_argument_group("algorithm (defaults: the chosen --preset)")
    g.add_argument("--preset", choices=list(PRESETS), default="default", help=describe_presets())
    g.add_argument("--k", type=_positive_int, help="eigenfunctions (paper: 200)")
    g.add_argument("--iters", type=_positive_int, help="iterations (paper: 45)")
    g.add_argument("--samples", type=_positive_int, help="sample points per iteration (paper: 2000)")
    g.add_argument("--beta", type=_nonneg_float, help="off-diagonal penalty weight (paper: 0.1)")
    g.add_argument("--kernel", help="gps or heat:T (paper: gps)")
    g.add_argument("--method", choices=["icskm", "icp"], help="icskm, or the functional-map ICP baseline")
    g.add_argument("--k-start", type=_positive_int, help="coarse-to-fine: first k (omit for fixed k)")
    g.add_argument("--fixed-k", action="store_true", help="no coarse-to-fine schedule")
    g.add_argument("--orientation-filter", action="store_true", default=None, help="drop sample pairs whose triangles flip")
    g.add_argument("--sampling", choices=SAMPLING,
                   help="draw each iteration's samples uniformly over vertices (paper) or by vertex area")
    g.add_argument("--bidirectional", action="store_true", default=None,
                   help="half of each sample drawn on the target (constraints cover both shapes)")
    g.add_argument("--restarts", type=_positive_int,
                   help="runs of the iterations with seeds seed, seed+1, ...; the smoothest map is kept (default 1)")
    g.add_argument("--polish", type=_nonneg_int, help="iterations of bijective refinement of the final maps (0: none)")
    g.add_argument("--zoomout", action="store_true", default=None, dest="auto_zoomout",
                   help="after an automatic start, or a map given with --init FILE and --landmarks, ZoomOut from the "
                        "map kept is a candidate beside it (2 to 3 times slower; a landmark start always has it)")
    g.add_argument("--seed", type=int, help="random seed (default 0)")
    g.add_argument("--no-cache", action="store_true", help="do not read or write the cache (eigenpairs, the confidence's distance fields)")


def _options_from_args(a):
    from dataclasses import replace

    from .presets import PRESETS

    o = PRESETS[a.preset]
    changes = {}
    for name in ("k", "iters", "samples", "beta", "kernel", "method", "seed", "orientation_filter", "sampling", "bidirectional",
                 "restarts", "polish", "auto_zoomout"):
        v = getattr(a, name, None)
        if v is not None:
            changes[name] = v
    if changes.get("auto_zoomout"):
        changes["warm_zoomout"] = True  # --zoomout: the candidate after every kind of start
    try:
        if "k" in changes:
            o = o.with_k(changes.pop("k"))
        if a.k_start is not None:
            changes["k_start"] = a.k_start
        if a.fixed_k:
            changes["k_start"] = None
        return replace(o, **changes)
    except ValueError as exc:
        raise InputError(str(exc)) from None


class _Progress:
    """A one-line progress display on stderr."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.t0 = time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, ev):
        if not self.enabled:
            return
        from .icskm import IterationState

        if not isinstance(ev, IterationState):  # a preparation phase (name, detail, seconds)
            from .pipeline import OtherWayStep

            # the other way's iterations overwrite one line (a terminal) or are left out (a log)
            last = not isinstance(ev, OtherWayStep) or ev.iteration == ev.n_iterations
            self._line(f"{ev.name}: {ev.detail} ({ev.seconds:.1f}s)", final=last)
            return
        el = ev.elapsed
        eta = el / ev.iteration * (ev.n_iterations - ev.iteration)
        bar = "#" * int(20 * ev.iteration / ev.n_iterations)
        self._line(f"[{bar:<20}] iteration {ev.iteration}/{ev.n_iterations} k={ev.k} distortion {ev.distortion:.3e} "
                   f"elapsed {el:.1f}s ETA {eta:.1f}s", final=ev.is_last or not self.tty)

    def _line(self, text, final):
        if self.tty:
            sys.stderr.write("\r\x1b[2K" + text + ("\n" if final else ""))
        elif final:
            sys.stderr.write(text + "\n")
        sys.stderr.flush()


def _cmd_match(a) -> int:
    from .io import atomic_write_text, read_landmarks, read_map, write_map
    from .mesh import read_mesh
    from .pipeline import match
    from .validation import check_landmarks

    opts = _options_from_args(a)
    X = read_mesh(a.source)
    Y = read_mesh(a.target)
    pairs = None
    if a.landmarks:
        lmk = read_landmarks(a.landmarks)
        pairs = check_landmarks(lmk.pairs, X.n_vertices, Y.n_vertices, path=a.landmarks)
    init = a.init or ("landmarks" if pairs is not None else "auto")
    if init == "landmarks":
        if pairs is None:
            raise InputError("--init landmarks needs --landmarks FILE")
        check_landmarks(pairs, X.n_vertices, Y.n_vertices, minimum=3, path=a.landmarks)
    elif init != "auto":
        init = read_map(init, X.n_vertices, Y.n_vertices)
    res = match(X, Y, opts, landmarks=pairs, init=init, cache=not a.no_cache, progress=_Progress(not a.quiet),
                inverse=bool(a.inverse_out))
    write_map(a.output, res.p2p_xy)
    if a.inverse_out:
        write_map(a.inverse_out, res.p2p_yx)
    if a.report:
        rep = res.report()
        rep.update(source=a.source, target=a.target, n_source=X.n_vertices, n_target=Y.n_vertices)
        atomic_write_text(a.report, json.dumps(rep, indent=1, default=_json_default) + "\n")
    if not a.quiet:
        sys.stderr.write(f"wrote {a.output} ({X.n_vertices} entries) in {res.timings['total']:.1f}s\n")
    info = res.init_info.get("landmarks")
    for msg in (info or {}).get("messages", []):
        sys.stderr.write(f"icskm: warning: {a.landmarks}: {msg}\n")
    conf = res.confidence
    if conf is not None and (conf.low or not a.quiet):  # the last line; a low one even with --quiet
        sys.stderr.write(("icskm: warning: " if conf.low else "") + conf.line() + "\n")
    return 0


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)


def _cmd_eval(a) -> int:
    from .evaluate import THRESHOLDS, ProtocolSamples, errors_allowing_symmetry, geodesic_errors, summarise
    from .io import read_map, read_pid
    from .mesh import read_mesh

    X = read_mesh(a.source)
    Y = read_mesh(a.target)
    p2p = read_map(a.map, X.n_vertices, Y.n_vertices)
    if a.landmarks:
        px, py = read_pid(a.landmarks[0]), read_pid(a.landmarks[1])
        if len(px) != len(py):
            raise InputError(f"the landmark files list {len(px)} and {len(py)} points")
        from .validation import check_landmarks

        pairs = check_landmarks(np.stack([px, py], 1), X.n_vertices, Y.n_vertices, path=a.landmarks[0])
        points, truth = pairs[:, 0], pairs[:, 1]
    else:
        if a.gt:
            gt = read_map(a.gt, X.n_vertices, Y.n_vertices)
        elif X.n_vertices == Y.n_vertices:
            gt = np.arange(X.n_vertices)
        else:
            raise InputError("no ground truth: the meshes differ in vertex count; give --gt MAP or --landmarks PID_SRC PID_TGT")
        points = ProtocolSamples.for_mesh(X, a.samples).points
        truth = gt[points]
    if a.allow_symmetry:
        truth_flipped = _flipped_truth(a, Y, truth, pairs if a.landmarks else None)
        err, flipped = errors_allowing_symmetry(Y, p2p, truth, truth_flipped, points, method=a.geodesic)
    else:
        err, flipped = geodesic_errors(Y, p2p, truth, points, method=a.geodesic), None
    summary = summarise(err, THRESHOLDS)
    if flipped is not None:
        summary["flipped"] = flipped
    summary["geodesic"] = a.geodesic
    if a.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"points evaluated: {summary['n']}  ({a.geodesic} geodesics, error / sqrt(target area))")
        print(f"mean error: {summary['mean']:.4f}")
        if flipped is not None:
            print(f"symmetry allowed: {'the mirrored truth scored better' if flipped else 'the truth as given scored better'}")
        for t in THRESHOLDS:
            print(f"within {t:<5g}: {summary[f'within_{t:g}']:5.1f} %")
    return 0


def _cmd_bench(a) -> int:
    from . import bench as B

    ds = B.Dataset.open(a.data_dir)
    pairs = ds.pairs(a.pairs)
    B.parse_init(a.init)
    if a.method not in B.METHODS:
        raise InputError(f"--method must be one of {', '.join(B.METHODS)}")
    overrides = {}
    for name in ("k", "iters", "samples", "beta", "sampling", "restarts", "bidirectional"):
        v = getattr(a, name)
        if v is not None:
            overrides[name] = v
    jobs = [B.PairJob(str(ds.root.resolve()), s, t, method=a.method, init=a.init, preset=a.preset, options=overrides,
                      seed=a.seed, geodesic=a.geodesic, cache=not a.no_cache, allow_symmetry=a.allow_symmetry)
            for s, t in pairs]
    results = []
    n_failed = 0
    t0 = time.perf_counter()
    for r in B.run_bench(jobs, a.output, n_jobs=a.jobs, dask_address=a.dask):
        results.append(r)
        n_failed += "failed" in r
        if not a.quiet:
            n, el = len(results), time.perf_counter() - t0
            count = f"[{n}/{len(jobs)}{f', {n_failed} failed' if n_failed else ''}]"
            if "failed" in r:
                sys.stderr.write(f"{count} {r['key']}: FAILED: {r['failed']} (elapsed {el:.0f}s)\n")
            else:
                s = r["summary"]
                sys.stderr.write(f"{count} {r['key']}: {s['within_0.025']:.1f} / {s['within_0.05']:.1f} / "
                                 f"{s['within_0.1']:.1f} % within 0.025/0.05/0.1 ({r['timings']['total']:.0f}s; elapsed {el:.0f}s)\n")
    published = None
    pub_dir = Path(a.published) if a.published else ds.root.parent / "published" / "blended" / ds.root.name
    if pub_dir.is_dir():
        published = B.published_errors(pub_dir, pairs) or None
    # ICSKM's presets do not apply to the peer method
    label = a.label or (f"{a.method} ({a.init})" if a.method == "pyfm-zoomout" else f"{a.method} ({a.init}, preset {a.preset})")
    summary = B.write_outputs(results, a.output, label=label, published=published, plot=not a.no_plot)
    p = summary["pooled"]
    print(f"{label}: {summary['pairs']} pairs, {summary['points']} points, mean error {p['mean']:.4f}")
    print("  % within " + "  ".join(f"{t:g}: {p[f'within_{t:g}']:.1f}" for t in THRESHOLDS_CLI))
    if summary["published_blended"]:
        q = summary["published_blended"]
        print(f"  Blended (published, same {q['pairs']} pairs): " + "  ".join(f"{t:g}: {q[f'within_{t:g}']:.1f}" for t in THRESHOLDS_CLI))
    print(f"wrote {a.output}/per_pair.csv, curve.csv, summary.json" + ("" if a.no_plot else ", curve.png"))
    if n_failed:
        sys.stderr.write(f"icskm: {n_failed} of {len(jobs)} pairs failed (listed in per_pair.csv and summary.json)\n")
        if n_failed == len(jobs) or a.strict:
            return 1
    return 0


THRESHOLDS_CLI = (0.025, 0.05, 0.1, 0.15, 0.25)


def _cmd_symmetry(a) -> int:
    from dataclasses import replace

    from .io import atomic_write_text, write_map
    from .mesh import read_mesh
    from .symmetry import SYMMETRY_OPTIONS, SymmetryResult, symmetry_iter

    opts = SYMMETRY_OPTIONS
    changes = {n: getattr(a, n) for n in ("iters", "samples", "beta", "seed") if getattr(a, n) is not None}
    try:
        opts = replace(opts if a.k is None else opts.with_k(a.k), **changes)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    X = read_mesh(a.mesh)
    X.check_usable()
    progress = _Progress(not a.quiet)
    result = None
    for ev in symmetry_iter(X, opts, cache=not a.no_cache):
        if isinstance(ev, SymmetryResult):
            result = ev
        else:
            progress(ev)
    write_map(a.output, result.p2p)
    if a.axis_out:
        lines = ["# d(x, phi(x)) / sqrt(area) per vertex (twice the geodesic distance to the symmetry axis)"]
        lines += [f"{d:.6f}" for d in result.distance]
        atomic_write_text(a.axis_out, "\n".join(lines) + "\n")
    if a.report:
        rep = {"mesh": a.mesh, "n_vertices": X.n_vertices, "orientation": result.orientation,
               "axis_vertices": result.axis.tolist(), "sample_points": result.sample_points.tolist(),
               "sample_distance": result.sample_distance.tolist(), **result.info}
        atomic_write_text(a.report, json.dumps(rep, indent=1, default=_json_default) + "\n")
    if not a.quiet:
        sys.stderr.write(f"wrote {a.output}: orientation {result.orientation:+.2f} (-1 = reversing), "
                         f"{len(result.axis)} axis vertices, {result.info['timings']['total']:.1f}s\n")
    return 0


def _flipped_truth(a, Y, truth, pid_pairs):
    """Mirror image of the truth: a ``.sym.info`` file (with .pid landmarks)
    or a self-map of the target (e.g. from ``icskm symmetry``)."""
    from .io import read_map

    path = a.allow_symmetry
    if str(path).endswith(".sym.info"):
        from .bench import landmark_flip, read_sym_info

        if pid_pairs is None:
            raise InputError("a .sym.info file names landmarks: use it with --landmarks PID_SRC PID_TGT "
                             "(for dense ground truth give a self-map of the target, e.g. from 'icskm symmetry')", path)
        try:
            sym_pairs, _ = read_sym_info(path)
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read the symmetry file ({exc})", path) from None
        if len(sym_pairs) and sym_pairs.max() >= len(truth):
            raise InputError(f"names landmark {sym_pairs.max()} but the .pid files list {len(truth)}", path)
        return truth[landmark_flip(len(truth), sym_pairs)]
    sym = read_map(path, Y.n_vertices, Y.n_vertices)
    return sym[truth]


def _cmd_texture(a) -> int:
    """The target with the source's texture carried through a map: OBJ + MTL + PNG, or a coloured PLY."""
    from scipy.spatial import cKDTree

    from . import texture as T
    from .io import read_map
    from .mesh import read_mesh

    X, Y = read_mesh(a.source), read_mesh(a.target)
    p2p_xy = read_map(a.map, X.n_vertices, Y.n_vertices)
    if a.inverse:
        p2p_yx = read_map(a.inverse, Y.n_vertices, X.n_vertices)
    else:  # each target vertex takes the source vertex whose image lies nearest it
        p2p_yx = cKDTree(np.asarray(Y.V)[p2p_xy]).query(np.asarray(Y.V))[1]
    try:
        uv_x = T.project_uv(X.V, a.uv, uv=X.uv)
    except ValueError as exc:
        raise InputError(str(exc), a.source) from None
    img = T.image(a.image)
    uv_y = T.pull_back(uv_x, p2p_yx)
    out = a.output
    if str(out).lower().endswith(".ply"):
        T.write_colour_ply(out, Y.V, Y.F, T.sample(img, uv_y))
        written = [out]
    else:
        corners = T.corner_uv(uv_y, Y.F, a.uv in T.PERIODIC)
        written = T.write_textured_obj(out, Y.V, Y.F, corners, img, normals=Y.vertex_normals)
        log.info("torn checker cells on the target: %.1f %% of its triangles", 100 * T.broken_cells(corners))
    print("wrote " + ", ".join(str(w) for w in written))
    return 0


def _cmd_cache(a) -> int:
    from . import cache

    if a.action == "clear":
        n = cache.clear()
        print(f"removed {n} cached files (spectra, distance fields) from {cache.cache_dir()}")
    else:
        d = cache.cache_dir()
        files = list(d.glob("*.npz")) if d.exists() else []
        fields = sum(f.name.startswith("fields-") for f in files)
        print(f"{d}: {len(files) - fields} spectra, {fields} distance fields, "
              f"{sum(f.stat().st_size for f in files) / 2**20:.1f} MiB")
    return 0


def _add_match(sub) -> None:
    """icskm match"""
    m = sub.add_parser("match", help="compute a dense map from SRC to TGT")
    m.add_argument("source", metavar="SRC")
    m.add_argument("target", metavar="TGT")
    m.add_argument("-o", "--output", required=True, metavar="MAP", help="map file: one target vertex per source vertex")
    m.add_argument("--landmarks", metavar="FILE", help="landmark pairs: text 'i j' lines or the studio's JSON")
    m.add_argument("--init", metavar="auto|landmarks|FILE", help="initial map: auto, landmarks, or a map FILE to start from (default: landmarks if given, else auto)")
    m.add_argument("--inverse-out", metavar="MAP_YX", help="also write the target -> source map")
    m.add_argument("--report", metavar="JSON", help="write timings, per-iteration energy and parameters")
    m.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    _add_algorithm_args(m)
    m.set_defaults(func=_cmd_match)


def _add_eval(sub) -> None:
    """icskm eval"""
    e = sub.add_parser("eval", help="geodesic error of a map (Princeton protocol)")
    e.add_argument("source", metavar="SRC")
    e.add_argument("target", metavar="TGT")
    e.add_argument("map", metavar="MAP")
    g = e.add_mutually_exclusive_group()
    g.add_argument("--gt", metavar="MAP", help="ground-truth map (default: identity when vertex counts agree)")
    g.add_argument("--landmarks", nargs=2, metavar=("PID_SRC", "PID_TGT"), help="sparse ground truth from .pid files")
    e.add_argument("--allow-symmetry", metavar="SYM", help="also accept the mirrored truth (chosen once): a .sym.info file "
                   "(with --landmarks) or a self-map of the target")
    e.add_argument("--samples", type=_positive_int, default=1024, help="evenly spread source samples (default 1024)")
    e.add_argument("--geodesic", choices=["heat", "exact"], default="heat", help="distance method (default heat)")
    e.add_argument("--json", action="store_true", help="print the summary as JSON")
    e.set_defaults(func=_cmd_eval)


def _add_symmetry(sub) -> None:
    """icskm symmetry"""
    y = sub.add_parser("symmetry", help="intrinsic reflective symmetry: an orientation-reversing self-map")
    y.add_argument("mesh", metavar="MESH")
    y.add_argument("-o", "--output", required=True, metavar="MAP", help="self-map file (as for match)")
    y.add_argument("--axis-out", metavar="FILE", help="per-vertex distance d(x, phi(x)) / sqrt(area); ~0 on the axis")
    y.add_argument("--report", metavar="JSON", help="candidates, timings, axis vertices, sample distances")
    y.add_argument("--k", type=_positive_int, help="eigenfunctions (default 100)")
    y.add_argument("--iters", type=_positive_int, help="refinement iterations (default 30)")
    y.add_argument("--samples", type=_positive_int)
    y.add_argument("--beta", type=_nonneg_float)
    y.add_argument("--seed", type=int)
    y.add_argument("--no-cache", action="store_true")
    y.add_argument("-q", "--quiet", action="store_true")
    y.set_defaults(func=_cmd_symmetry)


def _add_bench(sub) -> None:
    """icskm bench"""
    from .presets import PRESETS

    b = sub.add_parser("bench", help="the Princeton protocol over a dataset folder")
    b.add_argument("data_dir", metavar="DATA_DIR", help="folder with meshes/, landmarks/, pairs.txt")
    b.add_argument("-o", "--output", required=True, metavar="OUT_DIR", help="results folder (re-runs skip pairs done)")
    b.add_argument("--pairs", metavar="FILE", help="pairs file (default DATA_DIR/pairs.txt)")
    b.add_argument("--init", default="auto", help="auto, landmarks:K (K random ground-truth pairs) or pid-half (default auto)")
    b.add_argument("--method", default="icskm", help="icskm, icp or pyfm-zoomout (default icskm)")
    b.add_argument("--preset", default="default", choices=list(PRESETS), help="parameter preset for icskm/icp (default 'default')")
    b.add_argument("--k", type=_positive_int)
    b.add_argument("--iters", type=_positive_int)
    b.add_argument("--samples", type=_positive_int)
    b.add_argument("--beta", type=_nonneg_float)
    b.add_argument("--sampling", choices=SAMPLING, help="how each iteration draws its samples (default: the preset's)")
    b.add_argument("--bidirectional", action="store_true", default=None,
                   help="half of each sample drawn on the target (default: the preset's)")
    b.add_argument("--restarts", type=_positive_int, help="runs of the iterations per pair, the smoothest kept "
                                                         "(default: the preset's)")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--geodesic", choices=["heat", "exact"], default="heat")
    b.add_argument("--allow-symmetry", action="store_true",
                   help="also accept the mirrored truth, chosen once per pair (.sym.info for pid-half; "
                        "otherwise the target's computed intrinsic symmetry)")
    b.add_argument("--jobs", type=_positive_int, default=1, help="parallel local processes")
    b.add_argument("--strict", action="store_true",
                   help="exit 1 when any pair failed (default: only when every pair failed; failed pairs are rows "
                        "of per_pair.csv and listed in summary.json either way)")
    b.add_argument("--dask", metavar="ADDRESS", help="submit pairs to this dask.distributed scheduler")
    b.add_argument("--published", metavar="DIR", help="published BenchResult files (default DATA_DIR/../published/blended/NAME)")
    b.add_argument("--label", help="name of our curve in the plot")
    b.add_argument("--no-plot", action="store_true")
    b.add_argument("--no-cache", action="store_true")
    b.add_argument("-q", "--quiet", action="store_true")
    b.set_defaults(func=_cmd_bench)


def _add_texture(sub) -> None:
    """icskm texture"""
    t = sub.add_parser("texture", help="carry an image texture from SRC to TGT through a map (OBJ + MTL + PNG, or PLY)")
    t.add_argument("source", metavar="SRC")
    t.add_argument("target", metavar="TGT")
    t.add_argument("map", metavar="MAP", help="the map SRC -> TGT (as `icskm match -o` writes it)")
    t.add_argument("--inverse", metavar="MAP_YX", help="the map TGT -> SRC (`--inverse-out`); default: from MAP")
    t.add_argument("--image", default="checker", help="checker, uvgrid, or a PNG/JPG file (default checker)")
    from .texture import PROJECTIONS

    t.add_argument("--uv", choices=PROJECTIONS, default="cylinder",
                   help="texture coordinates on SRC: the file's (OBJ vt), a front view, cylindrical or spherical")
    t.add_argument("-o", "--output", required=True, metavar="OUT", help="OUT.obj (+ OUT.mtl, OUT.png) or OUT.ply")
    t.set_defaults(func=_cmd_texture)


def _add_cache(sub) -> None:
    """icskm cache"""
    c = sub.add_parser("cache", help="show or clear the eigenpair cache")
    c.add_argument("action", choices=["info", "clear"], nargs="?", default="info")
    c.set_defaults(func=_cmd_cache)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="icskm", description="Iterative Closest Spectral Kernel Maps: dense correspondence between triangle meshes.")
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv for debug)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_add_match, _add_eval, _add_symmetry, _add_bench, _add_texture, _add_cache):
        add(sub)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    a = parser.parse_args(argv)
    level = logging.WARNING - 10 * min(a.verbose, 2)
    logging.basicConfig(level=level, format="icskm: %(levelname)s: %(message)s")
    try:
        return a.func(a)
    except InputError as exc:
        sys.stderr.write(f"icskm: error: {exc}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write("icskm: interrupted\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
