"""How well the landmark consistency check tells bad pairs from good ones.

On every benchmark pair, with the benchmark's own landmarks (``.pid``,
the truth across poses), three landmark sets are checked:
``clean`` (all true), ``swapped`` (the targets of two random landmarks
exchanged) and ``mirrored`` (one landmark's target replaced by its
left-right partner from ``.sym.info``).  Per landmark the misfit of
:func:`icskm_core.anchors.inconsistent_landmarks` is recorded, so any rule
(a threshold on the misfit, a ratio to the median) can be scored: false
alarms on the clean sets, bad pairs found on the others.  The rule in
``anchors.py`` is then chosen leave-one-class-out.

The rule is chosen leave-one-class-out: for each class, among thresholds
``above`` x ratios, the rule that finds the most bad pairs on the *other*
classes while alarming on at most :data:`MAX_CLEAN_ALARMS` of their clean
sets; the class is then scored with it.

Usage: python benchmarks/landmark_check.py OUT_DIR   (re-analyses OUT_DIR/landmark_check.json if present)
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402


ABOVE = (0.1, 0.15, 0.2, 0.25, 0.3)
RATIOS = (2.0, 3.0, 4.0)
MAX_CLEAN_ALARMS = 0.1  # share of clean landmark sets with any alarm


def score(rows, above, ratio) -> dict:
    import numpy as np

    out = {"clean_sets": 0, "clean_sets_alarmed": 0, "false_alarms": 0, "true_pairs": 0,
           "swapped_found": 0, "swapped": 0, "mirrored_found": 0, "mirrored": 0}
    for r in rows:
        m = np.asarray(r["relative"])
        sus = (m > above) & (m > ratio * np.median(m))
        bad = np.zeros(len(m), bool)
        bad[r["bad"]] = True
        out["false_alarms"] += int((sus & ~bad).sum())
        out["true_pairs"] += int((~bad).sum())
        if r["case"] == "clean":
            out["clean_sets"] += 1
            out["clean_sets_alarmed"] += int(sus.any())
        else:
            out[f"{r['case']}_found"] += int((sus & bad).sum())
            out[r["case"]] += int(bad.sum())
    return out


def loco(rows) -> dict:
    classes = sorted({r["class"] for r in rows})
    table = {}
    for c in classes:
        others = [r for r in rows if r["class"] != c]
        ok = [(a, q) for a in ABOVE for q in RATIOS
              if (lambda s: s["clean_sets_alarmed"] <= MAX_CLEAN_ALARMS * s["clean_sets"])(score(others, a, q))]
        best = max(ok or [(ABOVE[-1], RATIOS[-1])],
                   key=lambda aq: (lambda s: (s["swapped_found"] + s["mirrored_found"], -s["false_alarms"]))(score(others, *aq)))
        table[c] = {"rule": {"above": best[0], "ratio": best[1]}, **score([r for r in rows if r["class"] == c], *best)}
    return table


def analyse(rows) -> dict:
    from icskm_core.anchors import SUSPECT_ABOVE, SUSPECT_RATIO

    return {"loco": loco(rows), "shipped_rule": {"above": SUSPECT_ABOVE, "ratio": SUSPECT_RATIO},
            "shipped": score(rows, SUSPECT_ABOVE, SUSPECT_RATIO)}


def main() -> None:
    import json

    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
    f = out / "landmark_check.json"
    if f.exists():
        rows = json.loads(f.read_text())["rows"]
    else:
        rows = measure()
    result = {"machine": machine(), **analyse(rows), "rows": rows}
    write_json(f, result)
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=1))


def measure() -> list:
    import numpy as np

    from icskm_core import read_mesh
    from icskm_core.anchors import Anchors, misfits
    from icskm_core.bench import Dataset, landmark_flip, read_sym_info
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.io import read_pid

    rows = []
    for name in ("tosca", "scape"):
        ds = Dataset.open(data_dir() / name)
        dist = {}

        def fields(mesh_name):
            if mesh_name not in dist:
                m = read_mesh(ds.mesh_path(mesh_name))
                pid = read_pid(ds.landmark_file(mesh_name, ".pid"))
                solver = DistanceSolver(m.V, m.F)
                dist[mesh_name] = (pid, np.stack([solver.from_vertex(int(v)) for v in pid], 1) / np.sqrt(m.area))
            return dist[mesh_name]

        for s, t in ds.pairs():
            px, Dx = fields(s)
            py, Dy = fields(t)
            sym_pairs, _ = read_sym_info(ds.landmark_file(t, ".sym.info"))
            flip = landmark_flip(len(py), sym_pairs)
            rng = np.random.default_rng(len(rows))
            idx = np.arange(len(px))
            cases = {"clean": (idx.copy(), [])}
            a, b = rng.choice(len(px), 2, replace=False)
            sw = idx.copy()
            sw[[a, b]] = sw[[b, a]]
            cases["swapped"] = (sw, [int(a), int(b)])
            sided = np.flatnonzero(flip != idx)
            c = int(rng.choice(sided))
            mi = idx.copy()
            mi[c] = flip[c]
            cases["mirrored"] = (mi, [c])
            for case, (tgt_idx, bad) in cases.items():
                # distances among landmarks only: the anchors' fields at the landmark vertices
                anchors = Anchors(np.stack([px, py[tgt_idx]], 1), Dx, Dy[:, tgt_idx])
                m = misfits(anchors)
                rows.append({"data": name, "class": re.sub(r"\d+$", "", s), "pair": f"{s}_to_{t}", "case": case,
                             "bad": bad, "misfit": [round(float(v), 5) for v in m["absolute"]],
                             "relative": [round(float(v), 5) for v in m["relative"]]})
        print(f"{name}: {len(ds.pairs())} pairs", file=sys.stderr)
    return rows


if __name__ == "__main__":
    main()
