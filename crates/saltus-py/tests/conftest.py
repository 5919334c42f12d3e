"""Fixtures of the Python test suite: the repository, and the command-line program whose
``--json`` output the bindings are checked against (built by ``cargo test`` / ``cargo build``
before this suite runs; ``SALTUS_BIN`` overrides the path)."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def _binary() -> pathlib.Path:
    env = os.environ.get("SALTUS_BIN")
    if env:
        return pathlib.Path(env)
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "saltus"
        if p.exists():
            return p
    return REPO / "target" / "debug" / "saltus"


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; ``cli(args)`` returns its stdout, ``cli(args, json=True)`` the parsed
    JSON, ``cli(args, fail=True)`` its stderr (and asserts a non-zero exit)."""
    binary = _binary()
    if not binary.exists():
        pytest.fail(f"the saltus CLI is not built at {binary}: run `cargo build` first")

    def run(args, *, json_out=False, fail=False, cwd=None):
        p = subprocess.run(
            [str(binary), *map(str, args)],
            capture_output=True,
            text=True,
            cwd=cwd or REPO,
        )
        if fail:
            assert p.returncode != 0, p.stdout
            return p.stderr
        assert p.returncode == 0, p.stderr
        return json.loads(p.stdout) if json_out else p.stdout

    return run


@pytest.fixture(scope="session")
def scenario_path(repo) -> pathlib.Path:
    return repo / "examples" / "scenarios" / "grandstand.toml"
