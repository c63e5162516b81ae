"""Initial maps: from landmarks (a functional map fitted to landmark descriptors), automatic (eigenfunction signs)."""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass, replace

import numpy as np

from .orientation import CONFIDENT, OrientationProbe

log = logging.getLogger(__name__)

__all__ = ["landmark_fmap", "automatic_start", "Start", "CONFIDENT", "DISTINCT"]

#: two candidate maps are distinct when the median distance between their images exceeds this (sqrt(area) units)
DISTINCT = 0.1
#: the careful probe (:meth:`_Prober.careful`): eigenfunctions reached and iterations
CAREFUL_K, CAREFUL_ITERS = 50, 10



def landmark_fmap(mesh_x, mesh_y, spec_x, spec_y, pairs: np.ndarray, *, k0: int = 20, beta: float = 0.1,
                  scales: tuple = (0.05, 0.1, 0.2, 0.4), distances: tuple | None = None,
                  extra: tuple | None = None) -> np.ndarray:
    """A functional map (k0, k0) from landmarks, for ``iterate(C_init=)``.

    Each landmark gives descriptor functions ``exp(-d^2 / 2 s^2)`` of the
    geodesic distance ``d`` to it (``d`` in units of sqrt(area), one per
    scale ``s``) on both shapes; C is fitted to carry the target's
    descriptors to the source's, with the eigenvalue-commutativity penalty
    ``(l_y,i - l_x,j)^2`` (weight ``beta``) that keeps it near-diagonal where
    the descriptors say little.  Coarse and smooth where a trilateration
    (each vertex to the target vertex with the nearest landmark distances) is
    sharp and brittle; the pipeline starts from it (the 5-landmark rows of ``BENCHMARKS.md``).  ``distances``: the
    landmarks' distance fields ``(D_x, D_y)`` when already computed
    (:class:`~icskm_core.anchors.Anchors`).  ``extra``: more descriptors ``(F_x, F_y)`` (n_x, q) and (n_y, q) fitted
    beside them (the WKS of the descriptor-map candidate, :data:`~icskm_core.pipeline.FIT_KIND`).
    """
    from .icskm import solve_C

    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if len(pairs) < 3:
        raise ValueError(f"landmark initialisation needs at least 3 pairs, got {len(pairs)}")
    k0 = min(k0, spec_x.k, spec_y.k)
    if distances is None:
        from .anchors import landmark_anchors

        a = landmark_anchors(mesh_x, mesh_y, pairs)
        distances = (a.D_x, a.D_y)
    Dx, Dy = distances
    Fx = np.concatenate([np.exp(-Dx**2 / (2 * s * s)) for s in scales], 1)
    Fy = np.concatenate([np.exp(-Dy**2 / (2 * s * s)) for s in scales], 1)
    if extra is not None:
        Fx, Fy = np.concatenate([Fx, extra[0]], 1), np.concatenate([Fy, extra[1]], 1)
    A = spec_x.evecs[:, :k0].T @ (spec_x.mass[:, None] * Fx)  # (k0, q) descriptor coefficients on X
    B = spec_y.evecs[:, :k0].T @ (spec_y.mass[:, None] * Fy)
    scale = np.linalg.norm(B, axis=0) + 1e-12  # every descriptor weighs alike
    A, B = A / scale, B / scale
    lx, ly = spec_x.evals[:k0], spec_y.evals[:k0]
    W2 = (ly[:, None] - lx[None, :]) ** 2 / max(float(lx[-1]), 1e-12) ** 2
    # the pulled-back descriptors' coefficients are C^T B: solve B^T C ~ A^T column by column
    return solve_C(B @ B.T, B @ A.T, W2, beta)


