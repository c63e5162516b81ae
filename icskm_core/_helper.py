"""The helper process of :func:`icskm_core.spectrum.eigenpairs`: solves spectral windows sent to it.

Run as ``python -m icskm_core._helper`` by :class:`icskm_core.spectrum.WindowHelper`,
never by hand.  Requests and replies are pickles on stdin and stdout: a
request is the argument tuple of ``spectrum._solve_window`` (``None`` ends
the process), a reply ``("ok", (evals, evecs))`` or ``("error", message)``.
A plain subprocess, not :mod:`multiprocessing`: a spawned process would
import the caller's ``__main__`` again, re-running an unguarded script.
"""

from __future__ import annotations

import pickle
import sys


def main() -> None:
    from threadpoolctl import threadpool_limits

    from .spectrum import _solve_window

    requests, replies = sys.stdin.buffer, sys.stdout.buffer
    with threadpool_limits(1):  # the caller's process takes the other core
        while True:
            try:
                args = pickle.load(requests)
            except EOFError:
                return
            if args is None:
                return
            try:
                reply = ("ok", _solve_window(*args))
            except Exception as exc:  # noqa: BLE001 - reported to the caller, which solves alone
                reply = ("error", f"{type(exc).__name__}: {exc}")
            pickle.dump(reply, replies, protocol=pickle.HIGHEST_PROTOCOL)
            replies.flush()


if __name__ == "__main__":
    main()
