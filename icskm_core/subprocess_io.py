"""Child processes that speak pickles on stdin/stdout: the eigensolver's helper and the studio's engine.

Plain ``python -m module`` subprocesses, not :mod:`multiprocessing`: a
spawned process imports the caller's ``__main__`` again, which re-runs (and
there breaks) a script without a main guard.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

__all__ = ["start_child", "protocol_stream"]

#: the folder holding icskm_core and app: children import these very packages
_ROOT = str(Path(__file__).resolve().parents[1])


def start_child(module: str, *, blas_threads: int | str) -> subprocess.Popen:
    """``python -m module`` with pipes on stdin and stdout and its BLAS limited to ``blas_threads``."""
    env = dict(os.environ)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = str(blas_threads)
    env["PYTHONPATH"] = os.pathsep.join([_ROOT] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return subprocess.Popen([sys.executable, "-m", module], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)


def protocol_stream():
    """In the child: a private binary stream on the original stdout, with stdout itself sent to stderr,
    so that whatever a library prints cannot corrupt the pickles."""
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    return out
