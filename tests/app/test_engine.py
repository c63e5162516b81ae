"""The studio's engine process (no display needed)."""

import os

import pytest

from app.engine import ENGINE_NICE, EngineProcess, failure_of_exit, symmetry_events
from app.events import EngineFailure, Progress
from app.model import demo_paths
from icskm_core import read_mesh


@pytest.mark.skipif(not hasattr(os, "getpriority"), reason="Unix scheduling priorities")
def test_engine_process_yields_the_cpu_to_the_gui(monkeypatch):
    monkeypatch.delenv("ICSKM_ENGINE_NICE", raising=False)
    mesh = read_mesh(demo_paths()[0])
    engine = EngineProcess(symmetry_events, mesh)
    events = engine.events()
    first = next(events)  # the process is serving: its priority is set
    try:
        assert isinstance(first, Progress) and first.step == "spectrum"
        mine = os.getpriority(os.PRIO_PROCESS, 0)
        theirs = os.getpriority(os.PRIO_PROCESS, engine.pid)
        assert theirs == min(19, mine + ENGINE_NICE)
    finally:
        events.close()
    assert not engine.running  # closing the events ends the process


def test_a_failure_in_the_engine_is_the_last_event():
    engine = EngineProcess(symmetry_events, None)  # not a mesh: the generator raises in the child
    events = list(engine.events())
    failure = events[-1]
    assert isinstance(failure, EngineFailure) and failure.kind == "raised" and "AttributeError" in failure.message
    assert not engine.running


def test_a_killed_engine_is_reported(tmp_path):
    mesh = read_mesh(demo_paths()[0])
    engine = EngineProcess(symmetry_events, mesh)
    events = engine.events()
    next(events)
    os.kill(engine.pid, 9)  # as if it crashed in native code
    failure = list(events)[-1]
    assert isinstance(failure, EngineFailure) and failure.kind == "died" and "SIGKILL" in failure.message
    assert "fewer eigenfunctions" in failure.text()


def test_exit_codes_are_named():
    assert "SIGKILL" in failure_of_exit(-9).message
    assert "exit code 3" in failure_of_exit(3).message


def test_a_stopped_engine_ends_without_a_failure():
    mesh = read_mesh(demo_paths()[0])
    engine = EngineProcess(symmetry_events, mesh)
    events = engine.events()
    next(events)
    engine.stop()  # cancel
    assert not any(isinstance(e, EngineFailure) for e in events)