def near_degenerate_pairs(evals_x: np.ndarray, evals_y: np.ndarray, tol: float = 0.12) -> list[int]:
    """Indices i >= 1 where eigenvalues i and i+1 lie within ``tol`` (relative) on either shape."""
    out = []
    for i in range(1, min(len(evals_x), len(evals_y)) - 1):
        gx = (evals_x[i + 1] - evals_x[i]) / max(evals_x[i], 1e-12)
        gy = (evals_y[i + 1] - evals_y[i]) / max(evals_y[i], 1e-12)
        if min(gx, gy) < tol:
            out.append(i)
    return out


def _block_options() -> list[np.ndarray]:
    """Rotations and reflections of the plane at multiples of 45 degrees (16 matrices)."""
    out = []
    for m in range(8):
        c, s = np.cos(m * np.pi / 4), np.sin(m * np.pi / 4)
        out.append(np.array([[c, -s], [s, c]]))
        out.append(np.array([[c, s], [s, -c]]))
    return out


def _select(results: list[dict], slack: float, confident: float) -> dict:
    """The lowest-distortion candidate among those that clearly preserve orientation
    (score >= ``confident``); without any, the best orientation among those within
    ``slack`` x the lowest distortion.

    Orientation comes first because a mirror image can fit the kernels as well
    as (or, after a short probe, better than) the true map.
    """
    sure = [r for r in results if r["orientation"] >= confident]
    if sure:
        return min(sure, key=lambda r: r["distortion"])
    d_min = min(r["distortion"] for r in results)
    pool = [r for r in results if r["distortion"] <= slack * d_min + 1e-12]
    return max(pool, key=lambda r: (r["orientation"], -r["distortion"]))


@dataclass(frozen=True)
class Start:
    """Where the iterations start: a functional map ``C`` (k0, k0) or a dense map ``p2p`` (n_x,).

    ``alternatives`` are the runner-up starts of an automatic initialisation
    (distinct maps that also preserve orientation and fit nearly as well),
    best first: restarts begin from them (see
    :func:`~icskm_core.pipeline.match_iter`).
    """

    C: np.ndarray | None = None
    p2p: np.ndarray | None = None
    alternatives: tuple = ()
    kind: str = ""  # where it came from ("signs", "block i,j", "mirror turned", "landmarks", "map"), for the logs

    def runs(self, n: int) -> list["Start"]:
        """The starts of ``n`` runs: this one, then its alternatives, then this one again."""
        firsts = [replace(self, alternatives=())] + list(self.alternatives)
        return [firsts[r] if r < len(firsts) else firsts[0] for r in range(n)]

    def dense(self, spec_x, spec_y) -> np.ndarray:
        """The start as a dense map X -> Y."""
        from .icskm import map_from_C

        return self.p2p if self.p2p is not None else map_from_C(self.C, spec_x.evecs, spec_y.evecs, method="ivf")


def _alternatives(results: list[dict], best: dict, mesh_y, spec_x, spec_y, T: np.ndarray, rows: np.ndarray,
                  slack: float, confident: float, *, distinct: float = DISTINCT, most: int = 3) -> tuple:
    """Runner-up starts: orientation-preserving candidates within ``slack`` x the
    chosen one's distortion whose maps differ from it and from each other
    (median distance of the images of ``rows`` above ``distinct`` x sqrt(area)).

    A short probe ranks a map turned front to back (SCAPE's humans: a map that
    keeps orientation but swaps belly and back) close to, or above, the true
    one; the full iterations and the pullback residual tell them apart.
    """
    from .icskm import map_from_C

    Phi_y = spec_y.evecs[T]
    scale = distinct * np.sqrt(mesh_y.area)

    def images(r):
        return mesh_y.V[T[map_from_C(r["C"], spec_x.evecs, Phi_y, rows=rows)]]

    kept = [images(best)]
    out = []
    pool = [r for r in results if r is not best and r["orientation"] >= confident
            and r["distortion"] <= slack * best["distortion"] + 1e-12]
    for r in sorted(pool, key=lambda r: r["distortion"]):
        if len(out) >= most:
            break
        im = images(r)
        if all(np.median(np.linalg.norm(im - other, axis=1)) > scale for other in kept):
            kept.append(im)
            out.append(Start(C=np.array(r["C"]), kind=r["label"]))
    return tuple(out)


