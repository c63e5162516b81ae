"""BENCHMARKS.md's block on generalisation: the confidence, the stress set, landmarks as constraints.

Reads the outputs of ``confidence_calibration.py``, ``stress_set.py``,
``landmark_counts.py``, ``landmark_check.py`` and ``landmark_loop.py`` under
OUT_DIR, writes the plots to ``docs/`` and replaces the block between the
markers below in BENCHMARKS.md (``make_report.py`` calls it too, so a full
regeneration keeps it).

Usage: python benchmarks/report_generalisation.py OUT_DIR [--only=effort,loop]
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, load_json, machine, replace_block  # noqa: E402

BEGIN, END = "<!-- generalisation: begin (benchmarks/report_generalisation.py) -->", "<!-- generalisation: end -->"


def _set_rows(per_set: dict) -> list[str]:
    return [f"| {name} | {s['pairs']} | {s['within_0.025']:.1f} | {s['within_0.05']:.1f} | {s['within_0.1']:.1f} | "
            f"{s['right']}, {s['right_flagged']} | {s['wrong']}, {s['wrong_silent']} |" for name, s in per_set.items()]


def _figure(png: Path, docs: Path, name: str, alt: str) -> list[str]:
    """The plot copied into docs/ and its Markdown line (nothing when the plot was not made)."""
    if not png.exists():
        return []
    shutil.copy(png, docs / name)
    return [f"![{alt}](docs/{name})"]


def confidence_section(bench: Path, docs: Path) -> list[str]:
    L = []
    base = load_json(bench / "confidence" / "summary_default.json")
    if base is None:
        return L
    adapt = load_json(bench / "confidence" / "summary_default_max_runs-3.json")
    L += ["## Automatic matching on the development pairs and the stress set, with its confidence", "",
          "`icskm match SRC TGT` with no option other than a single run (`max_runs=1`), on the 45 TOSCA and 10 SCAPE "
          "pairs and on the stress set made from one pair per TOSCA class (`benchmarks/stress_set.py`: the target "
          "remeshed isotropically at the same resolution, at twice and at 0.7x the edge length, remeshed with normal "
          "noise of 0.2 edge, remeshed and moved rigidly and scaled; the truth through the nearest vertex). A map is "
          "*right* at >= 80 % within 0.05. *Flagged*: confidence below LOW "
          f"({base['shipped_low']}).", "",
          "| set | pairs | 0.025 | 0.05 | 0.1 | right, of them flagged | wrong, of them not flagged |", "|---|---|---|---|---|---|---|"]
    L += _set_rows(base["per_set"])
    a = base["auc"]
    L += ["", "How well a number tells right maps from wrong ones (area under the ROC curve over all the pairs above; "
          "1 = perfectly, 0.5 = not at all): " + ", ".join(f"{k} {v:.3f}" for k, v in a.items()) + ".", ""]
    L += ["The threshold LOW, chosen leave one class out (each class scored with the threshold that minimises "
          "2 x silent failures + right maps flagged on the *other* classes):", "",
          "| class | LOW chosen on the others | right, flagged | wrong, not flagged |", "|---|---|---|---|"]
    for c, v in base["loco"].items():
        L.append(f"| {c} | {v['low']} | {v['right']}, {v['right_flagged']} | {v['wrong']}, {v['wrong_silent']} |")
    t = base["loco_total"]
    L += [f"| all | | {t['right']}, {t['right_flagged']} | {t['wrong']}, {t['wrong_silent']} |", ""]
    L += _figure(bench / "confidence" / "confidence_default.png", docs, "confidence_calibration.png",
                 "confidence against % within 0.05, one point per pair, single runs") + [""]
    if adapt is not None:
        t2 = adapt["loco_total"]
        L += ["With the `default` preset as shipped before this stop (`max_runs=3`: the automatic init's runner-up "
              "starts are always run and their agreement is part of the confidence; more runs while the best is below "
              "LOW), every pair run "
              f"again: area under the ROC curve {adapt['auc']['confidence']:.3f}; leave one class out (LOW "
              f"{sorted({v['low'] for v in adapt['loco'].values()})}), {t2['right_flagged']} of {t2['right']} right maps "
              f"flagged and {t2['wrong_silent']} of {t2['wrong']} wrong maps not flagged. Median {adapt_seconds(adapt):.0f} s "
              "per pair (two runs at a time).", "",
              "| set | pairs | 0.025 | 0.05 | 0.1 | right, flagged | wrong, not flagged |", "|---|---|---|---|---|---|---|"]
        L += _set_rows(adapt["per_set"])
        L += [""] + _figure(bench / "confidence" / "confidence_default_max_runs-3.png", docs,
                            "confidence_calibration_shipped.png", "the same with the preset as shipped")
        L.append("")
    return L


def effort_section(bench: Path) -> list[str]:
    """When another run pays, and which run to keep: ``effort_policy.py``'s replay of every run of every pair."""
    e = load_json(bench / "effort" / "summary_default_runs-3.json")
    if e is None:
        return []
    from icskm_core.confidence import LOW, UNSURE

    eng = e["engine"]
    n = len(e["rows"])
    sets = sorted({r["set"] for r in e["rows"]})
    L = ["## Adaptive effort: when another run pays for its time, and which run to keep", "",
         f"Every pair above but the `moved` variant, and 30 more SCAPE pairs (`benchmarks/pairs_scape_extra.txt`, a "
         f"seeded draw of pairs not in `pairs.txt`: more humans, the shapes the automatic path failed on) ({n} pairs), "
         "matched with `default`'s three runs all made (`benchmarks/effort_policy.py`): the same starts and seeds an "
         "adaptive match makes, in the same order, each run scored against the truth. A rule *unsure = u* makes "
         "another run while the kept run's confidence is below u (the init's runner-up starts always run) and keeps "
         "the run the engine keeps (`pipeline.keep_run`: confident first, then orientation, then the lowest pullback "
         "residual, unless a confident run disagrees with that one: then the lower descriptor distance); replayed on "
         "the stored runs with the engine's own functions, it gives the map an adaptive match returns. "
         "Pooled over the pairs, runs made per pair and one process's seconds per pair (two pairs at a time, and "
         "for most of the run the test suite beside them: not speed figures):", "",
         "| unsure | 0.025 | 0.05 | wrong (< 80 % within 0.05) | runs per pair | seconds per pair |", "|---|---|---|---|---|---|"]
    for u, v in eng["per_threshold"].items():
        L.append(f"| {u} | {v['within_0.025']:.2f} | {v['within_0.05']:.2f} | {v['wrong']} | {v['runs']:.2f} | "
                 f"{v['seconds']:.1f} |")
    L += ["", f"Leave one class out (each class scored with the smallest u whose mean % within 0.05 on the *other* "
          f"classes is within {e['slack']} point of their best u; shipped: `UNSURE` = {UNSURE}):", "",
          "| class | pairs | u chosen on the others | 0.025 / 0.05 | wrong | runs | u = 0.7: 0.025 / 0.05, wrong, runs |",
          "|---|---|---|---|---|---|---|"]
    for c, v in eng["loco"].items():
        b = v["shipped_before"]
        L.append(f"| {c} | {v['pairs']} | {v['unsure']} | {v['within_0.025']:.1f} / {v['within_0.05']:.1f} | {v['wrong']} | "
                 f"{v['runs']:.2f} | {b['within_0.025']:.1f} / {b['within_0.05']:.1f}, {b['wrong']}, {b['runs']:.2f} |")
    if eng["chosen_on_all"] != UNSURE:
        L += ["", f"With this stop's init and run choice the same rule picks u = {eng['chosen_on_all']} on all pairs and "
              f"{sorted({v['unsure'] for v in eng['loco'].values()})} class by class, not the shipped {UNSURE}: the "
              f"gain is {eng['per_threshold'][str(eng['chosen_on_all'])]['within_0.05'] - eng['per_threshold'][str(UNSURE)]['within_0.05']:.2f} "
              f"point within 0.05 pooled for {eng['per_threshold'][str(eng['chosen_on_all'])]['runs'] - eng['per_threshold'][str(UNSURE)]['runs']:.2f} "
              "more runs per pair. `UNSURE` is not changed at this stop (its tests and the figures below are for "
              f"{UNSURE}); the next stop decides."]
    else:
        chosen = sorted({v["unsure"] for v in eng["loco"].values()})
        L += ["", f"The same rule picks the shipped u = {UNSURE} on all pairs, and "
              + (f"{chosen[0]} for every class." if len(chosen) == 1 else f"class by class {chosen}.")]
    # the same replay at the shipped u with the code of stop 10 (5f8d25c, before the mirror turning and keep_run):
    # stop 10's rows for the development and stress pairs, stop 11's first rows for the 30 more SCAPE pairs
    stop10 = {"scape": (60.0, 75.1), "scape-extra": (72.5, 89.0), "stress-coarse": (58.2, 78.1),
              "stress-fine": (81.5, 95.6), "stress-noisy": (79.3, 93.7), "stress-remeshed": (80.6, 95.2),
              "tosca": (81.2, 94.9)}
    u1 = str(UNSURE)
    prev = _previous_rows(bench)
    prev_sets = _replayed(prev, UNSURE, "set") if prev else {}
    L += ["", f"Per set at u = {u1} (% within 0.025 / 0.05; runs per pair), the same replay of the rows of the code at "
          "stop 10 (`5f8d25c`)" + (f", of the previous code ({prev['label']})" if prev else "") + " and of this code:", "",
          "| set | pairs | stop 10 | " + ("previous | " if prev else "") + "now |", "|---|---|---|" + ("---|" if prev else "") + "---|"]
    for name, v in eng["per_set"].items():
        b = v[u1]
        pairs = sum(r["set"] == name for r in e["rows"])
        was = stop10.get(name)
        before = prev_sets.get(name)
        L.append(f"| {name} | {pairs} | " + (f"{was[0]:.1f} / {was[1]:.1f}" if was else "-") + " | "
                 + ((f"{before['within_0.025']:.1f} / {before['within_0.05']:.1f}, {before['runs']:.2f} | " if before
                     else "- | ") if prev else "")
                 + f"{b['within_0.025']:.1f} / {b['within_0.05']:.1f}, {b['runs']:.2f} |")
    if prev:
        L += _code_loco(prev, e, UNSURE)
    f = e.get("flags")
    if f is None:
        return L + [""]
    names = {"engine": "`keep_run` (shipped)", "residual": "residual alone (before)", "confidence": "confidence",
             "wks": "descriptor distance alone"}
    L += ["", f"Which run to keep, and what the user is told, at u = {f['unsure']}. *Silent*: wrong and not flagged; "
          f"the final confidence is the kept run's times its agreement with the other confident runs of the init's "
          f"starts that are at least as confident (stop 19; before, every confident one), as the engine computes it, "
          f"flagged below LOW = {LOW}. Per set: % within 0.05, wrong, silent, right "
          "maps flagged:", "",
          "| rule | " + " | ".join(sets) + " | all |", "|---|" + "---|" * (len(sets) + 1)]
    for rank, label in names.items():
        v = f["variants"][f"{rank}/init"]
        L.append(f"| {label} | " + " | ".join(
            f"{v[s]['within_0.05']:.1f}, {v[s]['wrong']}, {v[s]['silent']}, {v[s]['right_flagged']}" for s in sets + ["all"]) + " |")
    parted = f.get("parted", {}).get("engine", {})
    L += ["", "Where `keep_run` parts from the residual alone (pairs whose kept run differs, per class; better / worse: "
          "the kept map becomes right / wrong): " + (", ".join(
              f"{c} {d['pairs']} ({d['better']} better, {d['worse']} worse)" for c, d in sorted(parted.items())) or "none")
          + ". Leave one class out, the rule each class would get from the others' mean % within 0.05 (ties go to the "
          "residual, the rule before): " + ", ".join(f"{c} {v['rank']}" for c, v in sorted(f["loco_rank"].items())) + ".",
          ""]
    return L + _agreement_lines(e.get("agreement"))


