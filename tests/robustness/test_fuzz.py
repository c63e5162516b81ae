"""Property-based fuzzing of the readers: whatever the bytes, a documented error or a valid result."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from icskm_core.errors import InputError, LandmarkError, MeshError
from icskm_core.io import read_landmarks, read_map, read_pid
from icskm_core.mesh import read_mesh

SETTINGS = settings(max_examples=1500, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

number = st.one_of(st.integers(-5, 12).map(str), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.sampled_from(["nan", "inf", "-inf", "x", "", "1e400", "0x10", "3.", "-0"]))


@st.composite
def off_text(draw):
    """OFF-like text: plausible structure with random counts, tokens and lines."""
    nv = draw(st.integers(0, 8))
    nf = draw(st.integers(0, 6))
    lines = [draw(st.sampled_from(["OFF", "off", "COFF", "NOFF", "", "OFF 3 1 0"]))]
    lines.append(" ".join(draw(st.lists(number, min_size=0, max_size=4))) or f"{nv} {nf} 0")
    for _ in range(draw(st.integers(0, nv + 2))):
        lines.append(" ".join(draw(st.lists(number, min_size=0, max_size=5))))
    for _ in range(draw(st.integers(0, nf + 2))):
        lines.append(" ".join(draw(st.lists(st.integers(-3, 10).map(str), min_size=0, max_size=6))))
    if draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), "# a comment")
    return "\n".join(lines)


def _check_mesh(m):
    assert m.V.ndim == 2 and m.V.shape[1] == 3 and np.isfinite(m.V).all()
    assert m.F.ndim == 2 and m.F.shape[1] == 3 and m.F.size > 0
    assert m.F.min() >= 0 and m.F.max() < len(m.V)


@SETTINGS
@given(text=off_text())
def test_off_reader_fuzz(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("f") / "x.off"
    p.write_text(text)
    try:
        _check_mesh(read_mesh(p))
    except MeshError as exc:
        assert "x.off" in str(exc)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=600), ext=st.sampled_from(["off", "obj", "ply", "stl"]))
def test_binary_garbage_fuzz(tmp_path_factory, data, ext):
    p = tmp_path_factory.mktemp("g") / f"x.{ext}"
    p.write_bytes(data)
    try:
        _check_mesh(read_mesh(p))
    except MeshError:
        pass


@st.composite
def obj_text(draw):
    lines = []
    for _ in range(draw(st.integers(0, 8))):
        kind = draw(st.sampled_from(["v", "f", "vn", "vt", "#", "o", "g", "junk"]))
        if kind == "f":
            toks = draw(st.lists(st.one_of(st.integers(-6, 10).map(str), st.sampled_from(["1/1", "2//2", "a"])), max_size=5))
        else:
            toks = draw(st.lists(number, max_size=4))
        lines.append(" ".join([kind] + toks))
    return "\n".join(lines)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=obj_text())
def test_obj_reader_fuzz(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("o") / "x.obj"
    p.write_text(text)
    try:
        _check_mesh(read_mesh(p))
    except MeshError:
        pass


landmark_line = st.lists(st.one_of(st.integers(-3, 100).map(str), number, st.sampled_from(["nose", "#", "{", "}"])),
                         max_size=4).map(" ".join)


@SETTINGS
@given(lines=st.lists(landmark_line, max_size=8), json_like=st.booleans())
def test_landmark_and_map_readers_fuzz(tmp_path_factory, lines, json_like):
    d = tmp_path_factory.mktemp("l")
    p = d / "lm.txt"
    text = "\n".join(lines)
    p.write_text(("{" + text) if json_like else text)
    try:
        lm = read_landmarks(p)
        assert lm.pairs.ndim == 2 and lm.pairs.shape[1] == 2 and len(lm.names) == len(lm.pairs)
    except LandmarkError:
        pass
    try:
        pid = read_pid(p)
        assert pid.ndim == 1
    except LandmarkError:
        pass
    try:
        m = read_map(p, 5, 5)
        assert m.shape == (5,) and m.min() >= 0 and m.max() < 5
    except InputError:
        pass
