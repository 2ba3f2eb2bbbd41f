import json
import pathlib

import pytest

SHARED = pathlib.Path(__file__).resolve().parents[1].parent / "shared"


def shared_json(relpath: str) -> dict:
    """A reference file from ../shared (skip the test cleanly when it is absent)."""
    path = SHARED / relpath
    if not path.exists():
        pytest.skip(f"reference {relpath} not available (../shared absent)")
    return json.loads(path.read_text())


def communicate_all(procs, timeout: float) -> list[tuple[str, str]]:
    """``(stdout, stderr)`` of every process; any still running at the end is killed."""
    try:
        return [p.communicate(timeout=timeout) for p in procs]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.communicate()
