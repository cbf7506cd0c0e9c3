"""Fixtures shared by the tests: the development data in ``../shared/data``."""

from __future__ import annotations

from pathlib import Path

import pytest
from _shared import DATA, OCID, YCB


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Return the shared data folder; the test is skipped, with the reason, when it is absent."""
    if not DATA.is_dir():
        pytest.skip(
            f"the shared data are not available ({DATA} is absent; "
            "set SKSLICE_SHARED_DATA to its folder)"
        )
    return DATA


@pytest.fixture(scope="session")
def ocid_root(shared_data: Path) -> Path:
    """Return the real OCID frames (``shared/data/ocid``); skipped when absent."""
    if not (OCID / "YCB10").is_dir():
        pytest.skip(f"the OCID frames are not available ({OCID} is absent)")
    return OCID


@pytest.fixture(scope="session")
def ycb_dir(shared_data: Path) -> Path:
    """Return the YCB meshes (``shared/data/ycb``); skipped when absent."""
    if not YCB.is_dir():
        pytest.skip(f"the YCB meshes are not available ({YCB} is absent)")
    return YCB