def automatic_start(mesh_x, mesh_y, spec_x, spec_y, *, k0: int = 6, k_probe: int = 30, probe_iters: int = 10, seed: int = 0,
                    distortion_slack: float = 1.5, confident: float = CONFIDENT, n_finalists: int = 4, screen_points: int = 2000,
                    probe_points: int = 12000, extend: int = 4, isometry=None, probe=None,
                    descriptors=None, careful: bool = True) -> tuple[Start, dict]:
    """Initial map with no landmarks.

    1. *Screen* every sign pattern of the first ``k0`` eigenfunctions (2^k0
       diagonal C's; value distributions are too weak a cue to fix any sign)
       with a cheap ICP probe against ``screen_points`` random target
       vertices.
    2. *Grow* the ``n_finalists`` best fits by the signs of ``extend`` more
       eigenfunctions (2^extend patterns each), screened alike: a shape's
       first left-right antisymmetric function may lie beyond the first
       ``k0`` (TOSCA's gorillas: the ninth or tenth), and without it no
       pattern can be told from its mirror image.
    3. The ``n_finalists`` best of all screened (orientation first, see
       :func:`_select`) and the ``n_finalists`` best-fitting grown patterns
       get a full probe: coarse-to-fine ICP to ``k_probe`` against
       ``probe_points`` random target vertices, starting at the pattern's
       size.
    4. If no finalist clearly preserves orientation, near-degenerate
       eigenvalue pairs may have mixed their eigenfunctions by a rotation no
       sign pattern expresses: their 2 x 2 blocks are tried at multiples of
       45 degrees.
    5. Mirror-image finalists that fit nearly as well are turned around by the
       target's coarse symmetry (:meth:`_Prober.turn_mirrors`) and join the
       runner-up starts (``Start.alternatives``), never the chosen start.
    6. The best-fitting mirror-image finalist's sign pattern is probed again,
       carefully (:meth:`_Prober.careful_mirror`): a body whose torso the
       short probes twist front to back reads as a mirror image although its
       signs are the true map's.  If the careful probe keeps orientation, moves
       away from the chosen start and keeps the multiscale descriptors better
       than the chosen start probed alike, it becomes the first runner-up start.

    Orientation (:class:`OrientationProbe`) separates a map from its mirror image on intrinsically
    symmetric shapes; the kernel distortion ranks the orientation-preserving candidates, or, given
    ``isometry`` (an :class:`~icskm_core.confidence.IsometryProbe`), the share of geodesic distances
    each candidate's map keeps (a human turned front to back can fit a short probe's kernels as well
    as the true map, but it tears distances).

    ``descriptors``: a callable returning ``(D_x, D_y, rows)``, the shapes' WKS
    (:func:`~icskm_core.descriptors.wks`) and the source vertices to compare them at (the pipeline's, so
    that the init and the runs' ranking read the same cue); computed here when needed if None.  ``careful``:
    step 6 (off for a caller that drops the runner-up starts).

    Returns ``(start, info)``: the chosen candidate's functional map (no dense map is built: the
    iterations need the images of their first sample only), or a dense map when the mirror image was
    turned around; per-candidate scores and the chosen signs.
    """
    from .icskm import map_from_C

    probe = probe or OrientationProbe(mesh_x, seed=seed)  # a caller's probe built alike (the pipeline's) is reused
    k0 = min(k0, spec_x.k - 1, spec_y.k - 1)
    pr = _Prober(mesh_x, mesh_y, spec_x, spec_y, probe, k0=k0, k_probe=k_probe, probe_iters=probe_iters, seed=seed,
                 screen_points=screen_points, probe_points=probe_points, confident=confident)
    screened, finalists = pr.screen(n_finalists, extend)
    results = [pr.try_C(r["C0"], "signs") for r in finalists]

    def kept(r):  # the share of distances the candidate's map keeps (its images among the probe's target subset)
        if "isometry" not in r:
            r["isometry"] = isometry.kept_at(pr.T_probe[map_from_C(r["C"], spec_x.evecs, spec_y.evecs[pr.T_probe],
                                                                   rows=isometry.rows)])
        return r["isometry"]

    def select(cands):
        if isometry is None:
            return _select(cands, distortion_slack, confident)
        sure = [r for r in cands if r["orientation"] >= confident]
        return max(sure, key=kept) if sure else _select(cands, distortion_slack, confident)

    best = select(results)
    if best["orientation"] < confident:
        n0 = len(results)
        pairs = pr.rotations(results)
        log.info("automatic init: no confident candidate (orientation %.2f); tried %d eigenspace rotations of pairs %s",
                 best["orientation"], len(results) - n0, pairs)
        best = select(results)
    turned_around = pr.turn_mirrors(results, best, distortion_slack)  # runner-up starts only: the runs decide
    alternatives = _alternatives(results, best, mesh_y, spec_x, spec_y, pr.T_probe, probe.rows, distortion_slack,
                                 confident)
    unmirrored, careful_info = (pr.careful_mirror(results, best, distortion_slack, descriptors) if careful
                                else (None, {"probed": False}))
    if unmirrored is not None:  # first: the runs' budget may not reach the last runner-up
        alternatives = (Start(C=np.array(unmirrored["C"]), kind=unmirrored["label"]),) + alternatives
    start = Start(C=np.array(best["C"]), kind=best["label"], alternatives=alternatives)
    turned = _mirror_turn(results, best, mesh_y, spec_x, spec_y, probe, seed, confident, distortion_slack)
    if turned is not None:
        start, best = turned
    info = {"screened": len(screened), "mirrored_by_target_symmetry": turned is not None,
            "mirrors_turned_around": turned_around, "alternatives": len(start.alternatives),
            "alternative_kinds": [a.kind for a in start.alternatives], "careful_mirror": careful_info,
            "candidates": [{"signs": r["signs"].tolist(), "kind": r["label"], "orientation": r["orientation"],
                            "distortion": r["distortion"], **({"isometry": r["isometry"]} if "isometry" in r else {})}
                           for r in results],
            "chosen": best["signs"].tolist()}
    log.info("automatic init: %d patterns screened, %d probed; chosen %s, orientation %.2f distortion %.3g",
             len(screened), len(results), best["label"], best["orientation"], best["distortion"])
    return start, info


