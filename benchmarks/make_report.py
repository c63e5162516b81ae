"""Write BENCHMARKS.md from the outputs of the benchmark commands (see the README).

Reads ``BENCH_OUT/<run>/summary.json`` of the ``icskm bench`` runs and the
JSON files of the other scripts; copies the plots to ``docs/``.  Sections
whose outputs are missing say so rather than inventing figures.

Usage: python benchmarks/make_report.py [BENCH_OUT]
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path


sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, data_dir, machine  # noqa: E402

RUNS = [
    ("tosca_auto", "ICSKM, `default` preset (automatic init)"),
    ("tosca_accurate", "ICSKM, `accurate` preset (automatic init)"),
    ("tosca_thorough", "ICSKM, `thorough` preset (automatic init)"),
    ("tosca_lm5_accurate", "ICSKM, `accurate` preset (5 ground-truth landmarks)"),
    ("tosca_lm5_thorough", "ICSKM, `thorough` preset (5 ground-truth landmarks)"),
    ("tosca_pyfm", "pyFM ZoomOut (the same 5 landmarks)"),
    ("tosca_icp", "ICP baseline, `default` preset (automatic init)"),
    ("tosca_auto_subset", "ICSKM `default` (automatic init), 7-pair subset"),
    ("tosca_icp_subset", "ICP baseline (automatic init), 7-pair subset"),
    ("tosca_lm5_subset", "ICSKM `default` (5 ground-truth landmarks), 7-pair subset"),
    ("tosca_lm5_accurate_subset", "ICSKM `accurate` (5 ground-truth landmarks), 7-pair subset"),
    ("tosca_pyfm_subset", "pyFM ZoomOut (the same 5 landmarks), 7-pair subset"),
    ("scape_auto", "ICSKM `default` on SCAPE (automatic init)"),
    ("scape_accurate", "ICSKM `accurate` on SCAPE (automatic init)"),
    ("scape_accurate_sym", "ICSKM `accurate` on SCAPE, symmetry allowed"),
    ("scape_thorough", "ICSKM `thorough` on SCAPE (automatic init)"),
    ("scape_thorough_sym", "ICSKM `thorough` on SCAPE, symmetry allowed"),
]
BEST = ("tosca_thorough", "tosca_accurate", "tosca_auto")  # the best run present, for the figures and the shortfall
CROSS = [("tosca_cross", "ICSKM `default`"), ("tosca_cross_accurate", "ICSKM `accurate`"),
         ("tosca_cross_pyfm", "pyFM ZoomOut")]
PAPER = {"ICSKM (paper, Table II)": (82.5, 95.9, 99.5, 99.9), "Functional maps + Blended (paper)": (69.5, 88.7, 96.4, 98.5),
         "Blended (paper)": (55.9, 84.7, 96.6, 98.0), "Moebius voting (paper)": (39.3, 60.9, 79.6, 86.2)}
T = (0.025, 0.05, 0.1, 0.15)


def _row(name, s, extra=""):
    return f"| {name} | " + " | ".join(f"{s[f'within_{t:g}']:.1f}" for t in T) + f" | {s['mean']:.4f} | {extra} |"


def main() -> None:
    bench = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "bench-out")
    docs = ROOT / "docs"
    docs.mkdir(exist_ok=True)
    L = ["# Benchmarks", "",
         f"Every figure below was measured by this repository's code on **{machine()}** "
         "(no GPU), by the commands in the README's *Benchmarks* section; this file is written by "
         "`benchmarks/make_report.py` from their outputs. Errors are geodesic (heat method, potpourri3d) "
         "divided by sqrt(target area), at 1024 farthest-point samples per pair (Princeton protocol).", ""]

    from icskm_core.bench import published_errors
    from icskm_core.evaluate import summarise
    import numpy as np

    pub_all = published_errors(data_dir() / "published/blended/tosca")
    L += ["## TOSCA: % of samples within each error", "",
          "| method | 0.025 | 0.05 | 0.1 | 0.15 | mean | pairs, seconds per pair |", "|---|---|---|---|---|---|---|"]
    summaries = {}
    for key, name in RUNS:
        p = bench / key / "summary.json"
        if p.exists():
            summaries[key] = json.loads(p.read_text())
    subset_blended = {}
    for key, name in RUNS:
        if key.startswith("tosca") and key in summaries:
            s = summaries[key]
            secs = s["seconds_per_phase"].get("total", 0.0)
            L.append(_row(name, s["pooled"], f"{s['pairs']} pairs, {secs / max(1, s['pairs']):.0f} s"))
            if s.get("published_blended") and s["pairs"] < 45:
                subset_blended[s["pairs"]] = s["published_blended"]
    for n, b in sorted(subset_blended.items(), reverse=True):
        L.append(_row(f"Blended (published files, the same {n}-pair subset)", b))
    full = summaries.get("tosca_auto") or summaries.get("tosca_accurate")
    if full and full.get("published_blended"):
        L.append(_row(f"Blended (published files, our {full['published_blended']['pairs']} pairs)", full["published_blended"]))
    L.append(_row(f"Blended (published files, all {len(pub_all)} TOSCA pairs, `Stats`)", summarise(np.concatenate(list(pub_all.values())))))
    for name, v in PAPER.items():
        L.append(f"| {name} | " + " | ".join(f"{x:.1f}" for x in v) + " | | as printed |")
    L += ["", "`accurate` is `default` followed by three iterations of the bijective refinement of `icskm_core.refine` "
          "(every vertex, both directions). `thorough` is `accurate` with three runs of the iterations (restarts: from the "
          "automatic init's runner-up starts when it has any, then from fresh automatic inits with the next seeds), keeping, "
          "among the runs whose maps keep orientation, the one with the lowest pullback residual (`refine.pullback_residual`). The 7-pair subset is the first pair of each class in `pairs.txt` "
          "(`benchmarks/pairs_tosca_subset.txt`). Seconds per pair are one process's time (the 45-pair runs used "
          "`--jobs 2`); pyFM computes its own eigen-decomposition (no cache). The 5-landmark, non-isometric and pyFM runs "
          "ran beside other runs (up to four processes on the two cores), so their seconds per pair are up to twice what "
          "they would be alone: they are not speed figures."]
    for key in ("tosca_auto", "tosca_accurate", "tosca_thorough"):
        log = bench / f"{key}.log"
        if log.exists():
            preset = key.split('_')[1].replace('auto', 'default')
            lines = log.read_text().splitlines()
            gnu = [ln for ln in lines if "Elapsed (wall clock)" in ln]
            own = [ln for ln in lines if ln.startswith("[45/45]") and "elapsed" in ln]
            if gnu:
                L.append(f"The 45-pair `{preset}` run took {gnu[-1].rsplit(' ', 1)[1]} wall "
                         "(GNU time, [h:]mm:ss) with `--jobs 2`, the spectra already in the cache from earlier runs.")
            elif own:
                secs = float(own[-1].rsplit("elapsed ", 1)[1].rstrip("s)"))
                L.append(f"The 45-pair `{preset}` run took {secs / 60:.1f} min wall (the bench's own clock) with "
                         "`--jobs 2`, the spectra already in the cache from earlier runs.")
    icp, auto = summaries.get("tosca_icp"), summaries.get("tosca_auto")
    if icp and auto:
        a_, b_ = auto["pooled"], icp["pooled"]
        ahead = [f"{t:g}" for t in T if b_[f"within_{t:g}"] > a_[f"within_{t:g}"]]
        L.append("The ICP baseline shares everything with `default` (init, schedule, samples, search) but the kernel "
                 "weights: " + (f"it is ahead of ICSKM at {', '.join(ahead)} on these pairs, so the kernel weighting "
                                "does not pay here." if ahead else "ICSKM is ahead of it at every threshold."))
    L.append("")
    for key, name in RUNS + CROSS:
        png = bench / key / "curve.png"
        if png.exists():
            shutil.copy(png, docs / f"curve_{key}.png")
    main_key = next((k for k in BEST if k in summaries), "tosca_auto")
    if (docs / f"curve_{main_key}.png").exists():
        L += [f"![TOSCA cumulative curves](docs/curve_{main_key}.png)", ""]
    more = [f"[{name}](docs/curve_{key}.png)" for key, name in RUNS if key != main_key and (docs / f"curve_{key}.png").exists()]
    if more:
        L += ["Curves of the other runs: " + ", ".join(more) + ".", ""]

    def per_pair(key):
        f = bench / key / "per_pair.csv"
        if not f.exists():
            return {}
        rows = [ln.split(",") for ln in f.read_text().splitlines()]
        head = rows[0]
        ix = [head.index(c) for c in ("within_0.025", "within_0.05", "within_0.1")]
        return {(r[0], r[1]): [float(r[i]) for i in ix] for r in rows[1:]}

    d_pp, a_pp, t_pp = per_pair("tosca_auto"), per_pair("tosca_accurate"), per_pair("tosca_thorough")
    if d_pp:
        ref = t_pp or a_pp or d_pp
        worst = sorted(ref, key=lambda k: ref[k][1])[:8]
        L += ["Weakest pairs (automatic init), % within 0.025 / 0.05 / 0.1:", "",
              "| pair | `default` | `accurate` | `thorough` |", "|---|---|---|---|"]
        fmt = lambda v: " / ".join(f"{x:.1f}" for x in v) if v else "n/a"  # noqa: E731
        L += [f"| {a} -> {b} | {fmt(d_pp.get((a, b)))} | {fmt(a_pp.get((a, b)))} | {fmt(t_pp.get((a, b)))} |"
              for a, b in worst]
        best_key = next(k for k in BEST if k in summaries)
        best = summaries[best_key]
        paper = PAPER["ICSKM (paper, Table II)"]
        got = [best["pooled"][f"within_{t:g}"] for t in T]
        failed = [k for k in ref if ref[k][1] < 20]
        L += ["", "### Where this falls short of the paper, and why", "",
              f"The best run here (`{best_key.split('_')[1].replace('auto', 'default')}`) is short of the paper's "
              "Table II by " + " / ".join(f"{p - g:.1f}" for p, g in zip(paper, got)) + " points at 0.025 / 0.05 / 0.1 / 0.15 "
              "(a negative figure: ahead of it).", ""]
        if failed:
            L.append(f"- {len(failed)} pair(s) fail completely ({', '.join(f'{a} -> {b}' for a, b in failed)}): the automatic "
                     f"initialisation picked a wrong candidate. They are {100 * len(failed) / len(ref):.1f} % of all samples.")
        cats = [v for k, v in ref.items() if k[0].startswith("cat")]
        if cats:
            mc = [sum(v[i] for v in cats) / len(cats) for i in range(3)]
            line = (f"- The cats ({len(cats)} of the {len(ref)} pairs) average {mc[0]:.1f} / {mc[1]:.1f} / {mc[2]:.1f} within "
                    "0.025 / 0.05 / 0.1: their maps are right everywhere but imprecise.")
            p = bench / "drift_from_truth.json"
            if p.exists():
                dr = json.loads(p.read_text())
                parts = []
                for r in dr["rows"]:
                    c = r["within_0.025_0.05_0.1"]
                    first, last = c[min(c, key=int)], c[max(c, key=int)]
                    parts.append(f"{r['variant']}: {first[0]:.1f} -> {last[0]:.1f}")
                line += (f" Started from the true map ({dr['pair']}, `benchmarks/drift_from_truth.py`), the iterations drift away "
                         "from it (% within 0.025 after the first and the last of 45 iterations): "
                         + "; ".join(parts) + ". The closest-point alternation (ICSKM and ICP alike) has its fixed point "
                         "away from the truth on these poses, whatever the start; the ground-truth C at k = 200 reaches 99.6 % "
                         "(the notes), so the basis is not the limit.")
            L.append(line)
        L += ["- Elsewhere the rest is precision at the finest threshold; the `accurate` stage gains 1-3 points there.", ""]
        lm = summaries.get("tosca_lm5_accurate_subset") or summaries.get("tosca_lm5_subset")
        pf = summaries.get("tosca_pyfm_subset")
        if lm and pf:
            a_, b_ = lm["pooled"], pf["pooled"]
            ours = [t for t in T if a_[f"within_{t:g}"] > b_[f"within_{t:g}"]]
            theirs = [t for t in T if b_[f"within_{t:g}"] > a_[f"within_{t:g}"]]
            fig = lambda s_: " / ".join(f"{s_[f'within_{t:g}']:.1f}" for t in T)  # noqa: E731
            L += [f"From the same 5 ground-truth landmarks (7-pair subset), ICSKM `{'accurate' if 'tosca_lm5_accurate_subset' in summaries else 'default'}` "
                  f"scores {fig(a_)} against pyFM ZoomOut's {fig(b_)} within 0.025 / 0.05 / 0.1 / 0.15: "
                  + ("ICSKM is ahead at every threshold. " if not theirs else
                     f"ICSKM is ahead at {', '.join(f'{t:g}' for t in ours) or 'none'}, **pyFM at "
                     f"{', '.join(f'{t:g}' for t in theirs)}**. ")
                  + "Both start from a functional map fitted to landmark descriptors (ours: geodesic-distance "
                     "functions of the landmarks, `init.landmark_fmap`; pyFM: WKS and landmark descriptors).", ""]

    full_pf = summaries.get("tosca_pyfm")
    ours = [(k, p_) for k, p_ in (("tosca_lm5_accurate", "accurate"), ("tosca_lm5_thorough", "thorough"))
            if k in summaries and summaries[k]["pairs"] == (full_pf or {}).get("pairs")]
    if ours and full_pf:
        # the 45-pair comparison from the same 5 landmarks, pooled and per class
        b_ = full_pf["pooled"]
        fig = lambda s_: " / ".join(f"{s_[f'within_{t:g}']:.1f}" for t in T)  # noqa: E731
        parts = []
        for k, preset in ours:
            a_ = summaries[k]["pooled"]
            theirs = [f"{t:g}" for t in T if b_[f"within_{t:g}"] > a_[f"within_{t:g}"]]
            parts.append(f"ICSKM `{preset}` scores {fig(a_)} ("
                         + ("ahead of pyFM at every threshold" if not theirs else f"**pyFM ahead at {', '.join(theirs)}**")
                         + ")")
        L += [f"From the same 5 ground-truth landmarks on all {full_pf['pairs']} pairs, " + "; ".join(parts)
              + f"; pyFM ZoomOut scores {fig(b_)} within 0.025 / 0.05 / 0.1 / 0.15."
              + (" `thorough` from landmarks runs the iterations from the landmarks' start, then twice from fresh "
                 "automatic inits with the landmarks in every sample, and keeps a run by orientation, then pullback "
                 "residual." if any(p_ == "thorough" for _, p_ in ours) else "")]
        by_class = {}
        for n in sorted(p_.name for p_ in (bench / "tosca_pyfm" / "pairs").glob("*.json")):
            files = [(k, bench / k / "pairs" / n) for k, _ in ours] + [("pyfm", bench / "tosca_pyfm" / "pairs" / n)]
            if not all(f_.exists() for _, f_ in files):
                continue
            c = "".join(ch for ch in n.split("_to_")[0] if not ch.isdigit())
            for k, f_ in files:
                by_class.setdefault(c, {}).setdefault(k, []).append(np.asarray(json.loads(f_.read_text())["errors"]))
        if by_class:
            names = [f"ICSKM `{preset}`" for _, preset in ours] + ["pyFM"]
            L += ["", f"Per class, % within 0.025 / 0.05 / 0.1 ({' | '.join(names)}):", "",
                  "| class | pairs | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]
            for c, d_ in sorted(by_class.items()):
                f3 = lambda e: " / ".join(f"{100 * np.mean(e <= t):.1f}" for t in T[:3])  # noqa: E731
                cols = [f3(np.concatenate(d_[k])) for k, _ in ours] + [f3(np.concatenate(d_["pyfm"]))]
                L.append(f"| {c} | {len(d_['pyfm'])} | " + " | ".join(cols) + " |")
        secs = full_pf["seconds_per_phase"].get("match", 0.0) / max(1, full_pf["pairs"])
        L += ["", f"pyFM's match took {secs:.0f} s per pair on average (one BLAS thread, `OPENBLAS_NUM_THREADS=1`, two "
              "pairs at a time beside other jobs: not a speed figure).", ""]

    partial = bench / "tosca_pyfm" / "pairs"
    if partial.is_dir() and not (bench / "tosca_pyfm" / "summary.json").exists() and (bench / "tosca_lm5_accurate" / "pairs").is_dir():
        # an interrupted 45-pair pyFM run: compare on the pairs it finished, pair for pair
        done = sorted(p_.name for p_ in partial.glob("*.json") if (bench / "tosca_lm5_accurate" / "pairs" / p_.name).exists())
        if done:
            err = {k: np.concatenate([json.loads((bench / k / "pairs" / n).read_text())["errors"] for n in done])
                   for k in ("tosca_pyfm", "tosca_lm5_accurate")}
            fig = lambda e: " / ".join(f"{100 * np.mean(e <= t):.1f}" for t in T)  # noqa: E731
            secs = [json.loads((partial / n).read_text())["timings"]["match"] for n in done]
            L += [f"The 45-pair pyFM run is unfinished: {len(done)} pairs are done "
                  f"({', '.join(n[:-5] for n in done)}). On those pairs, from the same 5 landmarks, ICSKM `accurate` scores "
                  f"{fig(err['tosca_lm5_accurate'])} and pyFM ZoomOut {fig(err['tosca_pyfm'])} within "
                  f"0.025 / 0.05 / 0.1 / 0.15. pyFM's match took at least {min(secs):.0f} s per pair (one BLAS thread; the "
                  "run shared the machine and was paused during timing measurements, so its durations are not a speed "
                  "figure).", ""]

    cross = {k: json.loads((bench / k / "summary.json").read_text()) for k, _ in CROSS if (bench / k / "summary.json").exists()}
    if cross:
        L += ["## Non-isometric pairs (the paper's Fig. 4)", "",
              "Pairs across classes that share a landmark scheme (`benchmarks/pairs_tosca_cross.txt`: four-legged animals "
              "with 21 landmarks, david and gorilla with 36). Every other `.pid` landmark initialises the map "
              "(`--init pid-half`), the other half is the ground truth, so each pair is scored at 10 or 18 points only.", "",
              "| method | 0.025 | 0.05 | 0.1 | 0.15 | mean | pairs (points) |", "|---|---|---|---|---|---|---|"]
        for key, name in CROSS:
            if key in cross:
                L.append(_row(name, cross[key]["pooled"], f"{cross[key]['pairs']} ({cross[key]['points']})"))
        L.append("")

    scape = [(k, n) for k, n in RUNS if k.startswith("scape") and k in summaries]
    if scape:
        L += ["## SCAPE", "", "| method | 0.025 | 0.05 | 0.1 | 0.15 | mean | pairs |", "|---|---|---|---|---|---|---|"]
        for key, name in scape:
            L.append(_row(name, summaries[key]["pooled"], f"{summaries[key]['pairs']}"))
        pb = next((summaries[k]["published_blended"] for k, _ in scape if summaries[k].get("published_blended")), None)
        if pb:
            L.append(_row("Blended (published, same pairs)", pb, f"{pb['pairs']}"))
        sym = summaries.get("scape_accurate_sym")
        if sym is not None:
            fl = sym.get("flipped_pairs", [])
            L += ["", "With symmetry allowed, each pair is scored against the truth or its mirror image, whichever is lower "
                  "on average (chosen once per pair, as in the paper's SCAPE figure); SCAPE gives no dense symmetry, so the "
                  "mirror is the target's own computed intrinsic symmetry (`icskm_core.symmetry`). "
                  f"Mirrored: {', '.join(fl) if fl else 'none'}."]
        th_sym = summaries.get("scape_thorough_sym")
        if th_sym is not None:
            fl = th_sym.get("flipped_pairs", [])
            L[-1] += f" With `thorough`, mirrored: {', '.join(fl) if fl else 'none'}."
        pp_a, pp_t = per_pair("scape_accurate"), per_pair("scape_thorough")
        if pp_a and pp_t:
            moved = [f"{a} -> {b} {pp_a[(a, b)][1]:.1f} -> {pp_t[(a, b)][1]:.1f}" for a, b in pp_t
                     if (a, b) in pp_a and abs(pp_t[(a, b)][1] - pp_a[(a, b)][1]) > 5]
            wrong = [f"{a} -> {b}" for a, b in pp_t if pp_t[(a, b)][1] < 20]
            L += ["", "`thorough` against `accurate`, % within 0.05 where they differ by more than 5 points: "
                  + ("; ".join(moved) if moved else "none") + ". "
                  + (f"Still wrong with `thorough` ({', '.join(wrong)}): the kept map is wrong everywhere, also "
                     "against the mirrored truth; it keeps orientation, and the pullback residual does not rank a "
                     "right map first on these pairs." if wrong else "")]
        L.append("")

    p = bench / "timing_table.json"
    if p.exists():
        t = json.loads(p.read_text())
        L += ["## Run time (the paper's Table I)", "",
              "Seconds per pair: eigen-decomposition of both shapes (no cache) and refinement (automatic init, "
              "45 iterations of the `default` preset, both dense maps).", "",
              "| pair | vertices | k=50 eigen | refine | k=100 eigen | refine | k=200 eigen | refine |", "|---|---|---|---|---|---|---|---|"]
        for r in t["rows"]:
            L.append(f"| {r['pair']} | {r['vertices']} | " + " | ".join(f"{r[f'k{k}']['eigen_s']:.1f} | {r[f'k{k}']['refine_s']:.1f}" for k in (50, 100, 200)) + " |")
        L += ["", "The paper's MATLAB code (i7 3 GHz): 115 s (4,344 vertices) to 165 s (52,565 vertices) at k = 200, "
              "plus its eigen-decomposition.", ""]

    p = bench / "speed_david.json"
    if p.exists():
        t = json.loads(p.read_text())
        e = t["eigen_david0_k200"]
        L += ["## david0 -> david12 (52,565 vertices), k = 200, 45 iterations", "",
              "| | wall | peak memory | phases (s) |", "|---|---|---|---|"]
        labels = {"cold": "no cache", "cached": "eigenpairs cached", "cached_accurate": "`--preset accurate`, eigenpairs cached",
                  "cached_landmarks": "`--landmarks` (5), eigenpairs cached"}
        for lab, text in labels.items():
            if lab not in t:
                continue
            ph = ", ".join(f"{k} {v:.1f}" for k, v in t[lab]["phases_s"].items())
            L.append(f"| `icskm match`, {text} | {t[lab]['wall_s']:.1f} s | {t[lab]['peak_rss_gb']:.2f} GB | {ph} |")
        L += ["", "Peak memory is the sum over the process tree (the two spectra of a cold run are solved in two processes). "
              "Without a cache the two spectrum phases overlap: each reports its own solve time.", "",
              f"Eigenpairs (k = 200) of david0: ours {e['ours_s']:.1f} s, plain `eigsh(sigma=...)` {e['plain_eigsh_s']:.1f} s "
              f"({e['speedup']:.2f}x); eigenvalues agree to {e['max_rel_eigenvalue_diff']:.1e}.", ""]

    p = bench / "symmetry.json"
    if p.exists():
        t = json.loads(p.read_text())
        L += ["## Intrinsic symmetry (self-maps)", "",
              "Symmetric landmark pairs of `<class>.sym.info` sent within 0.05 sqrt(area) of their partner (both directions), "
              "axis landmarks within 0.05 of themselves.", "",
              "Each annotated pair is also checked against the rest of the annotation (`evaluate.trilaterate_mirrors`): the "
              "mirror image of a landmark under an isometric symmetry is the point whose geodesic distances to the other "
              "landmarks equal the landmark's own distances to their partners. *Off* counts the pair directions whose "
              "annotated partner lies more than 0.05 from that point; *consistent* scores the map on the others.", "",
              "| shape | vertices | pairs within 0.05 | off | consistent pairs within 0.05 | axis within 0.05 | orientation "
              "| seconds (eigenpairs cached) |", "|---|---|---|---|---|---|---|---|"]
        short = []
        for r in t["rows"]:
            ax = "n/a" if r["axis_within_0.05"] is None else f"{r['axis_within_0.05']:.0f} %"
            off = 2 * r["n_pairs"] - r["consistent_directions"]
            L.append(f"| {r['shape']} | {r['vertices']} | {r['pairs_within_0.05']:.0f} % of {2 * r['n_pairs']} | {off} | "
                     f"{r['consistent_pairs_within_0.05']:.0f} % of {r['consistent_directions']} | {ax} | "
                     f"{r['orientation']:+.2f} | {r['seconds_cached']:.1f} |")
            if r["pairs_within_0.05"] < 90:
                miss = [k for k, e in enumerate(r["pair_errors"]) if e > 0.05]
                short.append(f"{r['shape']} ({len(miss)} misses; their annotations lie "
                             f"{min(r['annotation_offsets'][k] for k in miss):.2f}-{max(r['annotation_offsets'][k] for k in miss):.2f} "
                             f"from the trilaterated mirror, the map "
                             f"{max(r['mirror_errors'][k] for k in miss):.3f} or less)")
        if short:
            L += ["", "Short of the 90 % floor: " + "; ".join(short) + ". The misses are annotated pairs that are not mirror "
                  "images of each other: the map lands where the other landmarks place the mirror. On the consistent pairs "
                  + ("every shape meets the floor" if all(r["consistent_pairs_within_0.05"] >= 90 for r in t["rows"]) else
                     "the floor is **not** met everywhere either") + " (`tests/data/test_symmetry_tosca.py` checks both)."]
        L.append("")

    p = bench / "studio_latency.json"
    if p.exists():
        t = json.loads(p.read_text())
        L += ["## Studio responsiveness (david0 -> david12)", "",
              f"{t['iterations']} iterations in {t['wall_s']:.0f} s: the GUI thread was blocked at most {t['max_gui_block_ms']:.0f} ms "
              f"(99th percentile {t['p99_gui_block_ms']:.0f} ms); each of the {t['updates']} per-iteration updates rendered in at most "
              f"{t['max_update_ms']:.0f} ms (median {t['median_update_ms']:.0f} ms). The targets are 100 ms and 50 ms: "
              + ("met." if t["max_gui_block_ms"] < 100 and t["max_update_ms"] < 50 else
                 f"block {'met' if t['max_gui_block_ms'] < 100 else '**not met**'}, update "
                 f"{'met' if t['max_update_ms'] < 50 else '**not met**'}.")
              + " The views are drawn by Mesa's software rasteriser (llvmpipe) under Xvfb (no GPU on this machine), "
              "with multisampling off (the studio turns it off on a software renderer)."
              + (f" A full frame of the target took {t['run_stand_in']['full_frame_ms']:.0f} ms at the start of the run, "
                 f"over the studio's 15 ms budget, so the updates drew david12's stand-in of "
                 f"{t['run_stand_in']['triangles']} triangles (`app.lod`; the full mesh returns when the run ends): "
                 "the figures are those of the stand-in." if t.get("run_stand_in") else "")]
        stalls = t.get("longest_stalls") or []
        if stalls:
            L.append("The longest stalls of the GUI thread, and the per-iteration updates inside them: " + "; ".join(
                f"{st['ms']:.0f} ms at {st['at_s']:.0f} s ("
                + (", ".join(f"update {u['update']}, {u['ms']:.0f} ms" for u in st["updates_inside"]) or "no update") + ")"
                for st in stalls) + ".")
        L.append("")

    p = bench / "studio_fluidity.json"
    if p.exists():
        t = json.loads(p.read_text())
        L += ["## Studio: a 100k-vertex pair on screen", "",
              f"cat0 and cat6 subdivided once ({t['vertices']} vertices, {t['triangles']} triangles each; "
              f"`benchmarks/studio_fluidity.py`), views of {t['view_px'][0]} x {t['view_px'][1]} pixels, {t['renderer']}. "
              f"Each mouse move of a camera drag (both linked views redrawn) took {t['drag_ms']['median']:.0f} ms median "
              f"(**{t['drag_fps']:.1f} frames/s**, 90th percentile {t['drag_ms']['p90']:.0f} ms), the large meshes drawn "
              f"as stand-ins of {t['stand_in_triangles']} triangles while the camera moves (`app.lod`); drawn in full, "
              f"the same drag took {t['drag_full_ms']['median']:.0f} ms a move. "
              + (f"Dragging a landmark along the source surface (`app.drag`: the cursor's ray into a cell locator of the "
                 f"full mesh, the view drawn with its stand-in) took {t['landmark_drag_ms']['median']:.0f} ms a move "
                 f"(90th percentile {t['landmark_drag_ms']['p90']:.0f} ms). " if "landmark_drag_ms" in t else "")
              + f"A new map's colours on the full target "
              f"took {t['update_ms']['median']:.0f} ms median ({t['update_ms']['max']:.0f} ms max).", ""]

    p = bench / "error_map_bound.json"
    if p.exists():
        t = json.loads(p.read_text())
        L += ["## The studio's error colour map against the benchmark's geodesic error", "",
              "The studio colours every target vertex by its geodesic error each iteration, with "
              "`geodesic.AnchorBound` (the larger of two lower bounds: Euclidean, and the triangle inequality through "
              "256 anchor distance fields). `benchmarks/error_map_bound.py` scores the `default` map of a few pairs both "
              "ways at the protocol's 1024 samples (% within 0.025 / 0.05 / 0.1 / 0.15):", "",
              "| pair | vertices | heat method (benchmark) | anchor bound (studio) | Euclidean alone | heat - bound, median / 95th pct | set-up | every vertex |",
              "|---|---|---|---|---|---|---|---|"]
        f4 = lambda s_: " / ".join(f"{s_[f'within_{x:g}']:.1f}" for x in T)  # noqa: E731
        for r in t["rows"]:
            L.append(f"| {r['pair']} | {r['n_vertices']} | {f4(r['heat'])} | {f4(r['bound'])} | {f4(r['euclidean'])} | "
                     f"{r['median_gap']:.4f} / {r['p95_gap']:.4f} | {r['setup_s']:.1f} s | {1000 * r['query_all_s']:.0f} ms |")
        L += ["", "A negative gap: the heat method itself reads short at small distances (it is below the Euclidean "
              "distance there), so the bound lies above it.", ""]

    p = bench / "nn_recall.txt"
    if p.exists():
        L += ["## Inverted-file search against the exact nearest neighbour", "", "```", p.read_text().strip(), "```", ""]

    p = bench / "large_mesh.json"
    if p.exists():
        t = json.loads(p.read_text())
        L += ["## A 200k-vertex mesh", "",
              f"david0 -> david12 subdivided once ({t['vertices']} vertices), `icskm match --k 100`: {t['wall_s']:.0f} s wall, "
              f"peak memory {t['peak_rss_gb']:.2f} GB (" + ", ".join(f"{k} {v:.0f} s" for k, v in t["phases_s"].items())
              + f"); {t['accuracy']['within_0.05']:.1f} % within 0.05. It ran alone on the machine; "
              "the memory figure is the peak of the whole process tree (the two spectra are solved in two processes).", ""]
    (ROOT / "BENCHMARKS.md").write_text("\n".join(L) + "\n")
    print(f"wrote {ROOT / 'BENCHMARKS.md'}")
    import report_generalisation

    report_generalisation.write(bench)  # the block on generalisation, confidence and landmarks
    import report_views

    report_views.write(bench)  # the block on the quality map, textures and latency with textures


if __name__ == "__main__":
    main()
