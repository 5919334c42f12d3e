"""Fixtures of the Python test suite: the repository, and the command-line program whose
``--json`` output the bindings are checked against: the one the README's
``cargo test --release --workspace`` builds (built here by the same command with ``--no-run`` if
it is not fresh, which after the README's test command it is); ``SALTUS_BIN`` overrides the
path)."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


def _binary() -> pathlib.Path:
    """``SALTUS_BIN`` if set; else the CLI as ``cargo test --release --workspace`` makes it (built on
    the first run, a moment when it is fresh; the path from cargo's own report, so a
    ``CARGO_TARGET_DIR`` is followed); else whatever build is in ``target/``."""
    env = os.environ.get("SALTUS_BIN")
    if env:
        return pathlib.Path(env)
    try:
        p = subprocess.run(
            # The workspace's test build: its features differ from `cargo build -p saltus-cli`'s,
            # so building that instead would compile a second CLI.
            ["cargo", "test", "--release", "--workspace", "--no-run", "--message-format=json"],
            cwd=REPO,
            capture_output=True,
            text=True,
        )
    except FileNotFoundError:
        p = None
    if p is not None and p.returncode == 0:
        for line in p.stdout.splitlines():
            try:
                msg = json.loads(line)
            except json.JSONDecodeError:
                continue
            if msg.get("reason") == "compiler-artifact" and msg.get("executable"):
                if msg["target"]["name"] == "saltus" and not msg["profile"]["test"]:
                    return pathlib.Path(msg["executable"])
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "saltus"
        if p.exists():
            return p
    return REPO / "target" / "release" / "saltus"


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; ``cli(args)`` returns its stdout, ``cli(args, json=True)`` the parsed
    JSON, ``cli(args, fail=True)`` its stderr (and asserts a non-zero exit)."""
    binary = _binary()
    if not binary.exists():
        pytest.fail(f"the saltus CLI could not be built ({binary}): run `cargo test --release --workspace`")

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
