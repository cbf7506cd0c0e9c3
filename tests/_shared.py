"""Where the shared development data (``../shared/data``) lies, for tests and benchmarks.

``SKSLICE_SHARED_DATA`` names the folder explicitly; otherwise ``shared/data`` is looked
for beside the repository root and one level further up (a git worktree kept in a
sub-folder of the folder that holds ``shared/``).
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def shared_data_dir() -> Path:
    """Return the shared data folder (it may not exist: callers skip when it is absent)."""
    env = os.environ.get("SKSLICE_SHARED_DATA")
    if env:
        return Path(env)
    candidates = [ROOT.parent / "shared" / "data", ROOT.parents[1] / "shared" / "data"]
    return next((p for p in candidates if p.is_dir()), candidates[0])


DATA = shared_data_dir()
OCID = DATA / "ocid"
YCB = DATA / "ycb"
