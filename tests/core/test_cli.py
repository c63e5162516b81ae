import json
import subprocess
import sys

import numpy as np
import pytest

from icskm_core.cli import main
from icskm_core.mesh import write_off
from icskm_core.shapes import icosphere


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("pair")
    V, F = icosphere(3)
    r = 1 + 0.25 * np.sin(3 * V[:, 0] + 1) * np.cos(2 * V[:, 1]) + 0.15 * V[:, 2] ** 3
    write_off(d / "a.off", V * r[:, None], F)
    write_off(d / "b.off", V * r[:, None] * 1.5, F)  # scaled copy: identity ground truth
    (d / "lm.txt").write_text("# source target\n0 0\n100 100\n200 200\n300 300 nose\n")
    return d


def _run(capsys, *argv):
    """Exit code, stdout, stderr; argparse's own usage errors (SystemExit) count as their exit code."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_match_then_eval(pair, capsys, tmp_path):
    out_map, inv, rep = tmp_path / "m.txt", tmp_path / "inv.txt", tmp_path / "r.json"
    code, _, err = _run(capsys, "match", pair / "a.off", pair / "b.off", "-o", out_map, "--landmarks", pair / "lm.txt",
                        "--k", 30, "--iters", 5, "--samples", 300, "--inverse-out", inv, "--report", rep)
    assert code == 0, err
    p2p = np.loadtxt(out_map, dtype=int)
    assert p2p.shape == (642,) and (p2p == np.arange(642)).mean() > 0.9
    assert np.loadtxt(inv, dtype=int).shape == (642,)
    report = json.loads(rep.read_text())
    runs = [r for r in report["init"]["restarts"] if r["kind"] == "run"]  # the landmarks' start, the automatic one
    assert report["parameters"]["k"] == 30 and len(runs) == 2 and len(report["iterations"]) == 5 * len(runs)
    assert "iteration 5/5" in err
    code, out, _ = _run(capsys, "eval", pair / "a.off", pair / "b.off", out_map, "--json", "--samples", 64)
    assert code == 0
    summary = json.loads(out)
    assert summary["within_0.05"] > 90


def test_zoomout_flag_adds_the_candidate_to_an_automatic_match(pair, capsys, tmp_path):
    rep = tmp_path / "r.json"
    lm_file = tmp_path / "lm.txt"
    lm_file.write_text("".join(f"{i} {i}\n" for i in (3, 40, 90, 200)))
    code, _, err = _run(capsys, "match", pair / "a.off", pair / "b.off", "-o", tmp_path / "m.txt", "--zoomout",
                        "--k", 30, "--iters", 5, "--samples", 300, "--report", rep)
    assert code == 0, err
    report = json.loads(rep.read_text())
    assert report["parameters"]["auto_zoomout"] is True and report["parameters"]["warm_zoomout"] is True
    assert "zoomout" in report["timings"]
    # a warm start from that map with landmarks gets the candidate too, and only with the flag
    for flag, expected in (([], False), (["--zoomout"], True)):
        code, _, err = _run(capsys, "match", pair / "a.off", pair / "b.off", "-o", tmp_path / "w.txt", "--init",
                            tmp_path / "m.txt", "--landmarks", lm_file, *flag, "--k", 30, "--iters", 5, "--samples", 300,
                            "--report", rep)
        assert code == 0, err
        assert ("zoomout" in json.loads(rep.read_text())["timings"]) == expected


def test_eval_of_ground_truth_is_zero(pair, capsys, tmp_path):
    m = tmp_path / "id.txt"
    m.write_text("\n".join(map(str, range(642))) + "\n")
    code, out, _ = _run(capsys, "eval", pair / "a.off", pair / "b.off", m, "--json", "--samples", 32)
    assert code == 0 and json.loads(out)["mean"] == 0.0


@pytest.mark.parametrize("setup, args, message", [
    (None, ["match", "{d}/missing.off", "{d}/b.off", "-o", "{t}/m"], "no such file"),
    ("bad.off:OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n", ["match", "{t}/bad.off", "{d}/b.off", "-o", "{t}/m"], "out of range"),
    ("lm.txt:0 0\n1 1\n", ["match", "{d}/a.off", "{d}/b.off", "-o", "{t}/m", "--landmarks", "{t}/lm.txt"], "at least 3"),
    ("lm.txt:0 0\n1 1\n2 99999\n", ["match", "{d}/a.off", "{d}/b.off", "-o", "{t}/m", "--landmarks", "{t}/lm.txt"], "out of range"),
    ("lm.txt:zero one\n", ["match", "{d}/a.off", "{d}/b.off", "-o", "{t}/m", "--landmarks", "{t}/lm.txt"], "integer"),
    ("map.txt:1\n2\n", ["eval", "{d}/a.off", "{d}/b.off", "{t}/map.txt"], "one entry per source vertex"),
    ("map.txt:" + "x\n" * 642, ["eval", "{d}/a.off", "{d}/b.off", "{t}/map.txt"], "integers"),
    (None, ["match", "{d}/a.off", "{d}/b.off", "-o", "{t}/m", "--init", "landmarks"], "needs --landmarks"),
    (None, ["match", "{d}/a.off", "{d}/b.off", "-o", "{t}/m", "--kernel", "wave"], "kernel"),
    (None, ["match", "{d}/a.off", "{d}/b.off", "-o", "{t}/m", "--k", "0"], "positive integer"),
])
def test_error_paths_exit_2_with_one_line(pair, tmp_path, capsys, setup, args, message):
    if setup:
        name, content = setup.split(":", 1)
        (tmp_path / name).write_text(content)
    argv = [a.format(d=pair, t=tmp_path) for a in args]
    code, out, err = _run(capsys, *argv)
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.startswith("icskm: error:")]
    assert len(lines) == 1 and message in lines[0], err
    assert "Traceback" not in err
    assert not (tmp_path / "m").exists()  # nothing half-written


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["match", "a.off"])
    assert exc.value.code == 2
    assert "icskm: error:" in capsys.readouterr().err


def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "icskm_core.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "match" in r.stdout


def test_core_never_imports_qt_or_vtk():
    code = "import sys, icskm_core, icskm_core.cli, icskm_core.pipeline; bad=[m for m in sys.modules if m.split('.')[0] in ('PySide6','vtk','vtkmodules','pyvista','pyvistaqt','superqt','app')]; print(bad); sys.exit(1 if bad else 0)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
