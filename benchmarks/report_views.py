"""BENCHMARKS.md's block of this stop: the quality map, textures, latency with textures, and ICSKM against
pyFM ZoomOut from the same landmarks (the paper's Fig. 3 counts, TOSCA subset and SCAPE).

Reads ``quality/summary.json`` (``quality_map.py``), the ``studio_latency*.json``
files (``studio_latency.py``) and ``landmark_counts/rows_*.jsonl``
(``landmark_counts.py --pyfm``) under OUT_DIR and
replaces the block between the markers below in BENCHMARKS.md
(``make_report.py`` calls it too).

Usage: python benchmarks/report_views.py OUT_DIR
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, load_json, replace_block  # noqa: E402

BEGIN, END = "<!-- views: begin (benchmarks/report_views.py) -->", "<!-- views: end -->"


def quality_section(q: dict) -> list[str]:
    L = ["## The quality map (no truth needed) and textures through the maps", "",
         f"_{q['machine']}; `benchmarks/quality_map.py`, `default` maps (automatic init) of {len(q['pairs'])} TOSCA "
         "pairs._", "",
         "A target vertex is *bad* when its geodesic error (the studio's error map) is over "
         f"{q['threshold']}. The quality map is `distortion.LocalStretch`; its radius was chosen leave one class "
         "out by the area under the ROC curve of the stretch for bad vertices:", "",
         "| held-out class | radius chosen on the others | AUC on the held-out class |", "|---|---|---|"]
    L += [f"| {r['class']} | {r['radius']} | {r['auc']:.3f} |" for r in q["loco"]]
    L += ["", "Pooled AUC by radius (every class): " + ", ".join(f"{r}: {v:.3f}" for r, v in q["pooled_auc"].items())
          + f". Shipped: {q['shipped_radius']}.", "",
          f"Stretch (median / 90th percentile): right vertices {q['stretch_quantiles']['good'][0]:.2f} / "
          f"{q['stretch_quantiles']['good'][1]:.2f}, bad ones {q['stretch_quantiles']['bad'][0]:.2f} / "
          f"{q['stretch_quantiles']['bad'][1]:.2f} (the colour bar spans 0-1). It finds tears and jumps of a map; "
          "a region carried whole to a wrong place (a mirrored limb) stretches only at its border, hence the "
          "cat's 0.66.", ""]
    if q.get("torn_cells"):
        L += ["Torn checker cells (8 x 8, cylindrical coordinates): the share of triangles whose texture "
              "coordinates span more than one cell, on the source itself and on the target through the map.", "",
              "| pair | source | target | target vertices over 0.05 |", "|---|---|---|---|"]
        L += [f"| {r['pair']} | {100 * r['source']:.2f} % | {100 * r['target']:.2f} % | {100 * r['bad_share']:.1f} % |"
              for r in q["torn_cells"]]
        L += [""]
    return L


def latency_section(bench: Path) -> list[str]:
    rows = []
    for name, what in (("studio_latency", "vertex colours, Run 0.1 s after the window opens"),
                       ("studio_latency_settle2", "vertex colours, Run 2 s after"),
                       ("studio_latency_texture_settle2", "checkerboard image, Run 2 s after")):
        r = load_json(bench / f"{name}.json")
        if r is not None:
            rows.append(f"| {what} | {r['iterations']} | {r['max_gui_block_ms']:.0f} | {r['max_update_ms']:.0f} | "
                        f"{r['median_update_ms']:.0f} |")
    if not rows:
        return []
    m = load_json(bench / "studio_latency.json") or {}
    note = ""
    if m.get("longest_stalls"):
        st = m["longest_stalls"][0]
        later = [x["ms"] for x in m["longest_stalls"][1:]]
        note = (f" In the first row the longest stall ({st['ms']:.0f} ms) is at {st['at_s']:.1f} s, "
                f"{'with no update inside' if not st['updates_inside'] else 'during an update'}: Run was pressed 0.1 s "
                "after the window opened, so the window's own first paint (both views) falls inside the measure; "
                f"the next longest are {', '.join(f'{x:.0f}' for x in later[:3])} ms.")
    return ["## The studio's latency with textures", "",
            f"_{m.get('machine', '')}; `benchmarks/studio_latency.py` (david0 -> david12, 52k vertices, `paper` preset, "
            "Mesa llvmpipe under Xvfb; the run's updates draw david12's 15k-triangle stand-in, as before)._", "",
            "| target shows | iterations | GUI thread blocked, max (ms) | update, max (ms) | update, median (ms) |",
            "|---|---|---|---|---|", *rows, "",
            "Targets: blocked < 100 ms, updates < 50 ms." + note, ""]


def _shipped(r: dict, preset: str = "default") -> bool:
    return (r["method"] == "icskm" and r["preset"] == preset and r["weight"] == 1.0 and r["width"] == 0.05
            and r.get("rule", "fixed") == "fixed")


def landmark_section(bench: Path) -> list[str]:
    import json

    L = []
    for data in ("tosca", "scape"):
        f = bench / "landmark_counts" / f"rows_{data}.jsonl"
        if not f.exists():
            continue
        rows = [json.loads(x) for x in f.read_text().splitlines() if x.strip()]
        ours = {(r["source"], r["target"], r["count"]): r["summary"] for r in rows if _shipped(r)}
        peer = {(r["source"], r["target"], r["count"]): r["summary"] for r in rows if r["method"] == "pyfm-zoomout"}
        polished = {(r["source"], r["target"], r["count"]): r["summary"] for r in rows if _shipped(r, "accurate")}
        both = sorted(set(ours) & set(peer))
        cells = sorted({c for c in ours if c[:2] in {b[:2] for b in both}} | set(both)) if both else sorted(ours)
        if not cells:
            continue
        m = json.loads((bench / "landmark_counts" / f"summary_{data}_default.json").read_text())["machine"] \
            if (bench / "landmark_counts" / f"summary_{data}_default.json").exists() else ""
        L += [f"## Landmarks: ICSKM against pyFM ZoomOut from the same landmarks ({data.upper()})", "",
              f"_{m}; `benchmarks/landmark_counts.py --pyfm`: nested random ground-truth landmarks (the first 3, 5, "
              "10, 20, 50 of one seeded draw per pair); ICSKM `default` with the shipped landmark features (w 1, "
              "s 0.05), one run from the landmarks' start; pyFM: WKS with the landmarks, a 30 x 30 map, ZoomOut "
              "to 200 (`bench.pyfm_zoomout`); % within 0.025 / 0.05, the same evaluator._", "",
              "| pair | landmarks | ICSKM | ICSKM `accurate` | pyFM ZoomOut |", "|---|---|---|---|---|"]
        cell = lambda v: f"{v['within_0.025']:.1f} / {v['within_0.05']:.1f}" if v else "not run"  # noqa: E731
        for c in cells:
            L.append(f"| {c[0]} -> {c[1]} | {c[2]} | {cell(ours[c])} | {cell(polished.get(c))} | {cell(peer.get(c))} |")
        ahead = sum(ours[c]["within_0.05"] >= peer[c]["within_0.05"] for c in both)
        ahead2 = sum(ours[c]["within_0.025"] >= peer[c]["within_0.025"] for c in both)
        pairs = sorted({c[:2] for c in ours})
        drops = []
        for p in pairs:
            seq = [ours[(p[0], p[1], n)]["within_0.05"] for n in (3, 5, 10, 20, 50) if (p[0], p[1], n) in ours]
            drops.append(max([0.0] + [x - y for x, y in zip(seq, seq[1:])]))
        at50 = [ours[(p[0], p[1], 50)]["within_0.05"] for p in pairs if (p[0], p[1], 50) in ours]
        L += ["", f"ICSKM at or ahead of pyFM at 0.05 in {ahead} of {len(both)} (pair, count) cells, at 0.025 in "
              f"{ahead2}; the largest fall of ICSKM's % within 0.05 from one count to the next: {max(drops):.1f} points; "
              f"at 50 landmarks {min(at50):.1f} to {max(at50):.1f} % within 0.05 (the issue's floor is 99 on every "
              "pair)." if at50 else ""]
        both_acc = [c for c in both if c in polished]
        if both_acc:
            L += ["", f"`accurate` (`default` and the bijective polish, which keeps the landmarks too) at or ahead of pyFM "
                  f"at 0.05 in {sum(polished[c]['within_0.05'] >= peer[c]['within_0.05'] for c in both_acc)} of "
                  f"{len(both_acc)} cells, at 0.025 in "
                  f"{sum(polished[c]['within_0.025'] >= peer[c]['within_0.025'] for c in both_acc)}; at both in "
                  f"{sum(min(polished[c][k] - peer[c][k] for k in ('within_0.025', 'within_0.05')) >= 0 for c in both_acc)} "
                  f"(`default`: {sum(min(ours[c][k] - peer[c][k] for k in ('within_0.025', 'within_0.05')) >= 0 for c in both_acc)})."]
        L.append("")
    return L


def block(bench: Path) -> str:
    L = [BEGIN, ""]
    q = load_json(bench / "quality" / "summary.json")
    if q:
        L += quality_section(q)
    L += latency_section(bench)
    L += landmark_section(bench)
    return "\n".join(L + [END])


def write(bench: Path) -> None:
    replace_block(BEGIN, END, block(bench), "views")


if __name__ == "__main__":
    write(Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "bench-out"))