class _Prober:
    """Short ICP probes of candidate functional maps against random subsets of the target
    (:func:`automatic_start`'s steps 1-4)."""

    def __init__(self, mesh_x, mesh_y, spec_x, spec_y, probe, *, k0, k_probe, probe_iters, seed, screen_points,
                 probe_points, confident):
        from .icskm import Options

        self.mesh_x, self.mesh_y, self.spec_x, self.spec_y, self.probe, self.k0 = mesh_x, mesh_y, spec_x, spec_y, probe, k0
        self.confident, self.seed = confident, seed
        rng = np.random.default_rng(seed)
        self.quick_probe = OrientationProbe(mesh_x, n_centres=100, per_centre=16, seed=seed)  # for the screening
        self.kp = kp = min(k_probe, spec_x.k, spec_y.k)
        self.full_opts = Options(k=kp, iters=probe_iters, samples=1000, k_start=min(k0 + 1, kp), beta=0.1, method="icp",
                                 seed=seed)
        self.screen_opts = Options(k=min(20, kp), iters=6, samples=500, k_start=min(k0 + 1, kp, 20), beta=0.1,
                                   method="icp", seed=seed)
        n_y = mesh_y.n_vertices
        self.T_screen = np.sort(rng.choice(n_y, size=min(screen_points, n_y), replace=False))
        self.T_probe = np.sort(rng.choice(n_y, size=min(probe_points, n_y), replace=False))

    def try_C(self, C0, label, screen=False) -> dict:
        from .icskm import iterate

        # both stages search a random subset of the target: a probe needs the map's shape, not its last vertex
        T = self.T_screen if screen else self.T_probe
        Phi_y = self.spec_y.evecs[T]
        last = None
        opts = (self.screen_opts if screen else self.full_opts).starting_at(len(C0))  # a grown pattern keeps its signs
        for last in iterate(self.spec_x.evecs, Phi_y, self.spec_x.evals, self.spec_y.evals, None, opts, C_init=C0):
            pass
        return self._scored(last, C0, label, self.quick_probe if screen else self.probe, T, Phi_y)

    def _scored(self, last, C0, label, probe, T, Phi_y) -> dict:
        """A probe's candidate: its last state's map scored for orientation at ``probe``'s rows (images among ``T``)."""
        from .icskm import map_from_C

        image = T[map_from_C(last.C, self.spec_x.evecs, Phi_y, rows=probe.rows)]
        return {"signs": np.diag(C0).copy(), "label": label, "orientation": probe.score(self.mesh_y, image),
                "distortion": last.distortion, "C": last.C, "C0": C0, "image": image}

    def _rank(self, cands):
        return sorted(cands, key=lambda r: (r["orientation"] < self.confident, r["distortion"]))

    def screen(self, n_finalists: int, extend: int):
        """Steps 1-2: every sign pattern of the first k0 functions screened, the best fits grown by ``extend``
        more signs; returns (every screened candidate, the finalists for the full probe)."""
        k0, spec_x, spec_y = self.k0, self.spec_x, self.spec_y
        screened = [self.try_C(np.diag(np.r_[1.0, d]), "signs", screen=True)
                    for d in itertools.product((1.0, -1.0), repeat=k0)]
        finalists = self._rank(screened)[:n_finalists]
        k1 = min(k0 + extend, spec_x.k - 1, spec_y.k - 1, self.kp - 1)
        if k1 > k0:
            # Some shapes (TOSCA's gorillas) have no left-right antisymmetric function among the first k0, so
            # orientation cannot rank their patterns yet: the best fits grow by k1 - k0 more signs, screened alike.
            grown = [self.try_C(np.diag(np.r_[r["signs"], d]), "signs", screen=True)
                     for r in sorted(screened, key=lambda r: r["distortion"])[:n_finalists]
                     for d in itertools.product((1.0, -1.0), repeat=k1 - k0)]
            screened = screened + grown
            finalists = self._rank(screened)[:n_finalists]
            # a short screen is too coarse to tell their orientation: the grown patterns that fit best
            # get the full probe too, whatever their screened orientation
            seen = {r["signs"].tobytes() for r in finalists}
            finalists += [r for r in sorted(grown, key=lambda r: r["distortion"])
                          if r["signs"].tobytes() not in seen][:n_finalists]
        return screened, finalists

    def turn_mirrors(self, results: list, best: dict, slack: float) -> int:
        """Mirror images turned around by the target's own symmetry, appended to ``results``; returns how many.

        A mirror image of the map wanted fits the kernels as well as the map itself, so a mirror-image
        candidate that fits within ``slack`` x the chosen one's distortion may be the wanted map's mirror
        while the chosen one is something else (SCAPE's mesh027 -> mesh005: the only orientation-preserving
        finalist was the body turned front to back; the right map was among the mirror images).  The target's
        symmetry ``S`` (:func:`~icskm_core.symmetry.coarse_symmetry`) composed with each distinct mirror image
        ``M`` (``C_S C_M``: ``S o M``) keeps orientation, and is probed like any other candidate.

        The caller offers them as runner-up starts only: a turned-around candidate can fit the probe better
        than the chosen one and still end worse after the full runs (TOSCA cat8 -> cat7: 82.4 against 93.8 %
        within 0.05), so the runs and :func:`~icskm_core.pipeline.keep_run` choose.
        """
        from .symmetry import coarse_symmetry

        mirrors = [r for r in results if r["orientation"] <= -self.confident
                   and r["distortion"] <= slack * best["distortion"] + 1e-12]
        if not mirrors:
            return 0
        C_s = coarse_symmetry(self.mesh_y, self.spec_y, seed=self.seed)
        if C_s is None:
            return 0
        Vy, scale = np.asarray(self.mesh_y.V), DISTINCT * np.sqrt(self.mesh_y.area)
        seen, n = [], 0
        for m in sorted(mirrors, key=lambda r: r["distortion"]):
            if any(np.median(np.linalg.norm(Vy[m["image"]] - Vy[o], axis=1)) <= scale for o in seen):
                continue  # a copy of a mirror image already turned
            seen.append(m["image"])
            k = min(len(C_s), len(m["C"]))
            results.append(self.try_C(C_s[:k, :k] @ np.asarray(m["C"])[:k, :k], "mirror turned"))
            n += 1
        log.info("automatic init: %d mirror image(s) turned around by the target's symmetry: orientation %s",
                 n, [round(r["orientation"], 2) for r in results[-n:]])
        return n

    def careful(self, C0, label) -> dict:
        """A short careful probe from the sign pattern ``C0``: the runs' kernels (``default``'s settings),
        the sample's images searched among every target vertex (an inverted file), and the orientation filter
        (:func:`~icskm_core.icskm.orientation_ok`), to ``CAREFUL_K`` eigenfunctions in ``CAREFUL_ITERS``
        iterations.  Scored like :meth:`try_C`'s full probe.

        The screening and the full probe search random subsets of the target, where a triangle's corners
        land too far apart for its orientation to be read; between a body's front and back the kernels of
        the first few dozen eigenfunctions barely differ, so those probes can settle on a map whose torso is
        turned front to back while its limbs are right (SCAPE mesh021 -> mesh026: from the true map's own
        signs, 37 % within 0.05 and orientation -0.7; carefully, 95 % and +0.96).
        """
        from .icskm import Options, iterate

        C0 = np.asarray(C0)
        k = min(CAREFUL_K, self.spec_x.k, self.spec_y.k)
        opts = Options(k=k, iters=CAREFUL_ITERS, samples=2000, k_start=min(len(C0), k), beta=1.0, method="icskm",
                       sampling="area", orientation_filter=True, nn_points=None, dense_nn="ivf", seed=self.seed)
        last = None
        for last in iterate(self.spec_x.evecs, self.spec_y.evecs, self.spec_x.evals, self.spec_y.evals, None, opts,
                            C_init=C0[:k, :k], F_x=self.mesh_x.F, V_y=self.mesh_y.V, N_y=self.mesh_y.vertex_normals,
                            mass_x=self.spec_x.mass):
            pass
        return self._scored(last, C0, label, self.probe, self.T_probe, self.spec_y.evecs[self.T_probe])

    def careful_mirror(self, results: list, best: dict, slack: float, descriptors) -> tuple[dict | None, dict]:
        """Step 6: ``(candidate or None, what was found)``.

        The best-fitting mirror-image finalist (within ``slack`` x the chosen one's distortion) gets a careful
        probe (:meth:`careful`).  Most of the time it stays a mirror image and nothing changes.  When it comes
        out keeping orientation and away from the chosen start (median distance of their images above
        ``DISTINCT``), the two are a body and the same body turned front to back, and which is which cannot
        be read from the kernels (the turned one can fit them better): the chosen start gets the same careful
        probe, and the candidate that keeps the multiscale descriptors better
        (:func:`~icskm_core.descriptors.descriptor_distance`, the cue that already decides between two such
        runs, :func:`~icskm_core.pipeline.keep_run`) wins.  If it is the mirror's, it is returned: the
        runner-up start, and the runs decide.  No threshold: one comparison of two numbers measured alike.
        """
        from .descriptors import compare_rows, descriptor_distance, wks
        from .icskm import map_from_C

        mirrors = [r for r in results if r["orientation"] <= -self.confident
                   and r["distortion"] <= slack * best["distortion"] + 1e-12]
        if not mirrors or "C0" not in best:
            return None, {"probed": False}
        m = self.careful(min(mirrors, key=lambda r: r["distortion"])["C0"], "mirror, careful")
        info = {"probed": True, "orientation": round(float(m["orientation"]), 3)}
        Vy = np.asarray(self.mesh_y.V)
        moved = float(np.median(np.linalg.norm(Vy[m["image"]] - Vy[best["image"]], axis=1)) / np.sqrt(self.mesh_y.area))
        info["moved"] = round(moved, 3)
        if m["orientation"] < self.confident or moved <= DISTINCT:
            return None, info
        if descriptors is None:
            rows = compare_rows(self.spec_x.evecs.shape[0], self.seed)
            D_x, D_y = wks(self.spec_x.evals, self.spec_x.evecs), wks(self.spec_y.evals, self.spec_y.evecs)
        else:
            D_x, D_y, rows = descriptors()
        b = self.careful(best["C0"], "chosen, careful")

        def kept(r):
            p2p = np.zeros(self.spec_x.evecs.shape[0], np.int64)
            p2p[rows] = map_from_C(np.asarray(r["C"]), self.spec_x.evecs, self.spec_y.evecs, rows=rows, method="ivf")
            return descriptor_distance(D_x, D_y, p2p, rows)

        info["descriptors"] = [round(kept(m), 4), round(kept(b), 4)]  # the mirror's careful probe, the chosen one's
        won = info["descriptors"][0] < info["descriptors"][1]
        log.info("automatic init: the best mirror-image finalist, probed carefully, keeps orientation (%.2f) and "
                 "moves %.2f from the chosen start; descriptors %.3f against the chosen start's %.3f: %s",
                 m["orientation"], moved, *info["descriptors"],
                 "the first runner-up start" if won else "dropped")
        return (m if won else None), info

    def rotations(self, results: list) -> list:
        """Step 4: the 2 x 2 blocks of near-degenerate eigenvalue pairs at multiples of 45 degrees, from the
        two best fits; appended to ``results``; returns the pairs tried."""
        pairs = near_degenerate_pairs(self.spec_x.evals[: self.k0 + 1], self.spec_y.evals[: self.k0 + 1])
        for r in sorted(results, key=lambda r: r["distortion"])[:2]:
            for i in pairs:
                for B in _block_options():
                    C0 = r["C0"].copy()
                    C0[i : i + 2, i : i + 2] = B
                    results.append(self.try_C(C0, f"block {i},{i + 1}"))
        return pairs


def _mirror_turn(results, best, mesh_y, spec_x, spec_y, probe, seed, confident, slack):
    """When the best kernel fit reverses orientation it is the mirror image of the map wanted: the target's
    own intrinsic symmetry turns it around (same distortion, orientation kept).  ``(Start, candidate)`` or None."""
    from .icskm import map_from_C
    from .symmetry import symmetry_map

    lowest = min(results, key=lambda r: r["distortion"])
    if lowest is best or lowest["orientation"] > -confident or lowest["distortion"] >= best["distortion"] / slack:
        return None
    sym = symmetry_map(mesh_y, spectrum=spec_y if spec_y.k >= 100 else None, seed=seed)
    if sym.orientation > -confident:
        return None
    p2p_mirror = sym.p2p[map_from_C(lowest["C"], spec_x.evecs, spec_y.evecs, method="ivf")]
    score = probe.score(mesh_y, p2p_mirror[probe.rows])
    if score < confident:
        return None
    log.info("automatic init: the best fit was a mirror image (orientation %.2f); turned by the target's "
             "symmetry (orientation now %.2f)", lowest["orientation"], score)
    return Start(p2p=p2p_mirror, kind="mirrored by the target's symmetry"), lowest
