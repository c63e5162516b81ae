"""``icskm-studio [SRC [TGT]] [--landmarks FILE] [--run] [--symmetry] [--screenshot PNG] [--frames DIR]
[--quit-after-load|--quit-after-run]``.

With no meshes the studio opens its built-in demo pair.  The scripted
options drive the same window the user sees (figures, tests, automation);
``--quit-after-*`` exits 0 on success and non-zero, with the message on
stderr, on a bad input or a failed run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def build_parser():
    p = argparse.ArgumentParser(prog="icskm-studio", description="ICSKM Studio: interactive shape correspondence.")
    p.add_argument("source", nargs="?", help="source mesh (default: the built-in demo pair)")
    p.add_argument("target", nargs="?", help="target mesh (not needed with --symmetry)")
    p.add_argument("--landmarks", help="landmark pairs (the studio's JSON or text 'i j')")
    p.add_argument("--preset", choices=["paper", "default"], default="paper", help="parameter preset (default: the paper's)")
    p.add_argument("--iters", type=int, help="iterations (default: the preset's)")
    p.add_argument("--k", type=int, help="eigenfunctions (default: the preset's)")
    p.add_argument("--run", action="store_true", help="start ICSKM after loading")
    p.add_argument("--symmetry", action="store_true", help="compute the source's intrinsic symmetry (with --run)")
    p.add_argument("--error-map", action="store_true", help="colour the target by the error instead of the texture")
    p.add_argument("--screenshot", metavar="PNG", help="save both views after loading / after the run")
    p.add_argument("--frames", metavar="DIR", help="save both views as DIR/frame_NNN.png at every iteration")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quit-after-load", action="store_true")
    g.add_argument("--quit-after-run", action="store_true")
    return p


def _autosave_path() -> Path | None:
    try:
        import platformdirs

        return Path(platformdirs.user_data_dir("icskm-studio")) / "autosave-landmarks.json"
    except Exception:  # noqa: BLE001 - no autosave is better than no studio
        return None


def main(argv=None) -> int:
    a = build_parser().parse_args(argv)
    if a.target is not None and a.symmetry:
        sys.stderr.write("icskm-studio: error: --symmetry works on one mesh: give only SRC\n")
        return 2
    if (a.source is None) != (a.target is None) and not a.symmetry:
        sys.stderr.write("icskm-studio: error: give both SRC and TGT, or neither for the demo pair\n")
        return 2
    from dataclasses import replace

    from qtpy import QtCore, QtWidgets

    from icskm_core import PRESETS, InputError

    from .model import Session, demo_paths
    from .window import StudioWindow

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    session = Session(options=PRESETS[a.preset])
    changes = {k: v for k, v in (("iters", a.iters), ("k", a.k)) if v is not None}
    if "k" in changes and session.options.k_start is not None:
        changes["k_start"] = min(session.options.k_start, a.k)
    try:
        session.options = replace(session.options, **changes)
    except ValueError as exc:
        sys.stderr.write(f"icskm-studio: error: {exc}\n")
        return 2
    demo = demo_paths()
    if a.source is None:
        src, tgt, lm = demo[0], demo[1], a.landmarks or demo[2]
    else:
        src, tgt, lm = a.source, a.target if not a.symmetry else None, a.landmarks
    scripted = a.quit_after_load or a.quit_after_run
    try:
        session.load("source", src)
        if tgt is not None:
            session.load("target", tgt)
            if lm:
                session.load_landmarks(lm)
    except InputError as exc:
        sys.stderr.write(f"icskm-studio: error: {exc}\n")
        if scripted:
            return 2
    if not scripted:
        session.autosave_path = _autosave_path()
    win = StudioWindow(session)
    win.quiet_dialogs = scripted
    win.preset.setCurrentText(a.preset)
    win._sync_params_from(session.options)
    if a.frames:
        win.frames_dir = Path(a.frames)
    if a.error_map:
        win.mode_error.setChecked(True)
    win.show()
    status = {"code": 0}

    def finish():
        if a.screenshot:
            win.screenshot(a.screenshot)
        if win.last_error:
            sys.stderr.write(f"icskm-studio: error: {win.last_error}\n")
            status["code"] = 1
        if a.quit_after_run:
            app.quit()

    if a.run or a.quit_after_run:
        if a.symmetry:
            win.symmetry_finished.connect(finish)
            QtCore.QTimer.singleShot(0, win.start_symmetry)
        else:
            win.run_finished.connect(finish)
            QtCore.QTimer.singleShot(0, win.start_run)
    elif a.quit_after_load:
        def after_load():
            if a.screenshot:
                win.screenshot(a.screenshot)
            app.quit()
        QtCore.QTimer.singleShot(200, after_load)
    elif a.screenshot:
        QtCore.QTimer.singleShot(200, lambda: win.screenshot(a.screenshot))
    app.exec()
    return status["code"]


if __name__ == "__main__":
    raise SystemExit(main())