def _agreement_lines(a: dict | None) -> list[str]:
    """Stop 19: which disagreeing runs lower the confidence (``effort_policy.agreement_study``)."""
    if not a:
        return []
    name = {"-inf": "none (no agreement part)", "0.0": "at least as confident (shipped)",
            "inf": "every confident run (the rule before)"}
    L = ["The agreement part replayed on the same runs: a disagreeing confident run of the init's starts lowers the "
         "confidence when its own confidence is at least the kept run's minus a margin. Silent (wrong, not flagged) "
         "and right maps flagged, over every pair:", "",
         "| rival counted when | silent | right maps flagged | wrong | right |", "|---|---|---|---|---|"]
    for m, v in a["per_margin"].items():
        L.append(f"| {name.get(m, f'within {float(m):g} of the kept run') } | {v['silent']} | {v['right_flagged']} | "
                 f"{v['wrong']} | {v['right']} |")
    loco = a["loco"]
    total = {k: sum(v[k] for v in loco.values()) for k in ("silent", "right_flagged")}
    L += ["", "Leave one class out (the margin that minimises 2 x silent + right flagged on the *other* classes, ties to "
          "the larger margin): " + ", ".join(f"{c} {v['margin']:g}" for c, v in loco.items())
          + f"; scored on each class: {total['silent']} silent, {total['right_flagged']} right maps flagged.", ""]
    return L


def careful_section(bench: Path) -> list[str]:
    """Where the init's careful probe of a mirror image acts (``careful_probe.py``), and what it finds."""
    c = load_json(bench / "careful" / "summary.json")
    if c is None:
        return []
    sets = c["sets"]
    L = ["### Where the careful probe of a mirror image acts", "",
         "Step 6 of the automatic init (`init._Prober.careful_mirror`, stop 15): the best-fitting mirror-image "
         "finalist's sign pattern probed again with every target vertex searched and the orientation filter on. "
         "`benchmarks/careful_probe.py` runs the init alone on every pair above and counts what the step did: "
         "*probed* (a mirror image fitted within the slack), *kept orientation* (the careful probe came out keeping "
         "orientation, away from the chosen start: the descriptors then compare it with the chosen start probed "
         "alike), *runner-up* (it kept the descriptors better and became the first runner-up start). Where it is "
         f"not a runner-up, the starts, seeds and runs are those of the code without the step. On {c['machine']}:", "",
         "| set | pairs | probed | kept orientation | runner-up | init seconds per pair |", "|---|---|---|---|---|---|"]
    for name, v in sets.items():
        L.append(f"| {name} | {v['pairs']} | {v['probed']} | {v['kept_orientation']} | {v['runner_up']} | "
                 f"{v['init_seconds']:.1f} |")
    acted = [(name, a) for name, v in sets.items() for a in v["acted"]]
    if acted:
        L += ["", "Where it kept orientation: % within 0.05 of the chosen start's and of the careful start's dense maps "
              "(the truth is never shown to the engine), and the two descriptor distances (careful / chosen, both "
              "probed carefully; the lower wins):", "",
              "| set | pair | chosen start | careful start | descriptors | runner-up |", "|---|---|---|---|---|---|"]
        for name, a in acted:
            cw = "-" if a["careful_within_0.05"] is None else f"{a['careful_within_0.05']:.1f}"
            L.append(f"| {name} | {a['key'].replace('_to_', ' -> ')} | {a['chosen_within_0.05']:.1f} | {cw} | "
                     f"{a['descriptors'][0]:.3f} / {a['descriptors'][1]:.3f} | {'yes' if a['runner_up'] else 'no'} |")
    return L + [""]


def _previous_rows(bench: Path) -> dict | None:
    """The effort rows of the code before this stop's change (OUT/effort_before/: its rows and a LABEL file naming
    the commit), for the comparison of the two codes; None when absent."""
    import json

    d = bench / "effort_before"
    rows_file = d / "rows_default_runs-3.jsonl"
    if not rows_file.exists():
        return None
    label = (d / "LABEL").read_text().strip() if (d / "LABEL").exists() else "the code before"
    return {"label": label, "rows": [json.loads(ln) for ln in rows_file.read_text().splitlines() if ln.strip()]}


def _replayed(prev: dict, unsure: float, by: str) -> dict:
    """Mean % within 0.025 / 0.05 and runs per pair of the previous code's rows, per ``by`` (set or class)."""
    from effort_policy import replay

    out: dict = {}
    for r in prev["rows"]:
        kept, n = replay(r, unsure)
        o = out.setdefault(r[by], {"within_0.025": 0.0, "within_0.05": 0.0, "runs": 0.0, "pairs": 0})
        o["within_0.025"] += kept["within_0.025"]
        o["within_0.05"] += kept["within_0.05"]
        o["runs"] += n
        o["pairs"] += 1
    for o in out.values():
        for k in ("within_0.025", "within_0.05", "runs"):
            o[k] /= o["pairs"]
    return out


def _code_loco(prev: dict, e: dict, unsure: float) -> list[str]:
    """This code against the previous one, leave one class out: each class gets the code whose mean % within 0.05
    over the pairs both measured is higher on the other classes."""
    from effort_policy import replay

    key = lambda r: (r["set"], r["key"])  # noqa: E731
    before = {key(r): r for r in prev["rows"]}
    both = [(r, before[key(r)]) for r in e["rows"] if key(r) in before]
    per: dict = {}
    for now, was in both:
        c = per.setdefault(now["class"], [0.0, 0.0, 0])
        c[0] += replay(now, unsure)[0]["within_0.05"]
        c[1] += replay(was, unsure)[0]["within_0.05"]
        c[2] += 1
    tot = [sum(v[i] for v in per.values()) for i in range(3)]
    L = ["", f"This code against the previous one ({prev['label']}), leave one class out ({len(both)} pairs both "
         "measured; each class gets the code whose mean % within 0.05 on the *other* classes is higher):", "",
         "| class | pairs | previous | now | chosen on the others |", "|---|---|---|---|---|"]
    for c, (a, b, n) in sorted(per.items()):
        rest = tot[2] - n
        gain = (tot[0] - a) / rest - (tot[1] - b) / rest
        # equal on the other classes: they cannot tell the two codes apart, so no choice is made for this one
        pick = "now" if gain > 0.05 else "previous" if gain < -0.05 else "tie (the others are equal)"
        L.append(f"| {c} | {n} | {b / n:.1f} | {a / n:.1f} | {pick} |")
    return L


def rerun_section(bench: Path) -> list[str]:
    """Headline rows re-measured with this stop's code (``icskm bench``, OUT/tosca_<preset>_rerun), beside the
    figures they replace."""
    before = {"thorough": (82.6, 95.0, 99.2, 99.8)}  # the top table's rows, measured before adaptive effort
    L = []
    for preset, old in before.items():
        s = load_json(bench / f"tosca_{preset}_rerun" / "summary.json")
        if s is None or s["pairs"] != 45:
            L += [f"`{preset}` on the 45 TOSCA pairs was not re-measured with this stop's code (last measured at stop "
                  "10, before the init changes of stops 11 and 12 and `keep_run`: 82.7 / 95.0 / 99.3 / 99.8 within 0.025 / 0.05 / "
                  "0.1 / 0.15).", ""]
            continue
        p = s["pooled"]
        new = [round(p[f"within_{t}"], 1) for t in ("0.025", "0.05", "0.1", "0.15")]
        worse = [t for t, a, b in zip(("0.025", "0.05", "0.1", "0.15"), new, old) if a < b]
        L += [f"`{preset}` on the 45 TOSCA pairs (automatic init), re-measured with this stop's code (`icskm bench "
              f"--preset {preset} --jobs 2`): " + " / ".join(f"{v:.1f}" for v in new) + " within 0.025 / 0.05 / 0.1 / "
              "0.15, against " + " / ".join(f"{v:.1f}" for v in old) + " in the table at the top (before adaptive "
              f"effort); mean error {p['mean']:.4f}. " + (
                  "The issue's floor (not worse than before) holds." if not worse else
                  "Below the issue's floor (not worse than before) within " + ", ".join(worse) + "."), ""]
    return L


def _bench_pairs(run: Path) -> dict:
    """Per-pair summaries of an ``icskm bench`` run (``run/pairs/*.json``), by pair."""
    return {f.stem: load_json(f)["summary"] for f in sorted((run / "pairs").glob("*.json"))}


