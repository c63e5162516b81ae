"""Shared fixtures: the benchmark data folder, a private spectrum cache."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    """``$ICSKM_DATA`` or ``../shared/data`` beside the checkout."""
    env = os.environ.get("ICSKM_DATA")
    return Path(env) if env else ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def data():
    d = data_dir()
    if not (d / "tosca" / "meshes").is_dir():
        pytest.skip(f"benchmark data not found at {d} (set ICSKM_DATA to a copy of the TOSCA/SCAPE layout)")
    return d


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Tests never touch the user's cache; the folder is shared within the session."""
    old = os.environ.get("ICSKM_CACHE_DIR")
    os.environ["ICSKM_CACHE_DIR"] = str(tmp_path_factory.mktemp("icskm-cache"))
    yield
    if old is None:
        os.environ.pop("ICSKM_CACHE_DIR", None)
    else:
        os.environ["ICSKM_CACHE_DIR"] = old
