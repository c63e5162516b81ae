"""The helper process of the eigensolver: spectral windows, or whole spectra, sent to it.

Run as ``python -m icskm_core._helper`` by :class:`icskm_core.spectrum.Helper`,
never by hand.  Requests and replies are pickles on stdin and stdout: a
request is ``(name, args)`` with name ``"window"`` (the arguments of
``spectrum._solve_window``) or ``"spectrum"`` (of ``spectrum._spectrum_worker``);
``None`` ends the process.  A reply is ``("ok", result)`` or ``("error", message)``.
(See :mod:`icskm_core.subprocess_io`.)
"""

from __future__ import annotations

import pickle
import sys


def main() -> None:
    from threadpoolctl import threadpool_limits

    from .spectrum import _solve_window, _spectrum_worker
    from .subprocess_io import protocol_stream

    handlers = {"window": _solve_window, "spectrum": _spectrum_worker}
    requests = sys.stdin.buffer
    replies = protocol_stream()
    with threadpool_limits(1):  # the caller's process takes the other core
        while True:
            try:
                request = pickle.load(requests)
            except EOFError:
                return
            if request is None:
                return
            try:
                name, args = request
                reply = ("ok", handlers[name](*args))
            except Exception as exc:  # noqa: BLE001 - reported to the caller, which solves alone
                reply = ("error", f"{type(exc).__name__}: {exc}")
            pickle.dump(reply, replies, protocol=pickle.HIGHEST_PROTOCOL)
            replies.flush()


if __name__ == "__main__":
    main()