def landmark_rerun_section(bench: Path) -> list[str]:
    """ICSKM `default` (what ``icskm match --landmarks`` gives) against pyFM ZoomOut from the same 5 random
    ground-truth landmarks on the 45 TOSCA pairs, re-measured with this stop's code (OUT/tosca_lm5_default_rerun,
    OUT/tosca_pyfm_rerun): pooled, per class, and pair by pair (issue 15's floor: ahead on 80 % of the pairs)."""
    ours, peer = bench / "tosca_lm5_default_rerun", bench / "tosca_pyfm_rerun"
    so, sp = load_json(ours / "summary.json"), load_json(peer / "summary.json")
    T = ("0.025", "0.05", "0.1", "0.15")

    def pooled(s):
        return " / ".join(f"{s['pooled'][f'within_{t}']:.1f}" for t in T)

    if so is None or so["pairs"] != 45:
        return ["The 5-landmark rows were not re-measured with this stop's code.", ""]
    if sp is None:
        peer_row = (80.5, 93.0, 98.0, 99.1)  # the table at the top: pyFM ZoomOut from the same 5 landmarks
        behind = [t for t, v in zip(T, peer_row) if round(so["pooled"][f"within_{t}"], 1) < v]
        return [f"From 5 random ground-truth landmarks (`icskm bench --init landmarks:5`), on the 45 TOSCA pairs, "
                f"re-measured with this stop's code: ICSKM `default` (what `icskm match --landmarks` gives) "
                f"{pooled(so)} within {' / '.join(T)}; mean error {so['pooled']['mean']:.4f}. The table at the top "
                "has, from the same landmarks, ICSKM `accurate` 82.4 / 93.9 / 98.2 / 99.2 and `thorough` "
                "82.7 / 95.2 / 99.1 / 99.8 (both at `03d4dc4`, before landmarks became constraints) and pyFM ZoomOut "
                "80.5 / 93.0 / 98.0 / 99.1. pyFM was not run again: the landmark draw and its maps are unchanged, and "
                "its 45 uncached eigensolves cost hours here. Pooled, `default` is "
                + ("ahead of it at every threshold." if not behind else f"behind it at {', '.join(behind)}.")
                + " Its per-pair figures were not at hand, so the pair-by-pair comparison is the landmark-count "
                "section's, on six pairs.", ""]
    a, b = _bench_pairs(ours), _bench_pairs(peer)
    both = sorted(set(a) & set(b))

    def at(keys, *ts):
        return sum(all(a[k][f"within_{t}"] >= b[k][f"within_{t}"] for t in ts) for k in keys)

    L = [f"From 5 random ground-truth landmarks (`icskm bench --init landmarks:5`, the same draw for both), on the "
         f"{len(both)} TOSCA pairs, re-measured with this stop's code: ICSKM `default` (what `icskm match --landmarks` "
         f"gives) {pooled(so)}, pyFM ZoomOut {pooled(sp)} within {' / '.join(T)}. Pair by pair, ICSKM at or ahead "
         f"of pyFM at both 0.025 and 0.05 on {at(both, '0.025', '0.05')} of {len(both)} pairs "
         f"({100 * at(both, '0.025', '0.05') / len(both):.0f} %; the issue's floor is 80 %), at 0.05 on "
         f"{at(both, '0.05')}, at 0.025 on {at(both, '0.025')}.", "",
         "| class | pairs | ICSKM `default` 0.025 / 0.05 | pyFM 0.025 / 0.05 | ICSKM at or ahead at both |",
         "|---|---|---|---|---|"]
    for c in sorted({k.split("_to_")[0].rstrip("0123456789") for k in both}):
        keys = [k for k in both if k.split("_to_")[0].rstrip("0123456789") == c]

        def mean(d, t):
            return sum(d[k][f"within_{t}"] for k in keys) / len(keys)

        L.append(f"| {c} | {len(keys)} | {mean(a, '0.025'):.1f} / {mean(a, '0.05'):.1f} | "
                 f"{mean(b, '0.025'):.1f} / {mean(b, '0.05'):.1f} | {at(keys, '0.025', '0.05')} |")
    behind = [k for k in both if a[k]["within_0.05"] < b[k]["within_0.05"]]
    if behind:
        L += ["", "Pairs where pyFM is ahead at 0.05 (ICSKM against pyFM, % within 0.05): " + ", ".join(
            f"{k.replace('_to_', ' -> ')} {a[k]['within_0.05']:.1f} against {b[k]['within_0.05']:.1f}" for k in behind) + "."]
    return L + [""]


def _truth_isometry(bench: Path) -> list[str]:
    """Why cat and dog stop short of 99 % at 50 landmarks: their truth itself changes distances."""
    rows = load_json(bench / "truth_isometry.json")
    if rows is None:
        return []
    L = ["", "Where 50 landmarks stop short of 99 % within 0.05 (cat0 -> cat6, dog0 -> dog6), the ground truth itself "
         "is far from an isometry (`benchmarks/truth_isometry.py`: heat-method geodesic distances from 20 of the "
         "pair's landmarks to the 1024 protocol samples, on the source and, through the true map, on the target; "
         "sqrt(area) units):", "",
         "| pair | median abs(d_X - d_Y) | 90th percentile | median relative |", "|---|---|---|---|"]
    L += [f"| {r['source']} -> {r['target']} | {r['median']:.3f} | {r['p90']:.3f} | {100 * r['relative_median']:.1f} % |"
          for r in rows]
    L += ["", "On cat0 -> cat6 and dog0 -> dog6 the true map changes a typical distance by about the protocol's 0.05 "
          "(10 %): a matcher that trusts distances or kernels is pulled off the truth where no landmark is near, and "
          "landmark features, which only say how far a point is from a landmark, cannot pull it back."]
    return L


def adapt_seconds(summary) -> float:
    import numpy as np

    return float(np.median([r["seconds"] for r in summary["rows"]]))


def landmark_sections(bench: Path, docs: Path) -> list[str]:
    L = []
    lc = load_json(bench / "landmark_counts" / "summary_tosca_default.json")
    accurate = load_json(bench / "landmark_counts" / "summary_tosca_accurate.json")
    if lc is not None:
        from landmark_counts import setting

        rows = lc["rows"]
        icskm = [r for r in rows if r["method"] == "icskm"]
        settings = sorted({setting(r) for r in icskm}, key=str)
        cells = sorted({(r["source"], r["target"], r["count"]) for r in icskm})
        name = lambda st: "features off" if st[0] == 0 else f"w {st[0]:g}, s {st[1]:g} ({st[2]})"  # noqa: E731
        L += ["## Landmarks as constraints: more landmarks, better maps", "",
              "Random ground-truth landmarks, nested (the first 3, 5, 10, 20, 50 of one seeded draw per pair), "
              f"`{lc['preset']}` preset, landmark start; % within 0.025 / 0.05. *features off*: the landmarks pinned in "
              "every map and kept in every sample only; otherwise their geodesic features join every search with "
              "(one run from the landmarks' start) "
              "weight w x sqrt(k) and width s (`fixed`: s; `count`: s / sqrt(p)). Every landmark maps to its partner "
              "in every run (`exact` column: the share of landmark vertices mapped exactly, both ways).", "",
              "| pair | landmarks | " + " | ".join(name(st) for st in settings) + " | exact |",
              "|---|---|" + "---|" * len(settings) + "---|"]
        by = {(r["source"], r["target"], r["count"], setting(r)): r for r in icskm}
        for s, t, c in cells:
            vals = []
            for st in settings:
                r = by.get((s, t, c, st))
                vals.append(f"{r['summary']['within_0.025']:.1f} / {r['summary']['within_0.05']:.1f}" if r else "")
            ex = [by[(s, t, c, st)] for st in settings if (s, t, c, st) in by]
            exact = min(min(r["exact_xy"], r["exact_yx"] if r["exact_yx"] is not None else 1.0) for r in ex)
            L.append(f"| {s} -> {t} | {c} | " + " | ".join(vals) + f" | {100 * exact:.0f} % |")
        if accurate is not None:
            acc = sorted((r for r in accurate["rows"] if r["method"] == "icskm" and r["count"] == 50),
                         key=lambda r: r["source"])
            L += ["", "The `accurate` preset (the polish, which keeps the landmarks too) at 50 landmarks, w 1, s 0.05: "
                  + ", ".join(f"{r['source']} -> {r['target']} {r['summary']['within_0.025']:.1f} / "
                              f"{r['summary']['within_0.05']:.1f}" for r in acc) + "."]
        L += _truth_isometry(bench)
        L += ["", "Leave one class out over every setting run at 5, 20 and 50 landmarks: each class scored with the "
              "setting that is best (mean % within 0.05, ties by 0.025) on the other classes:", "",
              "| class | setting chosen on the others | 0.05 / 0.025 |", "|---|---|---|"]
        for c, v in lc["loco"].items():
            st = v["setting"]
            sc = v["within_0.025_0.05"]
            L.append(f"| {c} | {name((st['weight'], st['width'], st['rule']))} | "
                     + (f"{sc[0]:.1f} / {sc[1]:.1f}" if sc else "") + " |")
        L.append("")
    chk = load_json(bench / "landmark_check.json")
    if chk is not None:
        L += ["## Landmarks that contradict the others", "",
              "The check of `anchors.inconsistent_landmarks` on the benchmark's own landmarks (`.pid`, 21 or 36 per "
              "shape) of all 55 pairs, three sets each: all true (*clean*), the targets of two landmarks exchanged "
              "(*swapped*), one landmark's target replaced by its left-right partner (*mirrored*). The rule (relative "
              "misfit above a threshold and a ratio to the median) chosen leave one class out among 5 x 3 rules "
              "(most bad pairs found on the other classes with at most 10 % of their clean sets alarmed):", "",
              "| class | rule | clean sets alarmed | false alarms / true pairs | swapped found | mirrored found |",
              "|---|---|---|---|---|---|"]
        for c, v in chk["loco"].items():
            L.append(f"| {c} | > {v['rule']['above']}, > {v['rule']['ratio']:g} x median | {v['clean_sets_alarmed']} / "
                     f"{v['clean_sets']} | {v['false_alarms']} / {v['true_pairs']} | {v['swapped_found']} / {v['swapped']} | "
                     f"{v['mirrored_found']} / {v['mirrored']} |")
        s = chk["shipped"]
        L += [f"| all, the shipped rule (> {chk['shipped_rule']['above']}, > {chk['shipped_rule']['ratio']:g} x median) | | "
              f"{s['clean_sets_alarmed']} / {s['clean_sets']} | {s['false_alarms']} / {s['true_pairs']} | "
              f"{s['swapped_found']} / {s['swapped']} | {s['mirrored_found']} / {s['mirrored']} |", "",
              "A single landmark moved to its mirror partner changes its distances to the other landmarks little (only "
              "those on one side move): the check finds few of them. It reports; it never changes a map.", ""]
    return L + loop_section(bench, docs)


