"""Issue 4's "meshes up to 100k vertices stay fluid": frame times of the studio's views.

cat0 and cat6 subdivided once (loop subdivision, about 111k vertices and
223k triangles each, written to a temporary folder) are loaded into the
studio; a left-button drag across the source view is simulated (mouse
events into its interactor; the linked target view follows), and each mouse move's wall time is
recorded until both views have rendered, once as the studio draws a drag
(coarse stand-ins of the large meshes, ``app.lod``) and once drawing the
full meshes.  Then the per-iteration update (a new map's colours on the
target, full mesh) is timed the same way.
Run under a display (e.g. xvfb-run).

Usage: xvfb-run -a python benchmarks/studio_fluidity.py [OUT_DIR]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
    out.mkdir(parents=True, exist_ok=True)
    import numpy as np
    from qtpy import QtWidgets

    from app.window import StudioWindow

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    s = _upsampled_pair()
    w = StudioWindow(s)
    w.quiet_dialogs = True
    w.resize(1400, 800)
    w.show()
    for _ in range(20):
        app.processEvents()
    n = s.target.n_vertices

    def frame_times(step, count):
        ts = []
        for i in range(count):
            t0 = time.perf_counter()
            step(i)
            app.processEvents()
            ts.append(time.perf_counter() - t0)
        return np.array(ts[3:])  # the first frames warm the caches

    ir = w.view_source.iren.interactor

    def drag(count):
        """A left-button drag across the source view: wall time of each mouse move (both views rendered)."""
        x0, y0 = w.view_source.width() // 2, w.view_source.height() // 2
        ir.SetEventInformation(x0, y0)
        ir.InvokeEvent("LeftButtonPressEvent")
        ts = frame_times(lambda i: (ir.SetEventInformation(x0 + 4 * (i + 1), y0), ir.InvokeEvent("MouseMoveEvent")), count)
        ir.InvokeEvent("LeftButtonReleaseEvent")
        app.processEvents()
        return ts

    rng = np.random.default_rng(0)

    def new_map(_):
        p = rng.integers(0, n, n)
        s.set_result(p, p, 1 + len(s.frames), 1e-3)

    def landmark_drag(count):
        """A landmark dragged along the source surface (app.drag): wall time of each mouse move."""
        x0, y0 = w.view_source.width() // 2, w.view_source.height() // 2
        s.clear_landmarks()
        s.pick("source", w.snap("source", w.drags["source"].pick(x0, y0)))
        x, y = w.drags["source"]._display(s.source.V[s.landmarks.source[0]])[:2].round().astype(int)
        ir.SetEventInformation(int(x), int(y))
        ir.InvokeEvent("LeftButtonPressEvent")
        assert w.drags["source"].row == 0, "the press did not grab the landmark"
        ts = frame_times(lambda i: (ir.SetEventInformation(int(x), int(y) + 2 * (i + 2)), ir.InvokeEvent("MouseMoveEvent")),
                         count)
        ir.InvokeEvent("LeftButtonReleaseEvent")
        app.processEvents()
        return ts

    lm_drag = landmark_drag(23)
    lod = drag(43)
    proxies, w.views.proxies = w.views.proxies, {}  # the same drag drawing the full meshes
    full = drag(23)
    w.views.proxies = proxies
    upd = frame_times(new_map, 23)
    px = next(iter(proxies.values()), None)
    res = {"machine": machine(), "vertices": n, "triangles": int(len(s.target.F)),
           "stand_in_triangles": px.n_triangles if px else None,
           "view_px": [w.view_target.width(), w.view_target.height()], "renderer": _renderer(w.view_target),
           "drag_ms": {"median": 1000 * float(np.median(lod)), "p90": 1000 * float(np.percentile(lod, 90))},
           "drag_fps": float(1.0 / np.median(lod)),
           "drag_full_ms": {"median": 1000 * float(np.median(full)), "p90": 1000 * float(np.percentile(full, 90))},
"landmark_drag_ms": {"median": 1000 * float(np.median(lm_drag)), "p90": 1000 * float(np.percentile(lm_drag, 90))},
           "update_ms": {"median": 1000 * float(np.median(upd)), "max": 1000 * float(upd.max())}}
    _print(res)
    write_json(out / "studio_fluidity.json", res)
    w.close()


def _upsampled_pair():
    """cat0 and cat6 upsampled once (igl.upsample: 4x the triangles) in a session."""
    import igl
    import numpy as np

    from app.model import Session
    from icskm_core import read_mesh
    from icskm_core.mesh import write_off

    d = data_dir() / "tosca" / "meshes"
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for name in ("cat0", "cat6"):
            m = read_mesh(d / f"{name}.off")
            V, F = igl.upsample(np.asarray(m.V), np.asarray(m.F))
            paths.append(Path(tmp) / f"{name}_x4.off")
            write_off(paths[-1], V, F)
        s = Session()
        s.load("source", paths[0])
        s.load("target", paths[1])
    return s


def _print(res):
    n = res["vertices"]
    print(f"studio, two views of {n} vertices ({res['triangles']} triangles), {res['renderer']}: a mouse move of a "
          f"camera drag (both views) {res['drag_ms']['median']:.0f} ms median ({res['drag_fps']:.1f} frames/s), "
          f"90th percentile {res['drag_ms']['p90']:.0f} ms, drawing stand-ins of {res['stand_in_triangles']} triangles; "
          f"drawing the full meshes {res['drag_full_ms']['median']:.0f} ms median; a mouse move dragging a landmark along the "
          f"source {res['landmark_drag_ms']['median']:.0f} ms median, 90th percentile {res['landmark_drag_ms']['p90']:.0f} ms; a new map on the target "
          f"{res['update_ms']['median']:.0f} ms median, {res['update_ms']['max']:.0f} ms max")


def _renderer(view) -> str:
    caps = view.ren_win.ReportCapabilities()
    line = next((ln for ln in caps.splitlines() if "renderer string" in ln), "")
    return line.split(":", 1)[1].strip() if ":" in line else "unknown renderer"


if __name__ == "__main__":
    main()
