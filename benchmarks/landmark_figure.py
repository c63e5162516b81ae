"""The paper's Fig. 3 from stored ``landmark_counts.py`` rows: % within 0.025 and 0.05 against the number of landmarks.

Every ICSKM row that scored all its candidates against the truth (``candidates``: the run, ZoomOut and, with
``Options.landmark_fit``, the descriptor map) gives the figure of the candidate the engine's keep rules choose
(``pipeline.ZOOMOUT_MARGIN``, ``ZOOMOUT_SLACK``, ``FIT_MARGIN``, the constants imported, not copied), so rows run with
other margins replay exactly.  Rows without candidates give their own final map.  pyFM ZoomOut rows from the same
landmarks (``--pyfm``) are drawn where they are, as the mean over the pairs that have them (annotated when that is
not every pair of the panel; the printed figures give ICSKM on the same pairs).  A later row of a cell replaces an earlier one.

Usage:
  python benchmarks/landmark_figure.py OUT.png ROWS.jsonl [ROWS.jsonl ...] [--pairs FILE ...]

Prints, per data set and count, the mean over the pairs with every count, and per pair the largest fall of % within
0.05 from one count to the next (the issue's bar: at most 1 point).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine  # noqa: E402


def kept_summary(row: dict) -> dict:
    """The summary of the map the shipped keep rules choose among the row's scored candidates."""
    from icskm_core.pipeline import FIT_MARGIN, ZOOMOUT_MARGIN, ZOOMOUT_SLACK, zoomout_wins

    c = row.get("candidates")
    if not c or "zoomout" not in c:
        return row["summary"]
    z, r = c["zoomout"], c["run"]
    before = z if zoomout_wins(z["confidence"], r["confidence"], z.get("descriptor_distance"),
                               r.get("descriptor_distance"), ZOOMOUT_MARGIN, ZOOMOUT_SLACK) else r
    fit = c.get("fit")
    return (fit if fit is not None and fit["confidence"] >= before["confidence"] + FIT_MARGIN else before)["summary"]


def cells(paths: list[str]) -> tuple[dict, dict]:
    """``({(source, target, count): summary} for ICSKM, the same for pyFM ZoomOut)``, plain targets only."""
    icskm, pyfm = {}, {}
    for p in paths:
        for line in Path(p).read_text().splitlines():
            r = json.loads(line)
            if r.get("variant"):
                continue
            key = (r["source"], r["target"], r["count"])
            if r["method"] == "pyfm-zoomout":
                pyfm[key] = r["summary"]
            elif r["method"] == "icskm":
                icskm[key] = kept_summary(r)
    return icskm, pyfm


def main() -> None:
    import numpy as np

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("rows", nargs="+")
    ap.add_argument("--pairs", action="append", default=[], help="only these pairs (files of 'source target' lines)")
    a = ap.parse_args()
    icskm, pyfm = cells(a.rows)
    keep = {tuple(ln.split()[:2]) for f in a.pairs for ln in Path(f).read_text().splitlines() if ln.strip()}
    pairs = sorted({k[:2] for k in icskm if not keep or k[:2] in keep})
    counts = sorted({k[2] for k in icskm})
    full = [p for p in pairs if all((*p, c) in icskm for c in counts)]
    print(f"{len(full)} of {len(pairs)} pairs have every count {counts}; {machine()}")
    sets = {"TOSCA": [p for p in full if not p[0].startswith("mesh")], "SCAPE": [p for p in full if p[0].startswith("mesh")]}
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.5, 3.6), dpi=110)
    for i, (name, ps) in enumerate(sets.items()):
        ax = fig.add_subplot(1, 2, i + 1)
        for t, style in (("0.025", "--"), ("0.05", "-")):
            m = [np.mean([icskm[(*p, c)][f"within_{t}"] for p in ps]) if ps else np.nan for c in counts]
            ax.plot(counts, m, style, marker="o", color="C0", label=f"ICSKM, within {t}")
            print(f"{name} ({len(ps)} pairs) ICSKM within {t}: " + ", ".join(f"{c}: {v:.1f}" for c, v in zip(counts, m)))
            for c in counts:
                both = [p for p in ps if (*p, c) in pyfm]  # pyFM where it was run; ICSKM on the same pairs beside it
                if both:
                    q = np.mean([pyfm[(*p, c)][f"within_{t}"] for p in both])
                    ax.plot([c], [q], "s", color="C1", mfc="none" if t == "0.025" else "C1",
                            label=f"pyFM ZoomOut, within {t}" if c == min(k[2] for k in pyfm if k[:2] in both) else None)
                    if len(both) < len(ps):
                        ax.annotate(f"{len(both)} of {len(ps)}", (c, q), fontsize=6, xytext=(4, -8), textcoords="offset points")
                    print(f"  pyFM ZoomOut within {t} at {c} on {len(both)} of these pairs: {q:.1f} "
                          f"(ICSKM on the same pairs {np.mean([icskm[(*p, c)][f'within_{t}'] for p in both]):.1f})")
        ax.set_xscale("log")
        ax.minorticks_off()
        ax.set_xticks(counts, [str(c) for c in counts])
        ax.set_xlabel("ground-truth landmarks")
        ax.set_ylabel("% of samples")
        ax.set_title(f"{name}, {len(ps)} pairs", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(a.out)
    falls = []
    for p in full:
        v = [icskm[(*p, c)]["within_0.05"] for c in counts]
        f = max((v[j] - v[j + 1], counts[j], counts[j + 1]) for j in range(len(v) - 1))
        if f[0] > 1:
            falls.append(f"{p[0]} -> {p[1]} {f[0]:.1f} ({f[1]} -> {f[2]})")
    print(f"falls of more than 1 point: {len(falls)}" + "".join(f"\n  {x}" for x in falls))


if __name__ == "__main__":
    main()