def _first_at(steps: list[dict], floor: float) -> int | None:
    """The number of landmarks added after which the map first reaches ``floor`` % within 0.05 (None: never)."""
    return next((s["landmarks"] for s in steps if s["within_0.05"] >= floor), None)


def _loop(d: Path) -> dict | None:
    """A loop's summary (``landmark_loop.py``'s), with the LABEL naming its code when there is one."""
    loop = load_json(d / "summary.json")
    if loop is not None:
        loop["label"] = (d / "LABEL").read_text().strip() if (d / "LABEL").exists() else None
    return loop


def _by_pair(loop: dict) -> dict:
    return {(r["source"], r["target"]): r for r in loop["pairs"]}


def _to_95(r: dict) -> str:
    first = _first_at(r["steps"], 95.0)
    return "never" if first is None else str(first)


def _loop_figures(pairs: list[dict]) -> dict:
    """Pairs that reach 95 % within 0.05, the most landmarks needed, the falls of more than 1 point."""
    firsts = [_first_at(r["steps"], 95.0) for r in pairs]
    falls = [a["within_0.05"] - b["within_0.05"] for r in pairs for a, b in zip(r["steps"], r["steps"][1:])]
    reached = [f for f in firsts if f is not None]
    return {"reached": len(reached), "most": max(reached, default=None),
            "falls": sum(f > 1.0 for f in falls), "largest": max([0.0] + falls)}


def _falls(f: dict) -> str:
    return f"{f['falls']} ({f['largest']:.1f})" if f["falls"] else "0"


def _loop_comparison(now: list[dict], other: dict, prev: dict, right: str = "the code above") -> list[str]:
    """The same loop with other code (another stop's, a variant tried; ``prev``: its rows by pair), per class:
    reached 95, landmarks needed, falls."""
    both = [r for r in now if (r["source"], r["target"]) in prev]
    if not both:
        return []
    classes: dict[str, list] = {}
    for r in both:
        classes.setdefault(r["source"].rstrip("0123456789"), []).append(r)
    L = [f"The same loop run with {other['label'] or 'other code'} (left of each arrow) and with {right} "
         "(right): pairs that reach 95 % within 0.05, the most landmarks one of them needed, and the falls of more "
         "than 1 point from one landmark to the next (the largest of them).", "",
         "| class | pairs | reach 95 | most landmarks | falls > 1 point (largest) |", "|---|---|---|---|---|"]
    rows = (list(classes.items()) if 1 < len(classes) < len(both) else []) + [("all", both)]
    for c, rs in rows:
        b, n = _loop_figures([prev[(r["source"], r["target"])] for r in rs]), _loop_figures(rs)
        L.append(f"| {c} | {len(rs)} | {b['reached']} -> {n['reached']} | {b['most'] or '-'} -> {n['most'] or '-'} | "
                 f"{_falls(b)} -> {_falls(n)} |")
    return L + [""]


def loop_section(bench: Path, docs: Path) -> list[str]:
    loop = _loop(bench / "landmark_loop")
    if loop is None:
        return []
    L = ["## The studio's loop: add a landmark where the map is worst, run again", ""]
    L += _loop_set(loop, _loop(bench / "landmark_loop_other"), "the TOSCA pairs")
    L += _figure(bench / "landmark_loop" / "landmark_loop.png", docs, "landmark_loop.png",
                 "% within 0.05 against landmarks added") + [""]
    scape = _loop(bench / "landmark_loop_scape")
    if scape is not None:
        L += ["### SCAPE pairs whose automatic map was wrong everywhere", "",
              "The two SCAPE-extra pairs whose automatic map was turned front to back and not flagged until stop 15 "
              "(*Adaptive effort*); since the careful probe of a mirror image (stop 15) it is right and flagged. The "
              "loop from the automatic map, with the code of stop 16 and beside it with the code of stop 15:", ""]
        L += _loop_set(scape, _loop(bench / "landmark_loop_scape_other"), "these pairs")
    L += confidence_ranking_section(bench)
    for variant, what in STRESS_LOOPS.items():
        stressed = _loop(bench / f"landmark_loop_{variant}")
        if stressed is None:
            continue
        plain = {"label": "the plain targets", "pairs": [r for r in loop["pairs"] if (r["source"], r["target"]) in
                                                         {(q["source"], q["target"]) for q in stressed["pairs"]}]}
        L += [f"### The loop on {variant} targets", "",
              f"The same loop with the target rewritten by `benchmarks/stress_set.py` ({what}; `landmark_loop.py "
              f"--variant {variant}`): no shared triangulation, the truth through the nearest vertex, each landmark "
              "paired with its true partner on the rewritten target.", ""]
        L += _loop_set(stressed, plain, f"one per TOSCA class, {variant}", right=f"the {variant} targets",
                       column="plain")
    return L


def confidence_ranking_section(bench: Path) -> list[str]:
    """How ``pipeline.TIE`` was chosen: ``effort_policy.confidence_ties`` on the effort rows (OUT/effort/)."""
    import json

    from effort_policy import RANKING_GRID, confidence_ties

    rows_file = bench / "effort" / "rows_default_runs-3.jsonl"
    if not rows_file.exists():
        return []
    t = confidence_ties([json.loads(ln) for ln in rows_file.read_text().splitlines() if ln.strip()])
    pct = lambda v: "" if v is None else f"{100 * v:.0f} %"  # noqa: E731
    L = ["### How finely confidence ranks two maps of one reading", "",
         "Between the run kept and the map given, refined, a warm start keeps the more confident when the two "
         "maps agree (`_Matcher._given_kept`). How far that can be trusted: how often the more confident of two "
         f"runs is the more accurate, over the {t['pairs']} pairs of runs of one pair whose maps agree (agreement "
         ">= `RIVALS`) and whose % within 0.05 differ, automatic starts of the development and stress pairs "
         "(*Adaptive effort*'s rows):", "",
         "| confidence difference | run pairs | the more confident is the more accurate |", "|---|---|---|"]
    L += [f"| {b['from']:g} to {b['to']:g} | {b['n']} | {pct(b['right'])} |" for b in t["bins"]]
    L += ["", "Leave one class out, the smallest difference of "
          f"{', '.join(f'{v:g}' for v in RANKING_GRID)} from which the more confident is the more accurate at least "
          f"{100 * t['level']:.0f} % of the time on the other classes (all classes: {t['all']:g}), and how often it "
          "is on the class itself, above and below that difference:", "",
          "| class | run pairs | difference chosen on the others | at or above it: confidence right | below it: confidence right |",
          "|---|---|---|---|---|"]
    share = lambda v, n: f"{pct(v)} of {n}" if n else "none"  # noqa: E731
    L += [f"| {r['class']} | {r['pairs']} | {r['difference']:g} | {share(r['above_right'], r['above'])} | "
          f"{share(r['below_right'], r['below'])} |" for r in t["loco"]]
    return L + ["", "Below 0.01 confidence is a coin flip between two readings of one map, and on the cats it ranks "
                "them no better than chance at any difference: where a warm start's two maps agree and their "
                "confidences are close, the one kept is not the more accurate more often than the other.", ""]


#: the stress-set variants whose loop is reported (``landmark_loop.py --variant``), and what each is
STRESS_LOOPS = {"remeshed": "isotropic remeshing at about the same resolution",
                "noisy": "remeshed, every vertex moved along its normal by noise of 0.2 x the mean edge",
                "coarse": "remeshed at twice the edge length"}


def _loop_set(loop: dict, other: dict | None, what: str, right: str = "the code above",
              column: str = "other") -> list[str]:
    """One set's loop (and the same loop with ``other`` code, OUT/landmark_loop*_other with a LABEL naming it)."""
    pairs = loop["pairs"]
    n = max(len(r["steps"]) for r in pairs)
    steps = loop.get("steps", n - 1)
    stop = loop.get("stop_at", 101.0)

    def cell(r, i):
        return f"{r['steps'][i]['within_0.05']:.1f}" if i < len(r["steps"]) else ""

    L = [f"`benchmarks/landmark_loop.py`, `{loop['preset']}` preset, {len(pairs)} pairs ({what}; {loop['machine']}): "
         f"the automatic map, then up to {steps} times the worst of the 1024 protocol samples becomes a landmark (with "
         "its true partner) and the match runs again, warm-started from the map shown"
         + (f"; a pair stops once its map reaches {stop:g} % within 0.05, as a user would (its later cells are empty)"
            if stop <= 100 else "") + ". % within 0.05 after each landmark added; *to 95*: how many landmarks had "
         "been added when the map first reached 95 % within 0.05.", ""]
    f = _loop_figures(pairs)
    L += [f"{f['reached']} of {len(pairs)} pairs reach 95 % within 0.05 within {steps} landmarks"
          + (f" (at most {f['most']} needed)" if f["reached"] else "")
          + f"; {f['falls']} fall{'s' * (f['falls'] != 1)} of more than 1 point from one landmark to the next"
          + (f", the largest {f['largest']:.1f} points." if f["falls"] else "."), ""]
    prev = {} if other is None else _by_pair(other)
    if other is not None:
        L += _loop_comparison(pairs, other, prev, right)
    by_class: dict[str, list] = {}
    for r in pairs:
        by_class.setdefault(r["source"].rstrip("0123456789"), []).append(r)
    grouped = 1 < len(by_class) < len(pairs)  # several classes, several pairs each: the worst of each class
    if grouped:
        L += ["The worst pair of each class after each landmark added (among its pairs still adding):", "",
              "| class | pairs | " + " | ".join(str(i) for i in range(n)) + " | to 95, worst |",
              "|---|---|" + "---|" * (n + 1)]
        for c, rs in by_class.items():
            worst = [min((r["steps"][i]["within_0.05"] for r in rs if i < len(r["steps"])), default=None)
                     for i in range(n)]
            fs = [_first_at(r["steps"], 95.0) for r in rs]
            L.append(f"| {c} | {len(rs)} | " + " | ".join("" if w is None else f"{w:.1f}" for w in worst)
                     + f" | {'never' if None in fs else max(fs)} |")
        L += ["", "<details><summary>Every pair</summary>", ""]
    was = f" | {column}: to 95" if prev else ""
    L += ["| pair | " + " | ".join(str(i) for i in range(n)) + " | to 95" + was + " |", "|---|" + "---|" * (n + 1 + bool(prev))]
    for r in pairs:
        p = prev.get((r["source"], r["target"]))
        fb = "" if not prev else " | " + ("" if p is None else _to_95(p))
        L.append(f"| {r['source']} -> {r['target']} | " + " | ".join(cell(r, i) for i in range(n))
                 + f" | {_to_95(r)}{fb} |")
    if grouped:
        L += ["", "</details>"]
    return L + [""]


