"""The notebook-style example runs and draws its two figures."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_bifurcation_and_map_example(repo, tmp_path):
    pytest.importorskip("matplotlib")
    script = repo / "examples" / "python" / "bifurcation_and_map.py"
    p = subprocess.run(
        [sys.executable, str(script), "--out", str(tmp_path), "--n", "12", "--steps", "101"],
        capture_output=True, text=True,
    )
    assert p.returncode == 0, p.stderr
    assert "doublings of the cascade: 1.5826698052" in p.stdout
    for name in ["bifurcation.png", "regime_map.png"]:
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
