"""Write one mesh in every file variant the readers accept.

    python -m tests.corpus.make_variants MESH OUT_DIR

Each file holds the same vertices (in the same order) and the same
triangles as MESH, spelled differently: the OFF variants of the Geomview
specification (normals, colours, texture coordinates, binary, comments,
face colours, CRLF), OBJ with texture coordinates per corner, PLY with
colours (text and binary).  The tests read each one back and compare it
with the plain file; nothing here is committed data.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

REFUSED = {
    "4d.off": b"4OFF\n3 1 0\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n",
    "ndim.off": b"nOFF\n4\n3 1 0\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n",
}


def _num(x: float) -> str:
    return f"{x:.17g}"


def _rows(*cols) -> list[str]:
    block = np.hstack([np.asarray(c, float).reshape(len(c), -1) for c in cols])
    return [" ".join(_num(v) for v in r) for r in block]


def _off_text(header: str, vertex_cols: list, F: np.ndarray, *, face_tail: str = "", comments: bool = False,
              counts_line: bool = True, eol: str = "\n") -> str:
    n = len(vertex_cols[0])
    lines = [header if counts_line else f"{header} {n} {len(F)} 0"]
    if comments:
        lines += ["# written by make_variants", ""]
    if counts_line:
        lines.append(f"{n} {len(F)} 0")
    for i, r in enumerate(_rows(*vertex_cols)):
        lines.append(r + ("   # vertex comment" if comments and i == 1 else ""))
        if comments and i == 2:
            lines.append("")
    lines += [f"3 {a} {b} {c}{face_tail}" for a, b, c in F]
    return eol.join(lines) + eol


def _off_binary(keyword: str, vertex_cols: list, F: np.ndarray, *, face_colours: int = 0) -> bytes:
    rec = np.hstack([np.asarray(c, float).reshape(len(c), -1) for c in vertex_cols]).astype(">f4")
    out = [f"{keyword} BINARY\n".encode(), struct.pack(">3i", len(rec), len(F), 0), rec.tobytes()]
    for a, b, c in F:
        out.append(struct.pack(">5i", 3, a, b, c, face_colours))
        out.append(struct.pack(f">{face_colours}f", *([0.5] * face_colours)))
    return b"".join(out)


def write_variants(V: np.ndarray, F: np.ndarray, folder) -> dict[str, dict]:
    """Write the variants into ``folder``; returns ``{file name: what it carries}``
    (``colors`` (n, 3) in [0, 1] and ``uv`` (n, 2) where the file has them)."""
    import meshio

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    V = np.asarray(V, float)
    F = np.asarray(F, np.int64)
    n = len(V)
    lo, hi = V.min(0), V.max(0)
    unit = (V - lo) / np.where(hi > lo, hi - lo, 1.0)
    rgb255 = np.round(unit * 255)
    rgb = rgb255 / 255.0  # exact in float32 too, within 1e-7
    uv = unit[:, :2]
    N = np.tile([0.0, 0.0, 1.0], (n, 1))
    alpha = np.ones((n, 1))
    texts = {
        "plain.off": _off_text("OFF", [V], F),
        "comments.off": _off_text("OFF", [V], F, comments=True),
        "counts_on_header_line.off": _off_text("OFF", [V], F, counts_line=False),
        "crlf.off": _off_text("OFF", [V], F, eol="\r\n"),
        "face_colours.off": _off_text("OFF", [V], F, face_tail=" 255 0 0"),
        "noff.off": _off_text("NOFF", [V, N], F),
        "coff_bytes.off": _off_text("COFF", [V, rgb255, 255 * alpha], F),
        "coff_float_rgb.off": _off_text("COFF", [V, rgb], F),
        "cnoff.off": _off_text("CNOFF", [V, N, rgb, alpha], F),
        "stoff.off": _off_text("STOFF", [V, uv], F),
        "stcnoff.off": _off_text("STCNOFF", [V, N, rgb, alpha, uv], F, comments=True),
    }
    carries = {"coff_bytes.off": {"colors": rgb}, "coff_float_rgb.off": {"colors": rgb}, "cnoff.off": {"colors": rgb},
               "stoff.off": {"uv": uv}, "stcnoff.off": {"colors": rgb, "uv": uv}}
    for name, t in texts.items():
        (folder / name).write_text(t, newline="")
    binaries = {
        "binary.off": _off_binary("OFF", [V], F),
        "binary_face_colours.off": _off_binary("OFF", [V], F, face_colours=4),
        "binary_cnoff.off": _off_binary("CNOFF", [V, N, rgb, alpha], F),
        "binary_stoff.off": _off_binary("STOFF", [V, uv], F),
    }
    carries.update({"binary_cnoff.off": {"colors": rgb}, "binary_stoff.off": {"uv": uv}})
    for name, b in binaries.items():
        (folder / name).write_bytes(b)
    # OBJ with a texture coordinate per face corner (v/vt/vn), the vt list in another order than the vertices
    perm = np.random.default_rng(0).permutation(n)
    where = np.empty(n, np.int64)
    where[perm] = np.arange(n)
    obj = ["# written by make_variants", "mtllib none.mtl"]
    obj += ["v " + r for r in _rows(V)]
    obj += ["vt " + r for r in _rows(uv[perm])]
    obj += ["vn 0 0 1"]
    obj += ["f " + " ".join(f"{v + 1}/{where[v] + 1}/1" for v in f) for f in F]
    (folder / "corners_uv.obj").write_text("\n".join(obj) + "\n")
    carries["corners_uv.obj"] = {"uv": uv}
    for name, binary in (("colours_ascii.ply", False), ("colours_binary.ply", True)):
        cols = rgb255.astype(np.uint8)
        m = meshio.Mesh(V, [("triangle", F)], point_data={"red": cols[:, 0], "green": cols[:, 1], "blue": cols[:, 2]})
        meshio.write(folder / name, m, file_format="ply", binary=binary)
        carries[name] = {"colors": rgb}
    for name in list(texts) + list(binaries) + ["corners_uv.obj", "colours_ascii.ply", "colours_binary.ply"]:
        carries.setdefault(name, {})
    return carries


def main(argv=None) -> int:
    from icskm_core.mesh import read_mesh

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    m = read_mesh(args[0])
    written = write_variants(m.V, m.F, args[1])
    for name, b in REFUSED.items():
        (Path(args[1]) / name).write_bytes(b)
    print(f"wrote {len(written) + len(REFUSED)} files to {args[1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