def _landmark_rows(bench: Path, tag: str) -> list[dict]:
    """The rows of ``landmark_counts.py``'s ``default`` summaries under ``OUT/landmark_counts<tag>``, both datasets."""
    out = []
    for d in ("tosca", "scape"):
        sm = load_json(bench / f"landmark_counts{tag}" / f"summary_{d}_default.json")
        out += [] if sm is None else sm["rows"]
    return out


def zoomout_section(bench: Path, docs: Path | None = None) -> list[str]:
    """Stops 18 to 23: ZoomOut (from the landmarks' start; since stop 23 from the run's map) as a candidate beside
    the runs (``landmark_counts.py`` rows that scored both candidates against the truth: the subset at every
    count, and ``--tag wide``, every pair at 5 landmarks), the keep rule replayed on the stored cues, with pyFM's
    ZoomOut where its rows are at hand."""
    import re

    import numpy as np
    from landmark_counts import zoomout_kept

    from icskm_core.pipeline import ZOOMOUT_MARGIN, ZOOMOUT_SLACK

    subset, wide = _landmark_rows(bench, ""), _landmark_rows(bench, "_wide")
    scored = lambda rs: [r for r in rs if r.get("candidates") and "descriptor_distance" in r["candidates"]["run"]]  # noqa: E731
    if not scored(subset):
        return []
    pyfm = {(r["source"], r["target"], r["count"]): r["summary"] for r in subset if r["method"] == "pyfm-zoomout"}
    kept = lambda r: zoomout_kept(r["candidates"], ZOOMOUT_MARGIN, ZOOMOUT_SLACK)  # noqa: E731
    now = lambda r: r["candidates"]["zoomout" if kept(r) else "run"]["summary"]  # noqa: E731
    before = lambda r: r["candidates"]["run"]["summary"]  # noqa: E731
    f = lambda s: f"{s['within_0.025']:.1f} / {s['within_0.05']:.1f}"  # noqa: E731
    rule = (f"kept unless the run is more confident by more than {-ZOOMOUT_MARGIN:g} (`ZOOMOUT_MARGIN` = "
            f"{ZOOMOUT_MARGIN:g})" + ("" if ZOOMOUT_SLACK == float("inf") else
                                     f" or its descriptor distance is above {1 + ZOOMOUT_SLACK:g} times the run's"))
    k0 = scored(subset)[0].get("zoomout_k0", 20)
    start = ("from the run's map (projected onto its first 30 basis functions, `ZOOMOUT_K0`; stops 18 to 22 began "
             "at the landmarks' own 20 x 20 start)" if scored(subset)[0].get("zoomout_from") == "run" else "from the same start")
    L = ["## Landmark starts: ZoomOut beside the runs", "",
         "`benchmarks/landmark_counts.py --weights 1 --widths 0.05`, `default` (one run from the landmarks' start, "
         "`max_runs=1`, the shipped landmark features), nested random ground-truth landmarks (the first 3, 5, 10, 20, "
         f"50 of one seeded draw per pair, the draw of the tables below). Beside the run, ZoomOut {start} "
         f"(`icskm_core.zoomout`: k from {k0} to 200 in steps of 5 on every vertex, the exact projection, the landmarks "
         "in every search; stops 18 to 21 ran it on a 5000-vertex sample), refined as a warm start's given map is (3 "
         f"iterations of the bijective refinement), is scored like a run and {rule}. Every row scored both candidates "
         f"against the truth and stored their cues; the keep rule is replayed on them ({machine()}, two runs at a "
         "time). % within 0.025 / 0.05; *runs*: the run alone; **bold**: ZoomOut kept.", ""]
    for d in ("tosca", "scape"):
        rs = sorted((r for r in scored(subset) if (r["source"].startswith("mesh")) == (d == "scape")),
                    key=lambda r: (r["source"], r["target"], r["count"]))
        if not rs:
            continue
        L += [f"**{'TOSCA' if d == 'tosca' else 'SCAPE'}**", "",
              "| pair | landmarks | runs | ZoomOut, refined | confidence: run / ZoomOut | descriptors: run / ZoomOut "
              "| shipped |" + (" pyFM ZoomOut |" if pyfm else ""), "|---|---|---|---|---|---|---|" + ("---|" if pyfm else "")]
        for r in rs:
            c = r["candidates"]
            pf = pyfm.get((r["source"], r["target"], r["count"]))
            L.append(f"| {r['source']} -> {r['target']} | {r['count']} | {f(before(r))} | {f(c['zoomout']['summary'])} | "
                     f"{c['run']['confidence']:.3f} / {c['zoomout']['confidence']:.3f} | "
                     f"{c['run']['descriptor_distance']:.3f} / {c['zoomout']['descriptor_distance']:.3f} | "
                     f"{'**' + f(now(r)) + '**' if kept(r) else f(now(r))} |" + (f" {f(pf) if pf else 'not run'} |" if pyfm else ""))
        L.append("")
    rows = scored(subset)

    def falls(key):
        by = {}
        for r in rows:
            by.setdefault((r["source"], r["target"]), []).append((r["count"], key(r)["within_0.05"]))
        out = []
        for v in by.values():
            w = [x for _, x in sorted(v)]
            out += [a - b for a, b in zip(w, w[1:])]
        return max(out) if out else 0.0

    at50 = [r for r in rows if r["count"] == 50]
    span = lambda key: (f"{min(key(r)['within_0.05'] for r in at50):.1f} to "  # noqa: E731
                        f"{max(key(r)['within_0.05'] for r in at50):.1f}") if at50 else "not run"
    L += [f"On these {len(rows)} cells ZoomOut is kept in {sum(map(kept, rows))}. Largest fall of % within 0.05 from one "
          f"count to the next: {falls(now):.1f} points (runs alone: {falls(before):.1f}). At 50 landmarks: "
          f"{span(now)} % within 0.05 (runs alone: {span(before)}).", ""]
    both = [r for r in rows if (r["source"], r["target"], r["count"]) in pyfm]
    if not both:
        L += ["pyFM ZoomOut was not run again at this stop: its maps from the same landmarks are in *ICSKM against pyFM "
              "ZoomOut from the same landmarks* below (TOSCA; SCAPE at 5, 20 and 50 landmarks).", ""]
    else:
        for name, key in (("shipped", now), ("runs alone", before)):
            ge = lambda r, t: key(r)[f"within_{t}"] >= pyfm[(r["source"], r["target"], r["count"])][f"within_{t}"]  # noqa: E731
            L.append(f"Against pyFM ZoomOut from the same landmarks ({name}): at or ahead at 0.05 in "
                     f"{sum(ge(r, '0.05') for r in both)} of {len(both)} cells, at 0.025 in "
                     f"{sum(ge(r, '0.025') for r in both)}, at both in {sum(ge(r, '0.05') and ge(r, '0.025') for r in both)}.")
        L.append("")
    wide = scored(wide)
    if wide:
        cls = lambda r: "mesh (SCAPE)" if r["source"].startswith("mesh") else re.sub(r"\d+$", "", r["source"])  # noqa: E731
        L += [f"Every pair at 5 landmarks (`--tag wide`: the 45 TOSCA pairs, the 10 SCAPE pairs and the 30 extra ones, "
              f"{len(wide)} pairs): mean % within 0.025 / 0.05 per class, the pairs where ZoomOut is kept, and the pairs "
              "whose % within 0.05 moves by more than a point:", "",
              "| class | pairs | runs alone | shipped | ZoomOut kept | better by > 1 | worse by > 1 |", "|---|---|---|---|---|---|---|"]
        for c in sorted({cls(r) for r in wide}) + ["all"]:
            rs = [r for r in wide if c == "all" or cls(r) == c]
            mean = lambda key: {t: float(np.mean([key(r)[t] for r in rs])) for t in ("within_0.025", "within_0.05")}  # noqa: E731
            diff = [now(r)["within_0.05"] - before(r)["within_0.05"] for r in rs]
            L.append(f"| {c} | {len(rs)} | {f(mean(before))} | {f(mean(now))} | {sum(map(kept, rs))} | "
                     f"{sum(d > 1 for d in diff)} | {sum(d < -1 for d in diff)} |")
        L.append("")
        rows = rows + [r for r in wide if r["count"] not in {q["count"] for q in rows if q["source"] == r["source"]
                                                             and q["target"] == r["target"]}]
    secs = [r["timings"].get("zoomout", 0.0) + r["timings"].get("refine", 0.0) for r in rows]
    L += [f"The candidate's cost (ZoomOut and its refinement): median {np.median(secs):.1f} s per run, at most "
          f"{max(secs):.1f} s; the whole run's median {np.median([r['seconds'] for r in rows]):.0f} s.", ""]
    from landmark_counts import MARGINS, SLACKS, zoomout_rules

    z = zoomout_rules(rows)
    mname = lambda m: "never" if m == float("inf") else "always" if m == -float("inf") else f"{m:g}"  # noqa: E731
    sname = lambda sl: "no test" if sl == float("inf") else f"{sl:g}"  # noqa: E731
    L += ["The keep rule replayed on the same rows for other margins (rows: kept when the candidate's confidence is at "
          "least the run's plus the margin) and descriptor slacks (columns: the candidate's descriptor distance at "
          "most 1 + slack times the run's); mean % within 0.05 / 0.025 over the cells:", "", "| margin \\ slack | " + " | ".join(sname(sl) for sl in SLACKS) + " |",
          "|---|" + "---|" * len(SLACKS)]
    for m in MARGINS:
        L.append(f"| {mname(m)} | " + " | ".join(f"{z['pooled'][f'{m}/{sl}'][0]:.2f} / {z['pooled'][f'{m}/{sl}'][1]:.2f}"
                                            for sl in SLACKS) + " |")
    first = zoomout_rules(rows, by="0.05")["loco"]
    L += ["", "Leave one class out (each class scored with the rule best on the *other* classes by the mean of % within "
          "0.025 and 0.05, the issue's two thresholds; ties to the rule that keeps the candidate least). Scored by % "
          "within 0.05 first, as at stops 18 to 21, the rules chosen would be: " + ", ".join(
              f"{c} {mname(v['rule'][0])}, {sname(v['rule'][1])}" for c, v in first.items()) + ".", "",
          "| class | cells | rule chosen on the others (margin, slack) | ZoomOut kept | chosen | never kept |",
          "|---|---|---|---|---|---|"]
    for c, v in z["loco"].items():
        m, sl = v["rule"]
        L.append(f"| {c} | {v['cells']} | {mname(m)}, {sname(sl)} | {v['kept']} | {v['chosen'][0]:.1f} / "
                 f"{v['chosen'][1]:.1f} | {v['off'][0]:.1f} / {v['off'][1]:.1f} |")
    return L + [""]


