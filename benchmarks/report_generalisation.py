"""BENCHMARKS.md's block on generalisation: the confidence, the stress set, landmarks as constraints.

Reads the outputs of ``confidence_calibration.py``, ``stress_set.py``,
``landmark_counts.py``, ``landmark_check.py`` and ``landmark_loop.py`` under
OUT_DIR, writes the plots to ``docs/`` and replaces the block between the
markers below in BENCHMARKS.md (``make_report.py`` calls it too, so a full
regeneration keeps it).

Usage: python benchmarks/report_generalisation.py OUT_DIR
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
        L += ["With the `default` preset as shipped (`max_runs=3`: the automatic init's runner-up starts are always run "
              "and their agreement is part of the confidence; more runs while the best is unsure), every pair run "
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
            acc = [r for r in accurate["rows"] if r["method"] == "icskm"]
            L += ["", "The `accurate` preset (the polish, which keeps the landmarks too) at 50 landmarks, w 1, s 0.05: "
                  + ", ".join(f"{r['source']} -> {r['target']} {r['summary']['within_0.025']:.1f} / "
                              f"{r['summary']['within_0.05']:.1f}" for r in acc) + "."]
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
    loop = load_json(bench / "landmark_loop" / "summary.json")
    if loop is not None:
        L += ["## The studio's loop: add a landmark where the map is worst, run again", "",
              f"`benchmarks/landmark_loop.py`, `{loop['preset']}` preset: the automatic map, then ten times the worst "
              "of the 1024 protocol samples becomes a landmark (with its true partner) and the match runs again, "
              "warm-started from the map shown. % within 0.05 after each landmark:", "",
              "| pair | " + " | ".join(str(i) for i in range(len(loop["pairs"][0]["steps"]))) + " |",
              "|---|" + "---|" * len(loop["pairs"][0]["steps"])]
        for r in loop["pairs"]:
            L.append(f"| {r['source']} -> {r['target']} | " + " | ".join(f"{s['within_0.05']:.1f}" for s in r["steps"]) + " |")
        L += [""] + _figure(bench / "landmark_loop" / "landmark_loop.png", docs, "landmark_loop.png",
                            "% within 0.05 against landmarks added")
        L.append("")
    return L


def block(bench: Path) -> str:
    docs = ROOT / "docs"
    docs.mkdir(exist_ok=True)
    L = [BEGIN, "", f"_The sections below were measured at this stop on {machine()}, the runs two at a time, "
         "with the committed code; seconds are not speed figures. Rows above this block that use landmarks (the "
         "5-landmark rows, the non-isometric pairs) were measured at `03d4dc4`, before landmarks became constraints, "
         "and the `accurate` and `thorough` rows before adaptive effort: they are not re-measured yet. The `default` "
         "automatic-init figures are re-measured below (the same 80.6 / 94.4 / 99.0 on the 45 TOSCA pairs)._", ""]
    L += confidence_section(bench, docs) + landmark_sections(bench, docs)
    return "\n".join(L + [END])


def write(bench: Path) -> None:
    replace_block(BEGIN, END, block(bench), "generalisation")


if __name__ == "__main__":
    write(Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "bench-out"))
