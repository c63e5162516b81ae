"""A corpus of bad inputs, made here: every command answers with one clear line
(exit 2) or, where the input is usable, a warning and a correct result."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from icskm_core.cli import main
from icskm_core.mesh import write_off
from icskm_core.shapes import icosphere

FAST = ["--k", "20", "--iters", "3", "--samples", "200"]


def _off_text(V, F):
    lines = ["OFF", f"{len(V)} {len(F)} 0"] + [" ".join(f"{c:.6g}" for c in v) for v in V]
    lines += [f"{len(f)} " + " ".join(map(str, f)) for f in F]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    d = tmp_path_factory.mktemp("corpus")
    V, F = icosphere(2)
    r = 1 + 0.25 * np.sin(3 * V[:, 0] + 1) * np.cos(2 * V[:, 1]) + 0.15 * V[:, 2] ** 3
    V = V * r[:, None]  # no symmetry: the self-map is the identity
    n = len(V)
    good = d / "good.off"
    write_off(good, V, F)
    rng = np.random.default_rng(0)
    bad = {
        "empty.off": b"",
        "truncated.off": _off_text(V, F).encode()[: len(_off_text(V, F)) // 2],
        "truncated.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
        "truncated.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\n"
                         b"property float z\nelement face 50\nproperty list uchar int vertex_indices\nend_header\n" + b"\x00" * 40,
        "garbage.off": rng.integers(0, 256, 3000, dtype=np.uint8).tobytes(),
        "garbage.ply": rng.integers(0, 256, 3000, dtype=np.uint8).tobytes(),
        "garbage.obj": rng.integers(0, 256, 3000, dtype=np.uint8).tobytes(),
        "garbage.stl": rng.integers(0, 256, 3000, dtype=np.uint8).tobytes(),
        "nan.off": _off_text(np.where(np.arange(n)[:, None] == 5, np.nan, V), F).encode(),
        "inf.off": _off_text(np.where(np.arange(n)[:, None] == 5, np.inf, V), F).encode(),
        "face_out_of_range.off": _off_text(V, np.r_[F, [[0, 1, n + 5]]]).encode(),
        "negative_index.off": _off_text(V, np.r_[F, [[0, -1, 2]]]).encode(),
        "one_vertex.off": b"OFF\n1 0 0\n0 0 0\n",
        "single_triangle.off": b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    }
    # two spheres sharing one vertex (bow-tie), three faces on one edge, ...
    bowtie_V = np.r_[V, V + [3.0, 0, 0]]
    bowtie_F = np.r_[F, F + n]
    bowtie_F[bowtie_F == n + int(np.argmin(V[:, 0]))] = int(np.argmax(V[:, 0]))
    usable = {
        "polygons.off": _off_text(V, F).replace(f"3 {F[0][0]} {F[0][1]} {F[0][2]}\n3 {F[1][0]} {F[1][1]} {F[1][2]}\n", "", 0),
        "bowtie.off": _off_text(bowtie_V, bowtie_F),
        "nonmanifold_edge.off": _off_text(np.r_[V, [[0, 0, 3.0]]], np.r_[F, [[F[0][0], F[0][1], n]]]),
        "duplicate_faces.off": _off_text(V, np.r_[F, F[:7]]),
        "isolated_vertices.off": _off_text(np.r_[V, [[9.0, 9, 9], [8.0, 8, 8]]], F),
        "components.off": _off_text(np.r_[V, V * 0.2 + [4.0, 0, 0]], np.r_[F, F + n]),
        "zero_area_faces.off": _off_text(np.r_[V, V[:1]], np.r_[F, [[0, n, 1]]]),
    }
    # polygons: merge pairs of triangles sharing an edge into quads (fan-triangulated back on reading)
    quads = [f"4 {F[0][0]} {F[0][1]} {F[0][2]} {F[0][2]}"]  # a quad with a repeated corner is still a polygon line
    usable["polygons.off"] = _off_text(V, F[1:]).replace(f"{n} {len(F) - 1} 0", f"{n} {len(F)} 0") + quads[0] + "\n"
    for name, content in bad.items():
        (d / name).write_bytes(content)
    for name, content in usable.items():
        (d / name).write_text(content)
    (d / "lm_out_of_range.txt").write_text(f"0 0\n1 1\n2 {n + 100}\n")
    (d / "lm_duplicates.txt").write_text("0 0\n0 0\n1 1\n2 2\n")
    (d / "lm_conflict.txt").write_text("0 0\n0 5\n1 1\n2 2\n")
    (d / "lm_too_few.txt").write_text("0 0\n1 1\n")
    (d / "lm_wrong_format.txt").write_text("left eye, right eye\n")
    (d / "lm_bad.json").write_text('{"format": "icskm-landmarks", "pairs": [{"source": "a"}]}')
    (d / "map_short.txt").write_text("0\n1\n2\n")
    (d / "map_zeros.txt").write_text("0\n" * n)
    (d / "map_out_of_range.txt").write_text("\n".join(str(n + 3) for _ in range(n)) + "\n")
    (d / "map_float.txt").write_text("\n".join("0.5" for _ in range(n)) + "\n")
    return d, bad, usable, n


def _cli(capsys, argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


BAD_MESH_MESSAGES = {
    "empty.off": "empty", "truncated.off": "truncated", "truncated.obj": "", "truncated.ply": "",
    "garbage.off": "", "garbage.ply": "", "garbage.obj": "", "garbage.stl": "",
    "nan.off": "NaN", "inf.off": "NaN", "face_out_of_range.off": "out of range", "negative_index.off": "out of range",
    "one_vertex.off": "at least 3 vertices", "single_triangle.off": "too small",
}


@pytest.mark.parametrize("name", sorted(BAD_MESH_MESSAGES))
@pytest.mark.parametrize("command", ["match", "eval", "symmetry"])
def test_bad_meshes_give_one_line_and_exit_2(corpus, capsys, tmp_path, name, command):
    d, *_ = corpus
    out = tmp_path / "out.txt"
    if command == "match":
        argv = ["match", d / name, d / "good.off", "-o", out, *FAST]
    elif command == "eval":
        argv = ["eval", d / "good.off", d / name, d / "map_zeros.txt"]
    else:
        argv = ["symmetry", d / name, "-o", out, "--k", "20", "--iters", "3"]
    code, _, err = _cli(capsys, argv)
    lines = [ln for ln in err.splitlines() if ln.startswith("icskm: error:")]
    assert code == 2 and len(lines) == 1, err
    if command == "eval" and name == "single_triangle.off":
        # evaluation needs no spectrum: the triangle is read, and the problem is the missing ground truth
        assert "no ground truth" in lines[0]
        return
    assert name in lines[0] and BAD_MESH_MESSAGES[name] in lines[0]
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize("name, warning", [
    ("polygons.off", None), ("bowtie.off", "not used by any face"), ("nonmanifold_edge.off", "non-manifold"),
    ("duplicate_faces.off", "duplicates"), ("isolated_vertices.off", "not used by any face"),
    ("components.off", "connected components"), ("zero_area_faces.off", "zero area"),
])
def test_usable_meshes_warn_and_give_a_correct_map(corpus, capsys, caplog, tmp_path, name, warning):
    d, _, _, n = corpus
    out = tmp_path / "m.txt"
    code, _, err = _cli(capsys, ["match", d / name, d / name, "-o", out, *FAST, "-q"])
    assert code == 0, err
    if warning:
        assert warning in err + caplog.text
    p2p = np.loadtxt(out, dtype=np.int64)
    from icskm_core import read_mesh

    m = read_mesh(d / name)
    assert p2p.shape == (m.n_vertices,) and p2p.min() >= 0 and p2p.max() < m.n_vertices
    # a self-match of a usable mesh lands near the identity on the part the spectrum covers
    from icskm_core.spectrum import working_set

    core, _ = working_set(m)
    gap = np.linalg.norm(m.V[p2p[core]] - m.V[core], axis=1) / np.sqrt(m.area)
    assert np.median(gap) < 0.1
    code, _, err = _cli(capsys, ["symmetry", d / name, "-o", tmp_path / "s.txt", "--k", "20", "--iters", "3", "-q"])
    assert code == 0, err


@pytest.mark.parametrize("name, message", [
    ("lm_out_of_range.txt", "out of range"), ("lm_conflict.txt", "more than one target"),
    ("lm_too_few.txt", "at least 3"), ("lm_wrong_format.txt", "integer"), ("lm_bad.json", "integer"),
])
def test_bad_landmark_files(corpus, capsys, tmp_path, name, message):
    d, *_ = corpus
    out = tmp_path / "m.txt"
    code, _, err = _cli(capsys, ["match", d / "good.off", d / "good.off", "-o", out, "--landmarks", d / name, *FAST])
    lines = [ln for ln in err.splitlines() if ln.startswith("icskm: error:")]
    assert code == 2 and len(lines) == 1 and message in lines[0] and name in lines[0], err
    assert not out.exists()


def test_duplicate_landmarks_warn_and_run(corpus, capsys, caplog, tmp_path):
    d, *_ = corpus
    code, _, err = _cli(capsys, ["match", d / "good.off", d / "good.off", "-o", tmp_path / "m.txt", "--landmarks",
                                 d / "lm_duplicates.txt", *FAST, "-q"])
    assert code == 0 and "duplicated" in err + caplog.text


@pytest.mark.parametrize("name, message", [
    ("map_short.txt", "one entry per source vertex"), ("map_out_of_range.txt", "out of range"), ("map_float.txt", "integers"),
])
def test_bad_map_files(corpus, capsys, name, message):
    d, *_ = corpus
    code, _, err = _cli(capsys, ["eval", d / "good.off", d / "good.off", d / name])
    lines = [ln for ln in err.splitlines() if ln.startswith("icskm: error:")]
    assert code == 2 and len(lines) == 1 and message in lines[0] and name in lines[0], err


def test_out_of_range_face_never_reaches_native_code(corpus):
    """libigl's OFF reader aborts the process on this file; the console script must not."""
    d, *_ = corpus
    r = subprocess.run([sys.executable, "-m", "icskm_core.cli", "match", str(d / "face_out_of_range.off"), str(d / "good.off"),
                        "-o", str(d / "never.txt")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1].startswith("icskm: error:")
    assert "Traceback" not in r.stderr
