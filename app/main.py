"""``icskm-studio [SRC [TGT] | SESSION] [--landmarks FILE] [--preset NAME] [--texture checker|uvgrid|IMAGE]
[--uv file|view|cylinder|sphere] [--view texture|quality|error] [--run] [--symmetry] [--screenshot PNG]
[--frames DIR] [--save-session FILE] [--quit-after-load|--quit-after-run]``.

With no meshes the studio opens its built-in demo pair; a session file
(``.icskm``) as the only argument opens that session.  The scripted options
drive the same window the user sees (figures, tests, automation);
``--quit-after-*`` exits 0 on success and non-zero, with the message on
stderr, on a bad input or a failed run.  The session is autosaved after
each landmark edit and each run, and offered back after a crash.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

log = logging.getLogger(__name__)


def build_parser():
    from icskm_core.presets import PRESETS, describe_presets
    from icskm_core.texture import PROJECTIONS

    p = argparse.ArgumentParser(prog="icskm-studio", description="ICSKM Studio: interactive shape correspondence.")
    p.add_argument("source", nargs="?", help="source mesh, or a session file (.icskm); default: the built-in demo pair")
    p.add_argument("target", nargs="?", help="target mesh (not needed with --symmetry)")
    p.add_argument("--landmarks", help="landmark pairs (the studio's JSON or text 'i j')")
    p.add_argument("--preset", choices=list(PRESETS), default="paper",
                   help="parameter preset (default: the paper's): " + describe_presets())
    p.add_argument("--iters", type=int, help="iterations (default: the preset's)")
    p.add_argument("--k", type=int, help="eigenfunctions (default: the preset's)")
    p.add_argument("--texture", help="checker, uvgrid or an image file: carried to the target (default: vertex colours)")
    p.add_argument("--uv", choices=PROJECTIONS, help="the texture's coordinates on the source (default: cylinder)")
    p.add_argument("--view", choices=["texture", "quality", "error"], help="what the target's colours show")
    p.add_argument("--error-map", action="store_true", help="the same as --view error")
    p.add_argument("--run", action="store_true", help="start ICSKM after loading")
    p.add_argument("--symmetry", action="store_true", help="compute the source's intrinsic symmetry (with --run)")
    p.add_argument("--screenshot", metavar="PNG", help="save both views after loading / after the run")
    p.add_argument("--frames", metavar="DIR", help="save both views as DIR/frame_NNN.png at every iteration")
    p.add_argument("--save-session", metavar="FILE", help="save the session after loading / after the run")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quit-after-load", action="store_true")
    g.add_argument("--quit-after-run", action="store_true")
    return p


def _data_dir() -> Path | None:
    try:
        import platformdirs

        return Path(platformdirs.user_data_dir("icskm-studio"))
    except Exception:  # noqa: BLE001 - no autosave is better than no studio
        return None


def _fail(message: str, code: int = 2) -> int:
    sys.stderr.write(f"icskm-studio: error: {message}\n")
    return code


def _load(session, a):
    """The meshes, landmarks and options the command line names (InputError on a bad one)."""
    from .model import demo_paths
    from .sessions import SUFFIX, read_session

    if a.source is not None and a.source.endswith(SUFFIX) and a.target is None:
        return read_session(a.source)
    demo = demo_paths()
    if a.source is None:
        src, tgt, lm = demo[0], demo[1], a.landmarks or demo[2]
    else:
        src, tgt, lm = a.source, a.target if not a.symmetry else None, a.landmarks
    session.load("source", src)
    if tgt is not None:
        session.load("target", tgt)
        if lm:
            session.load_landmarks(lm)
    return None


def main(argv=None) -> int:
    a = build_parser().parse_args(argv)
    session_file = a.source is not None and a.source.endswith(".icskm") and a.target is None
    if a.target is not None and a.symmetry:
        return _fail("--symmetry works on one mesh: give only SRC")
    if (a.source is None) != (a.target is None) and not a.symmetry and not session_file:
        return _fail("give both SRC and TGT, a session file, or nothing for the demo pair")
    from dataclasses import replace

    from qtpy import QtCore, QtWidgets

    from icskm_core import PRESETS, InputError

    from .model import Session
    from .window import StudioWindow

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    session = Session(options=PRESETS[a.preset], preset=a.preset)
    try:
        opts = session.options if a.k is None else session.options.with_k(a.k)
        session.options = replace(opts, **({} if a.iters is None else {"iters": a.iters}))
    except ValueError as exc:
        return _fail(str(exc))
    scripted = a.quit_after_load or a.quit_after_run
    saved = None
    try:
        saved = _load(session, a)
    except InputError as exc:
        if scripted:
            return _fail(str(exc))
        sys.stderr.write(f"icskm-studio: error: {exc}\n")
    win = StudioWindow(session)
    win.quiet_dialogs = scripted
    if saved is not None and not win.open_session(saved.path) and scripted:
        return _fail(win.last_error)
    if not scripted:
        from .autosave import Autosave

        Autosave(win, _data_dir()).start()
    if a.texture and not win.set_texture(a.texture, a.uv) and scripted:
        return _fail(win.last_error)
    if a.uv and not a.texture:
        session.texture = replace(session.texture, uv=a.uv)
    view = "error" if a.error_map else a.view
    if view and not win.set_colour_mode(view) and scripted:
        return _fail(win.last_error)
    if a.frames:
        win.frames_dir = Path(a.frames)
    win.show()
    status = {"code": 0}

    def outputs():
        if a.screenshot:
            win.screenshot(a.screenshot)
        if a.save_session:
            win.save_session(a.save_session)
        if win.last_error:
            status["code"] = _fail(win.last_error, 1)

    def finish():
        outputs()
        if a.quit_after_run:
            app.quit()

    if a.run or a.quit_after_run:
        if a.symmetry:
            win.symmetry_finished.connect(finish)
            QtCore.QTimer.singleShot(0, win.start_symmetry)
        else:
            win.run_finished.connect(finish)
            QtCore.QTimer.singleShot(0, win.start_run)
    else:
        def after_load():
            outputs()
            if a.quit_after_load:
                app.quit()
        QtCore.QTimer.singleShot(200, after_load)
    app.exec()
    return status["code"]


if __name__ == "__main__":
    raise SystemExit(main())