def cross_person_section(bench: Path, docs: Path | None = None) -> list[str]:
    """Stop 19: the automatic path between two people (``cross_person.py``), scored at the 36 shared landmarks."""
    import numpy as np

    from icskm_core.confidence import LOW

    sm = load_json(bench / "cross_person" / "summary_default.json")
    if sm is None:
        return []
    rows = sm["rows"]
    right = sm["right_below"]
    L = ["## Two people: the automatic path from TOSCA's david to SCAPE's human and back", "",
         "`benchmarks/cross_person.py`: what `icskm match SRC TGT` gives (`default`, automatic start, adaptive effort) "
         f"between two people meshed differently ({len(rows)} seeded pairs, half david -> a SCAPE pose, half the other "
         "way). There is no dense truth, but both datasets place the same 36 named points: each source landmark's image "
         "is compared with the target landmark of the same name (geodesic distance / sqrt(target area)), and with its "
         f"mirror partner's (*mirrored*). A map is *right* when its median landmark error is below {right}, *mirrored* "
         "when only the mirrored reading is, else *wrong*; *flagged*: confidence below LOW = "
         f"{LOW} ({machine()}, two pairs at a time). The *mirrored* maps here are not mirror images: hands and feet go "
         "to their left-right partners and the face and chest to the back, a body turned front to back, which keeps "
         "orientation on most of the surface.", "",
         "| pair | verdict | median error | mirrored | confidence (parts) | flagged |", "|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["source"], r["target"])):
        parts = ", ".join(f"{k} {v:.2f}" for k, v in (r.get("confidence_parts") or {}).items())
        L.append(f"| {r['source']} -> {r['target']} | {r['verdict']} | {r['median']:.3f} | {r['median_mirrored']:.3f} | "
                 f"{r['confidence']:.2f} ({parts}) | {'yes' if r['flagged'] else 'no'} |")
    ok = [r for r in rows if r["verdict"] == "right"]
    bad = [r for r in rows if r["verdict"] != "right"]
    L += ["", f"{len(ok)} of {len(rows)} right ({sum(r['flagged'] for r in ok)} of them flagged), {len(bad)} not right "
          f"({sum(not r['flagged'] for r in bad)} of them silent). Median seconds per pair "
          f"{np.median([r['seconds'] for r in rows]):.0f} (two at a time)."]
    before = load_json(bench / "cross_person_before" / "summary_default.json")
    if before is not None:  # the same pairs with the agreement rule before stop 19 (every confident rival counted)
        flagged = [r for r in before["rows"] if r["verdict"] == "right" and r["flagged"]]
        L.append(f"With the agreement rule before this stop (every confident run of the init's starts counted), the "
                 f"same pairs gave the same landmark errors (the rule changes no map) and flagged {len(flagged)} right ones: " + ", ".join(
                     f"{r['source']} -> {r['target']} at {r['confidence']:.2f}" for r in flagged) + ".")
    for lm in sorted(bench.glob("cross_person_lm*")):
        L += [""] + _cross_person_landmarks(load_json(lm / "summary_default.json"))
    return L + [""]


def auto_zoomout_section(bench: Path, docs: Path | None = None) -> list[str]:
    """Stop 24: ZoomOut from an automatic run, both candidates scored (``auto_zoomout.py``), per preset run."""
    import json
    import statistics

    from landmark_counts import zoomout_kept

    from icskm_core.pipeline import ZOOMOUT_MARGIN, ZOOMOUT_SLACK

    folder = bench / "auto_zoomout"
    presets = sorted(p.stem.split("_", 1)[1] for p in folder.glob("summary_*.json")) if folder.is_dir() else []
    if not presets:
        return []
    f = lambda ab: f"{ab[0]:.1f} / {ab[1]:.1f}"  # noqa: E731
    rule = lambda r: "never" if r[0] == float("inf") else (  # noqa: E731
        ("always" if r[0] == -float("inf") else f"margin {r[0]:+.2f}") + ("" if r[1] == float("inf") else f", slack {r[1]:.2f}"))
    L = ["## ZoomOut beside an automatic run", "",
         "`benchmarks/auto_zoomout.py`: every pair matched by the preset with `Options.auto_zoomout` (`icskm match "
         "--zoomout`): after the automatic start's runs, ZoomOut from the kept run's map (its 30 x 30 functional map, "
         "k to 200 in steps of 5 on every vertex), refined, is a candidate kept by the landmark start's rule (unless "
         f"the run is more confident by more than {-ZOOMOUT_MARGIN:g}). The pipeline's `ZoomOutJudged` event hands "
         "over both candidates; with a polish both are polished as the preset polishes the map it keeps, and both "
         "are scored against the truth, so each keep rule (margin on the confidence, slack on the descriptor "
         "distance) is replayed, and chosen leave one class out by the mean of % within 0.025 and 0.05 (each class "
         f"scored with the rule best on the others). {machine()}, two pairs at a time. % within 0.025 / 0.05.", ""]
    for preset in presets:
        sm = load_json(folder / f"summary_{preset}.json")
        rows = [json.loads(ln) for ln in (folder / f"rows_{preset}.jsonl").read_text().splitlines() if ln.strip()]
        rows = [r for r in {r["key"]: r for r in rows}.values() if "candidates" in r]
        L += [f"**`{preset}`** ({sm['rows']} pairs; the other way acted on {sm['other_way']}).", "",
              "| class | pairs | rule chosen on the others | held out | without ZoomOut | ZoomOut kept |",
              "|---|---|---|---|---|---|"]
        for c, v in sm["loco"].items():
            L.append(f"| {c} | {v['pairs']} | {rule(v['rule'])} | {f(v['chosen'])} | {f(v['without'])} | {v['kept']} |")
        lp = sm["loco_pooled"]
        L += [f"| all, held out | {sm['rows']} | | **{f(lp['chosen'])}** | {f(lp['without'])} | |", ""]
        pooled = sm["pooled"]
        grid = ", ".join(f"{rule((float(k.split('/')[0]), float(k.split('/')[1])))} {f(v)}"
                         for k, v in pooled.items() if k.split("/")[1] == "inf")
        L += [f"Pooled over every pair, by margin (no slack): {grid}.", ""]
        L += [f"| set | pairs | without ZoomOut | with it (margin {ZOOMOUT_MARGIN:g}) |", "|---|---|---|---|"]
        for s_, v in sm["per_set"].items():
            L.append(f"| {s_} | {v['pairs']} | {f(v['without'])} | {f(v['shipped rule'])} |")
        extra = [r["timings"].get("zoomout", 0.0) + r["timings"].get("refine", 0.0) for r in rows]
        total = [r["timings"]["total"] for r in rows]
        moved = sorted(((r["candidates"]["zoomout"]["summary"]["within_0.05"] - r["candidates"]["run"]["summary"]["within_0.05"],
                         r["key"].replace("_to_", " -> ")) for r in rows
                        if zoomout_kept(r["candidates"], ZOOMOUT_MARGIN, ZOOMOUT_SLACK)), key=lambda t: t[0])
        worse = [f"{k} {d:+.1f}" for d, k in moved if d < -1]
        better = [f"{k} {d:+.1f}" for d, k in reversed(moved) if d > 1]
        L += ["", f"ZoomOut and its refinement took a median {statistics.median(extra):.1f} s of a median "
                  f"{statistics.median(total):.1f} s per pair (two pairs at a time: not speed figures). Where the "
                  f"rule as shipped for landmark starts keeps ZoomOut, % within 0.05 moved by more than a point on "
                  f"{len(better) + len(worse)} pairs: better {', '.join(better) or 'none'}; worse {', '.join(worse) or 'none'}.", ""]
    return L


def other_way_section(bench: Path, docs: Path | None = None) -> list[str]:
    """Stop 20: an unsure automatic map checked against the pair matched the other way (``other_way.py``)."""
    import json

    from other_way import CAP, replay, tally

    from icskm_core.confidence import LOW, OTHER_WAY

    sm = load_json(bench / "other_way" / "summary.json")
    if sm is None:
        return []
    rows = [json.loads(ln) for ln in (bench / "other_way" / "rows.jsonl").read_text().splitlines() if ln.strip()]
    rows = list({r["key"]: r for r in rows}.values())
    grid = sorted(float(t) for t in sm["all"])
    shipped = str(OTHER_WAY)
    L = ["## The other way: an unsure automatic map against the pair matched from the target", "",
         "`Options.other_way` (`default`, `accurate`, `thorough`): when the automatic map's confidence is below "
         f"`OTHER_WAY` = {OTHER_WAY}, the pair is matched again from the target to the source (its own automatic start, "
         "runs and adaptive effort; the spectra reused), that map is read back as source -> target and scored by the "
         "source's probes, and it is kept when the two disagree (agreement below `RIVALS`) and it is the more confident "
         "(`pipeline.other_way_wins`). `benchmarks/other_way.py` matched every pair of the development sets, the stress "
         f"set (but `moved`) and the two-people pairs of *Two people*, both ways, with the rule off, and the other way wherever the "
         f"map was below {CAP}, both maps scored against the truth (two people: at the 36 named points, *right* when the "
         "median landmark error is below 0.1; elsewhere *right* at 80 % within 0.05); the rule is replayed on them with "
         f"the engine's function, for each threshold t ({machine()}, two pairs at a time: the seconds are not speed "
         f"figures). *Silent*: wrong and not flagged (confidence at or above LOW = {LOW}). t = 0: never (the engine "
         "before this stop).", "",
         "| t | right | wrong | silent | right flagged | other way kept | % within 0.05 | seconds per pair |",
         "|---|---|---|---|---|---|---|---|"]
    for t in grid:
        a = sm["all"][str(t)]
        L.append(f"| {t:g}{' (shipped)' if str(t) == shipped else ''} | {a['right']} | {a['wrong']} | {a['silent']} | "
                 f"{a['right_flagged']} | {a['other_kept']} | {a['within_0.05']:.2f} | {a['seconds']:.0f} |")
    L += ["", "Per set, never (t = 0) and at the shipped t: right, silent, right flagged; % within 0.05; seconds per pair:",
          "", "| set | pairs | never | shipped |", "|---|---|---|---|"]
    f = lambda a: (f"{a['right']}, {a['silent']}, {a['right_flagged']}; {a['within_0.05']:.1f}; "  # noqa: E731
                   f"{a['seconds']:.0f} s")
    for name, v in sm["per_set"].items():
        L.append(f"| {name} | {v['0.0']['pairs']} | {f(v['0.0'])} | {f(v[shipped])} |")
    L += ["", "Leave one class out (the two-people pairs are two classes, one per direction): each class scored with the t that gives the *other* "
          "classes the most right maps, then the fewest silent ones, then the smallest t (the least time):", "",
          "| class | pairs | t chosen on the others | right (never -> chosen) | silent | right flagged | seconds per pair |",
          "|---|---|---|---|---|---|---|"]
    for c, v in sm["loco"].items():
        n = v["never"]
        L.append(f"| {c} | {v['pairs']} | {v['t']:g} | {n['right']} -> {v['right']} | {n['silent']} -> {v['silent']} | "
                 f"{n['right_flagged']} -> {v['right_flagged']} | {n['seconds']:.0f} -> {v['seconds']:.0f} |")
    best = sm["chosen_on_all"]
    dense_kept = sum(replay(r, float(shipped))["kept"] == "other" for r in rows if r["set"] != "cross")
    changed = {}
    for c, v in sm["loco"].items():
        mine = [r for r in rows if r["class"] == c]
        at = tally(mine, float(shipped))
        if (at["right"], at["silent"]) != (v["never"]["right"], v["never"]["silent"]):
            changed[c] = v
    L += ["", f"On every class together the same criterion chooses t = {best:g} (shipped: {OTHER_WAY:g}). " + (
          "At the shipped t the other way changes no map of the development and stress pairs (the two readings agree "
          "wherever it is made); it costs their time only. " if not dense_kept else
          f"At the shipped t it changes {dense_kept} of the development and stress pairs' maps (listed below); "
          "elsewhere there it costs time only. ")
          + ("The classes whose maps it changes at the shipped t, held out: " + "; ".join(
              f"*{c}* gets t = {v['t']:g} from the other classes (right {v['never']['right']} -> {v['right']}, silent "
              f"{v['never']['silent']} -> {v['silent']})" for c, v in changed.items()) + "." if changed else "")]
    kept = [(r, replay(r, float(shipped))) for r in rows]
    kept = [(r, g) for r, g in kept if g["kept"] == "other"]
    if kept:
        L += ["", f"Where the other way is kept at t = {OTHER_WAY} (% within 0.05, confidence, right; two people: the "
              "share of the named points within 0.05):", "",
              "| set | pair | this way | the other way | agreement |", "|---|---|---|---|---|"]
        for r, g in sorted(kept, key=lambda x: (x[0]["set"], x[0]["key"])):
            fw = r["forward"]
            L.append(f"| {r['set']} | {r['key'].replace('_to_', ' -> ')} | {fw['within_0.05']:.1f}, {fw['confidence']:.2f}, "
                     f"{'right' if fw['right'] else 'wrong'} | {g['within_0.05']:.1f}, {g['confidence']:.2f}, "
                     f"{'right' if g['right'] else 'wrong'} | {r['other']['agreement']:.2f} |")
    silent = [(r, g) for r in rows for g in [replay(r, float(shipped))] if not g["right"] and g["confidence"] >= LOW]
    if silent:
        L += ["", f"Still silent at t = {OTHER_WAY}: " + "; ".join(
            f"{r['set']} {r['key'].replace('_to_', ' -> ')} ({g['within_0.05']:.1f} % within 0.05, confidence "
            f"{g['confidence']:.2f}{', the other way ' + format(r['other']['within_0.05'], '.1f') + ' at ' + format(r['other']['confidence'], '.2f') if 'other' in r else ''})"
            for r, g in silent) + "."]
    assert tally(rows, float(shipped)) == sm["all"][shipped]  # the summary is this code's replay of these rows
    return L + [""]


def _cross_person_landmarks(sm: dict | None) -> list[str]:
    """Two people from K of their named points, ICSKM against pyFM's ZoomOut, scored at the other points."""
    import numpy as np

    if not sm or not sm["rows"]:
        return []
    K = sm["rows"][0]["landmarks"]
    by = {}
    for r in sm["rows"]:
        by.setdefault((r["source"], r["target"]), {})[r["method"]] = r
    f = lambda r: f"{r['median']:.3f}, {r['within_0.05']:.0f} / {r['within_0.1']:.0f}" if r else "not run"  # noqa: E731
    L = [f"From {K} of the 36 named points (a seeded draw per pair; `cross_person.py --landmarks {K} --pyfm`), scored at "
         f"the other {36 - K}: median landmark error, % within 0.05 / 0.1; ICSKM `default` (a landmark start) against "
         "pyFM's ZoomOut from the same landmarks:", "",
         "| pair | ICSKM | confidence | pyFM ZoomOut |", "|---|---|---|---|"]
    for (s, t), m in sorted(by.items()):
        ic = m.get("icskm")
        L.append(f"| {s} -> {t} | {f(ic)} | {ic['confidence']:.2f} | {f(m.get('pyfm-zoomout'))} |" if ic else
                 f"| {s} -> {t} | not run | | {f(m.get('pyfm-zoomout'))} |")
    both = [m for m in by.values() if "icskm" in m and "pyfm-zoomout" in m]
    if both:
        ge = lambda m, t: m["icskm"][f"within_{t}"] >= m["pyfm-zoomout"][f"within_{t}"]  # noqa: E731
        pooled = lambda meth, t: np.mean([e < t for m in both for e in m[meth]["errors"]]) * 100  # noqa: E731
        L += ["", f"ICSKM at or ahead of pyFM, pair by pair: at 0.05 on {sum(ge(m, '0.05') for m in both)} of "
              f"{len(both)} pairs, at 0.1 on {sum(ge(m, '0.1') for m in both)}, at both on "
              f"{sum(ge(m, '0.05') and ge(m, '0.1') for m in both)}. Pooled over the scored points, % within 0.05 / 0.1: "
              f"ICSKM {pooled('icskm', 0.05):.1f} / {pooled('icskm', 0.1):.1f}, pyFM {pooled('pyfm-zoomout', 0.05):.1f} / "
              f"{pooled('pyfm-zoomout', 0.1):.1f}. Wrong (median above {sm['right_below']}): ICSKM "
              f"{sum(m['icskm']['verdict'] != 'right' for m in both)}, pyFM "
              f"{sum(m['pyfm-zoomout']['verdict'] != 'right' for m in both)}."]
    return L


def stress_landmark_section(bench: Path, docs: Path | None = None) -> list[str]:
    """Stop 19: landmark starts on the stress set's remeshed targets (``landmark_counts.py --variant remeshed``)
    beside the same pairs and landmarks on the plain targets, and pyFM's ZoomOut on the remeshed targets."""
    import numpy as np

    remeshed = _landmark_rows(bench, "_remeshed")
    if not remeshed:
        return []
    from landmark_counts import zoomout_kept

    from icskm_core.pipeline import ZOOMOUT_MARGIN, ZOOMOUT_SLACK

    def shipped(r):
        """The map the shipped keep rule gives (rows made before the rule changed store both candidates)."""
        c = r.get("candidates")
        if not c or "descriptor_distance" not in c["run"]:
            return r["summary"]
        return c["zoomout" if zoomout_kept(c, ZOOMOUT_MARGIN, ZOOMOUT_SLACK) else "run"]["summary"]

    key = lambda r: (r["source"], r["target"], r["count"])  # noqa: E731
    plain = {key(r): shipped(r) for r in _landmark_rows(bench, "") if r["method"] == "icskm"}
    def kept(r):
        """The candidate the shipped rule keeps (the row's own ``kept`` is the rule's of the code that ran it)."""
        c = r.get("candidates")
        if not c or "descriptor_distance" not in c["run"]:
            return r.get("kept", "-")
        return "zoomout" if zoomout_kept(c, ZOOMOUT_MARGIN, ZOOMOUT_SLACK) else "run"

    ours = sorted((dict(r, summary=shipped(r), kept=kept(r)) for r in remeshed if r["method"] == "icskm"), key=key)
    pyfm = {key(r): r["summary"] for r in remeshed if r["method"] == "pyfm-zoomout"}
    f = lambda s: f"{s['within_0.025']:.1f} / {s['within_0.05']:.1f}" if s else "not run"  # noqa: E731
    L = ["## Landmark starts on remeshed targets", "",
         "The same landmark starts as above (`default`, one run from the landmarks' start and the ZoomOut candidate, "
         "the shipped keep rule; the same nested draw of 3, 5, 10, 20, 50 landmarks) with the target remeshed "
         "isotropically (`benchmarks/landmark_counts.py --variant remeshed`: the stress set's target, no shared "
         "triangulation, the truth and each landmark's partner through the nearest vertex). *plain*: the same pair "
         "and landmarks on the original target (the section above, the shipped rule replayed); pyFM ZoomOut from the same "
         f"landmarks on the remeshed target. % within 0.025 / 0.05 ({machine()}, two runs at a time).", "",
         "| pair | landmarks | plain | remeshed | pyFM ZoomOut, remeshed | exact at the landmarks (both ways) | kept |",
         "|---|---|---|---|---|---|---|"]
    for r in ours:
        both = min(r["exact_xy"], r["exact_yx"] if r["exact_yx"] is not None else 1.0)  # pyFM has no inverse map
        L.append(f"| {r['source']} -> {r['target']} | {r['count']} | {f(plain.get(key(r)))} | {f(r['summary'])} | "
                 f"{f(pyfm.get(key(r)))} | {100 * both:.0f} % | {r.get('kept', '-')} |")
    by = {}
    for r in ours:
        by.setdefault((r["source"], r["target"]), []).append((r["count"], r["summary"]["within_0.05"]))
    falls = []
    for v in by.values():
        w = [x for _, x in sorted(v)]
        falls += [a - b for a, b in zip(w, w[1:])]
    exact = sum(min(r["exact_xy"], r["exact_yx"] if r["exact_yx"] is not None else 1.0) == 1.0 for r in ours)
    L += ["", f"Every landmark maps to its partner in both maps in {exact} of {len(ours)} cells. Largest fall of % "
          f"within 0.05 from one count to the next on the remeshed targets: {max(falls, default=0.0):.1f} points."]
    drop = [plain[key(r)]["within_0.05"] - r["summary"]["within_0.05"] for r in ours if key(r) in plain]
    if drop:
        L.append(f"Plain minus remeshed, % within 0.05: median {np.median(drop):.1f}, largest {max(drop):.1f} points "
                 f"({sum(d > 3 for d in drop)} of {len(drop)} cells more than 3 points).")
    ahead = [r for r in ours if key(r) in pyfm]
    ge = lambda r, t: r["summary"][f"within_{t}"] >= pyfm[key(r)][f"within_{t}"]  # noqa: E731
    if ahead:
        L.append(f"Against pyFM ZoomOut on the remeshed targets: at or ahead at 0.05 in {sum(ge(r, '0.05') for r in ahead)} "
                 f"of {len(ahead)} cells, at 0.025 in {sum(ge(r, '0.025') for r in ahead)}, at both in "
                 f"{sum(ge(r, '0.05') and ge(r, '0.025') for r in ahead)}.")
    from landmark_counts import zoomout_rules

    scored = lambda rs: [r for r in rs if r.get("candidates") and "descriptor_distance" in r["candidates"]["run"]]  # noqa: E731
    rem = scored(r for r in remeshed if r["method"] == "icskm")
    both = rem + scored(r for r in _landmark_rows(bench, "") + _landmark_rows(bench, "_wide") if r["method"] == "icskm")
    shipped_rule = f"{ZOOMOUT_MARGIN}/{ZOOMOUT_SLACK}"
    for name, rs in (("these remeshed cells", rem), ("these and the plain cells of the section above", both)):
        z = zoomout_rules(rs)
        best, top = max(z["pooled"].items(), key=lambda kv: (kv[1][0] + kv[1][1], kv[1][0]))  # the LOCO criterion
        f2 = lambda x: f"{x[0]:.2f} / {x[1]:.2f}"  # noqa: E731
        L.append(f"The ZoomOut keep rule replayed on {name} ({len(rs)}): shipped {f2(z['pooled'][shipped_rule])} % within "
                 f"0.05 / 0.025, never kept {f2(z['pooled']['inf/inf'])}, the best of the grid (margin, slack "
                 f"{best.replace('/', ', ')}) {f2(top)}; leave one class out, chosen: " + ", ".join(
                     f"{c} {v['rule'][0]:g}, {v['rule'][1]:g}" for c, v in z["loco"].items()) + ".")
    return L + [""]


def header() -> str:
    """The block's first line: the machine, and which sections which stop's code measured."""
    return ("_The sections below were measured on 2 cores, Intel(R) Xeon(R) Processor, 24 GB RAM, except those "
            f"re-measured at stops 12 to 24, on {machine()}; the runs two at a time or more (seconds are not speed "
            "figures). Measured at stop 24, with the shipped code and `Options.auto_zoomout` on (off in every preset): "
            "*ZoomOut beside an automatic run* (`accurate`, the 45 TOSCA and 10 SCAPE pairs). Measured at stop 23, with a landmark start's ZoomOut begun at the run's map (`ZOOMOUT_FROM`, "
            "`ZOOMOUT_K0`): *Landmark starts: ZoomOut beside the runs* (the subset at every count; its *every pair at 5 "
            "landmarks* table is not re-measured) and *Landmark starts on remeshed targets* (the automatic path and warm "
            "starts unchanged). Measured at stop 22, with ZoomOut from the landmarks' start on every vertex and its keep "
            "rule chosen again (`zoomout.SAMPLES`, `ZOOMOUT_MARGIN`, `ZOOMOUT_SLACK`): the two sections' figures quoted "
            "as stop 22's, and the 85 pairs at 5 landmarks in README. "
            "Measured at stop 20: *The other way* (an unsure automatic map checked against the pair matched "
            "from the target, `Options.other_way`); every other section was measured before it, and on the two-people "
            "pairs *The other way* supersedes *Two people*'s automatic table (the same forward runs; where the other way is "
            "kept, and what it changed, is listed there). Measured at stop 19, with a disagreeing run counted in the confidence only when it is at least "
            "as confident as the map kept: *Two people* and *Landmark starts on remeshed targets*; the flag table of "
            "*Adaptive effort* and its agreement replay re-score the same stored runs with that rule (it changes no run "
            "and no map, only the final confidence). Measured at stop 18, with a landmark start read twice (ZoomOut from the landmarks beside the "
            "runs, `Options.landmark_zoomout`, then on a 5000-vertex sample): the "
            "sections *Landmarks as constraints* and *ICSKM against pyFM ZoomOut* below it are the landmark start before "
            "that candidate (its *runs* column), and warm starts (the studio's loop) and automatic starts are unchanged. "
            "Measured at stop 17, with the code of stop 16 and the landmark misfit used from 3 landmarks on "
            "(`MISFIT_LANDMARKS`, which changes none of stop 16's loop steps): *The loop on remeshed targets*, on noisy and on coarse ones, and *How finely confidence ranks two maps of one reading* (from the effort rows of stop 12 and 15). "
            "Re-measured at stop 16, with a warm start's map given refined as a candidate of its own "
            "(`_Matcher._given_kept`): *The studio's loop* (the 18 TOSCA pairs that add landmarks and the two SCAPE "
            "pairs; the 27 TOSCA pairs whose automatic map is already at 95 % within 0.05 run no warm start, so their "
            "rows are stop 13's). Re-measured at stop 15, with the careful probe of a mirror image in the init: the SCAPE and "
            "extra SCAPE rows of *Adaptive effort* (its TOSCA and stress rows are stop 12's: the careful probe makes no "
            "runner-up start on any of those pairs, so their starts, seeds and runs are unchanged, *Where the careful "
            "probe of a mirror image acts*). Re-measured at stop 14, with the shipped code (the engine unchanged since stop 12): `thorough` "
            "and the 5-landmark `default` on the 45 TOSCA pairs (end of *Adaptive effort*). "
            "Re-measured at stop 13: *The studio's loop*, now on all 45 TOSCA pairs (stop 12 ran 28 and was "
            "stopped for time; stop 13 ran the other 17 with the same code, which is still the shipped code) and the "
            "two SCAPE pairs turned front to back (stop 12's runs), beside the same loop with a variant tried at stop "
            "13 and reverted (`ba7869e`). "
            "Re-measured at stop 12: *Adaptive effort* (a mirror image turned around by the target's symmetry is only "
            "a runner-up start, never the chosen one); the automatic path has not changed since. The other sections "
            "were measured at stops 9 and 10: the confidence section's single runs and its preset-as-shipped runs use "
            "the automatic init as it was before stop 11 (on SCAPE mesh027 -> mesh005 it now ends right, so those "
            "figures are not the current engine's there); the landmark-count sections run from landmark starts with "
            "one run (`max_runs=1`), which stops 11 to 13 did not change. Rows above this block that use landmarks "
            "(the 5-landmark rows, the non-isometric pairs) were measured at `03d4dc4`, before landmarks became "
            "constraints, and the `accurate` and `thorough` rows before adaptive effort: stop 14 re-measured `thorough` "
            "(automatic init) and the 5-landmark `default`, beside the rows they stand for (end of *Adaptive effort*); "
            "the others are not re-measured yet._")


def block(bench: Path) -> str:
    docs = ROOT / "docs"
    docs.mkdir(exist_ok=True)
    L = [BEGIN, "", header()]
    L += (confidence_section(bench, docs) + effort_section(bench) + careful_section(bench) + rerun_section(bench)
          + landmark_rerun_section(bench) + other_way_section(bench, docs) + cross_person_section(bench, docs)
          + auto_zoomout_section(bench, docs) + zoomout_section(bench, docs)
          + stress_landmark_section(bench, docs)
          + landmark_sections(bench, docs))
    return "\n".join(L + [END])


def write(bench: Path) -> None:
    replace_block(BEGIN, END, block(bench), "generalisation")


SECTIONS = {"effort": ("## Adaptive effort", lambda bench, docs: effort_section(bench) + careful_section(bench)
                        + rerun_section(bench) + landmark_rerun_section(bench)),
            "loop": ("## The studio's loop", loop_section),
            "zoomout": ("## Landmark starts: ZoomOut", zoomout_section),
            "stress_landmarks": ("## Landmark starts on remeshed targets", stress_landmark_section,
                                 "## Landmarks as constraints"),
            "cross_person": ("## Two people", cross_person_section, "## Landmark starts: ZoomOut"),
            "other_way": ("## The other way", other_way_section, "## Two people"),
            "auto_zoomout": ("## ZoomOut beside an automatic run", auto_zoomout_section, "## Landmark starts: ZoomOut")}


def write_sections(bench: Path, names: list[str]) -> None:
    """Only the named sections (``SECTIONS``), each up to the next heading: for a stop that re-measured them alone
    (the other sections' outputs need not be at hand)."""
    from icskm_core.io import atomic_write_text

    path = ROOT / "BENCHMARKS.md"
    lines = path.read_text().split("\n")
    for name in names:
        heading, make, *before = SECTIONS[name]
        head = next((i for i, ln in enumerate(lines) if ln.startswith(heading)), None)
        if head is None:  # a section new at this stop: it goes before the one it precedes in block()
            head = end = next(i for i, ln in enumerate(lines) if ln.startswith(before[0]))
        else:
            end = next(i for i in range(head + 1, len(lines)) if lines[i].startswith("## ") or lines[i] == END)
        new = make(bench, ROOT / "docs")
        if not new:
            raise SystemExit(f"no {name} summary under {bench}")
        lines = lines[:head] + new + lines[end:]
    first = lines.index(BEGIN) + 2  # the block's header says which stop measured which section
    if lines[first].startswith("_The sections below were measured on"):
        lines[first] = header()
    atomic_write_text(path, "\n".join(lines))


if __name__ == "__main__":
    out = Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "bench-out")
    only = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--only=")), None)
    write_sections(out, only.split(",")) if only else write(out)
