"""Issue 4's responsiveness figures: the studio running david0 -> david12 (52k vertices).

A 10 ms QTimer on the GUI thread records the longest gap between its ticks
while the worker runs (the longest time the GUI thread was blocked), and the
window records how long each per-iteration update took to render.
Run under a display (e.g. xvfb-run).

With ``--texture checker`` (or uvgrid) the target shows the image carried
through each iteration's map (per-corner texture coordinates), and the
figures go to ``studio_latency_texture.json``.

``--settle S``: Run is pressed S seconds after the window is shown (default
0.1 s, when the window's own first paint still falls inside the measure).

Usage: xvfb-run -a python benchmarks/studio_latency.py [OUT_DIR] [--iters N] [--texture checker] [--settle S]
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402


def main() -> None:
    iters = int(sys.argv[sys.argv.index("--iters") + 1]) if "--iters" in sys.argv else 45
    texture = sys.argv[sys.argv.index("--texture") + 1] if "--texture" in sys.argv else None
    # seconds the window draws itself before Run is pressed (0.1: its first paint falls inside the measure)
    settle = float(sys.argv[sys.argv.index("--settle") + 1]) if "--settle" in sys.argv else 0.1
    flags = ("--iters", "--texture", "--settle")
    args = [a for i, a in enumerate(sys.argv[1:], 1) if not a.startswith("--") and sys.argv[i - 1] not in flags]
    out = Path(args[0] if args else "bench-out")
    out.mkdir(parents=True, exist_ok=True)
    from qtpy import QtCore, QtWidgets

    from app.model import Session
    from app.window import StudioWindow
    from icskm_core import PRESETS

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    d = data_dir() / "tosca" / "meshes"
    s = Session(options=replace(PRESETS["paper"], iters=iters))
    s.load("source", d / "david0.off")
    s.load("target", d / "david12.off")
    w = StudioWindow(s)
    w.quiet_dialogs = True
    w.show()
    if texture and not w.set_texture(texture, "cylinder"):
        raise SystemExit(w.last_error)
    gaps, ends, last = [], [], [time.perf_counter()]

    def tick():
        now = time.perf_counter()
        gaps.append(now - last[0])
        ends.append(now)
        last[0] = now

    timer = QtCore.QTimer()
    timer.timeout.connect(tick)
    done = []
    w.run_finished.connect(lambda: (done.append(True), app.quit()))
    t0 = time.perf_counter()
    def begin():
        last[0] = time.perf_counter()  # gaps count from here: the window's first paint is not the run's
        timer.start(10)
        w.start_run()

    QtCore.QTimer.singleShot(int(1000 * settle), begin)
    app.exec()
    wall = time.perf_counter() - t0
    timer.stop()
    worst = max(gaps) if gaps else float("nan")
    upd = w.views.update_seconds
    # what the GUI thread was doing during its longest stalls: an update overlapping the stall, or something else
    stalls = []
    for i in sorted(range(len(gaps)), key=lambda i: -gaps[i])[:5]:
        start, end = ends[i] - gaps[i], ends[i]
        inside = [k for k, t in enumerate(w.views.update_started) if start - 0.001 <= t <= end]
        stalls.append({"ms": 1000 * (gaps[i] - 0.010), "at_s": start - t0,
                       "updates_inside": [{"update": k + 1, "ms": 1000 * upd[k]} for k in inside]})
    res = {"machine": machine(), "iterations": iters, "wall_s": wall, "max_gui_block_ms": 1000 * (worst - 0.010),
           "p99_gui_block_ms": 1000 * (sorted(gaps)[int(0.99 * (len(gaps) - 1))] - 0.010) if gaps else None,
           "updates": len(upd), "max_update_ms": 1000 * max(upd) if upd else None,
           "median_update_ms": 1000 * sorted(upd)[len(upd) // 2] if upd else None, "last_error": w.last_error,
           "run_stand_in": w.views.run_stand_in, "texture": texture, "settle_s": settle,
           "longest_stalls": stalls}
    print(f"studio david0 -> david12{', texture ' + texture if texture else ''}, {iters} iterations, {wall:.0f} s: GUI thread blocked at most "
          f"{res['max_gui_block_ms']:.0f} ms (99th percentile {res['p99_gui_block_ms']:.0f} ms); "
          f"{len(upd)} updates, each rendered in at most {res['max_update_ms']:.0f} ms (median {res['median_update_ms']:.0f} ms)")
    for st in stalls:
        what = ", ".join(f"update {u['update']} ({u['ms']:.0f} ms)" for u in st["updates_inside"]) or "no update"
        print(f"  stall of {st['ms']:.0f} ms at {st['at_s']:.1f} s: {what}")
    name = "studio_latency" + ("_texture" if texture else "") + ("" if settle == 0.1 else f"_settle{settle:g}")
    write_json(out / f"{name}.json", res)


if __name__ == "__main__":
    main()
