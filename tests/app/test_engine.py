"""The studio's engine process (no display needed)."""

import os

import pytest

from app.engine import ENGINE_NICE, EngineDied, EngineProcess, symmetry_events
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
        assert first[0] == "phase"
        mine = os.getpriority(os.PRIO_PROCESS, 0)
        theirs = os.getpriority(os.PRIO_PROCESS, engine._proc.pid)
        assert theirs == min(19, mine + ENGINE_NICE)
    finally:
        events.close()
    assert engine._proc.poll() is not None  # closing the events ends the process


def test_a_failure_in_the_engine_is_raised_in_the_caller():
    engine = EngineProcess(symmetry_events, None)  # not a mesh: the generator raises in the child
    with pytest.raises(AttributeError, match="NoneType"):
        list(engine.events())
    assert engine._proc.poll() is not None


def test_a_killed_engine_is_reported(tmp_path):
    mesh = read_mesh(demo_paths()[0])
    engine = EngineProcess(symmetry_events, mesh)
    events = engine.events()
    next(events)
    engine._proc.kill()  # as if it crashed in native code
    with pytest.raises(EngineDied, match="engine process stopped"):
        list(events)
