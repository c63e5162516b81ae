"""What a stored benchmark result is keyed by (a re-run skips a pair only when nothing it depends on changed)."""

from dataclasses import replace

from icskm_core import __version__
from icskm_core.bench import PROTOCOL_REVISION, PairJob


def test_icskm_results_follow_the_package_version_and_the_preset():
    job = PairJob(root="/data", source="cat0", target="cat6")
    assert job.params()["version"] == __version__
    assert replace(job, preset="accurate").params_hash() != job.params_hash()
    assert replace(job, root="/elsewhere").params_hash() == job.params_hash()  # where the data lives does not matter


def test_peer_results_follow_the_peer_and_the_protocol_not_the_engine(monkeypatch):
    job = PairJob(root="/data", source="cat0", target="cat6", method="pyfm-zoomout", init="landmarks:5")
    p = job.params()
    assert "preset" not in p and __version__ not in p["version"]
    assert p["version"].startswith("pyfmaps ") and p["version"].endswith(f"protocol {PROTOCOL_REVISION}")
    assert replace(job, preset="thorough").params_hash() == job.params_hash()
    assert replace(job, init="landmarks:10").params_hash() != job.params_hash()
    before = job.params_hash()
    monkeypatch.setattr("icskm_core.bench.PROTOCOL_REVISION", PROTOCOL_REVISION + 1)
    assert job.params_hash() != before
