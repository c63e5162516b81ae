"""``icskm-studio [SRC TGT] [--landmarks FILE] [--run] [--screenshot PNG] [--quit-after-load|--quit-after-run]``."""

from __future__ import annotations

import argparse
import sys


def build_parser():
    p = argparse.ArgumentParser(prog="icskm-studio", description="ICSKM Studio: interactive shape correspondence.")
    p.add_argument("source", nargs="?", help="source mesh (default: the built-in demo pair)")
    p.add_argument("target", nargs="?", help="target mesh")
    p.add_argument("--landmarks", help="landmark pairs (text 'i j' or the studio's JSON)")
    p.add_argument("--run", action="store_true", help="start ICSKM after loading")
    p.add_argument("--iters", type=int, help="iterations (default: the preset's)")
    p.add_argument("--screenshot", metavar="PNG", help="save both views after loading / after the run")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quit-after-load", action="store_true")
    g.add_argument("--quit-after-run", action="store_true")
    return p


def main(argv=None) -> int:
    a = build_parser().parse_args(argv)
    if (a.source is None) != (a.target is None):
        sys.stderr.write("icskm-studio: error: give both SRC and TGT, or neither for the demo pair\n")
        return 2
    from dataclasses import replace

    from qtpy import QtCore, QtWidgets

    from icskm_core import InputError

    from .model import Session, demo_paths
    from .window import StudioWindow

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    session = Session()
    if a.iters:
        session.options = replace(session.options, iters=a.iters)
    src, tgt, lm = (a.source, a.target, a.landmarks) if a.source else (*demo_paths()[:2], a.landmarks or demo_paths()[2])
    try:
        session.load("source", src)
        session.load("target", tgt)
        if lm:
            session.load_landmarks(lm)
    except InputError as exc:
        sys.stderr.write(f"icskm-studio: error: {exc}\n")
        if a.quit_after_load or a.quit_after_run:
            return 2
    win = StudioWindow(session)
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
