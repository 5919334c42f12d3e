#!/usr/bin/env python3
"""Runs every example command of the documentation: README.md, docs/*.md, the crates' READMEs
and the "Examples:" of every `saltus <command> --help`. Each must exit 0.

A line is an example when it sits in a fenced code block (sh, bash, console, text or none) and
starts with `saltus ` or `cargo run --release -- `; synopses (with `[`, `|`, `...`, `<` or an
upper-case placeholder such as FILE or N) are usage, not examples, and are skipped, as are
`reproduce` (the main job, a minute) and `explore` (a server that runs until stopped).
Each runs in a fresh temporary directory that links `examples/` of the repository, so outputs
land there; the pages run side by side, and the five slowest examples are listed. Usage:
check.py SALTUS_BINARY
"""

from __future__ import annotations

import concurrent.futures
import os
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[2]
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*([=:/.,][A-Z0-9_.:/,=]*)?$")
SKIP = {"reproduce": "the main job (README quick start)", "explore": "a server"}


def commands_in_markdown(path: pathlib.Path):
    fence = None
    for n, line in enumerate(path.read_text().splitlines(), 1):
        s = line.strip()
        if s.startswith("```"):
            fence = None if fence is not None else s[3:].strip()
            continue
        if fence is None or fence not in ("", "sh", "bash", "console", "text", "shell"):
            continue
        s = s.removeprefix("$ ")
        if s.startswith("cargo run --release -- "):
            s = "saltus " + s[len("cargo run --release -- ") :]
        if s.startswith("saltus "):
            yield f"{path.relative_to(REPO)}:{n}", s


def commands_in_help(binary: str):
    top = subprocess.run([binary, "--help"], capture_output=True, text=True).stdout
    names = []
    in_commands = False
    for line in top.splitlines():
        if line.startswith("Commands:"):
            in_commands = True
            continue
        if in_commands:
            if not line.startswith("  "):
                break
            names.append(line.split()[0])
    for name in names:
        if name == "help":
            continue
        text = subprocess.run([binary, name, "--help"], capture_output=True, text=True).stdout
        after = text.split("Examples:", 1)
        if len(after) < 2:
            continue
        for line in after[1].splitlines():
            s = line.strip()
            if s.startswith("saltus "):
                yield f"saltus {name} --help", re.split(r"\s{2,}", s)[0]


def runnable(cmd: str):
    """The argument list, or the reason the line is not an example."""
    cmd = cmd.split(" #", 1)[0].strip()
    if any(c in cmd for c in "[|<") or "..." in cmd:
        return None, "synopsis"
    try:
        args = shlex.split(cmd)
    except ValueError:
        return None, "not shell syntax"
    if len(args) < 2:
        return None, "no command"
    if args[1] in SKIP:
        return None, SKIP[args[1]]
    if any(PLACEHOLDER.match(a) for a in args[1:]):
        return None, "placeholder"
    return args[1:], None


def run_page(binary: str, page: list[tuple[str, str]]):
    """Runs one page's examples in order in one fresh directory: (ran, failures, skipped
    reasons, (seconds, where, command) of each run)."""
    ran, failed, skipped, times = 0, [], [], []
    with tempfile.TemporaryDirectory() as d:
        (pathlib.Path(d) / "examples").symlink_to(REPO / "examples")
        for where, cmd in page:
            args, why = runnable(cmd)
            if args is None:
                skipped.append(why)
                continue
            t = time.monotonic()
            try:
                p = subprocess.run(
                    [binary, *args], cwd=d, capture_output=True, text=True, timeout=600
                )
                code, err = p.returncode, p.stderr.strip().splitlines()[-1:] or [""]
            except subprocess.TimeoutExpired:
                code, err = "timeout", ["over 600 s"]
            times.append((time.monotonic() - t, where, cmd))
            ran += 1
            if code != 0:
                failed.append(f"{where}: {cmd}\n    exit {code}: {err[0]}")
    return ran, failed, skipped, times


def main() -> int:
    binary = str(pathlib.Path(sys.argv[1]).resolve())
    sources = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    sources += sorted(REPO.glob("crates/*/README.md"))
    found = [c for p in sources for c in commands_in_markdown(p)]
    found += list(commands_in_help(binary))
    # The examples of one page run in order in one directory (a merge after its shards); the
    # pages run side by side, one per core (many examples are short and single-threaded).
    pages: dict[str, list[tuple[str, str]]] = {}
    for where, cmd in found:
        pages.setdefault(where.split(":")[0], []).append((where, cmd))
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        results = list(pool.map(lambda page: run_page(binary, page), pages.values()))
    ran = sum(r[0] for r in results)
    failed = [f for r in results for f in r[1]]
    skipped: dict[str, int] = {}
    for r in results:
        for why in r[2]:
            skipped[why] = skipped.get(why, 0) + 1
    print(f"doc examples: {ran} run, {len(failed)} failed; skipped {skipped}")
    slow = sorted((t for r in results for t in r[3]), reverse=True)
    for seconds, where, cmd in slow[:5]:
        print(f"  {seconds:6.1f} s  {where}: {cmd}")
    for f in failed:
        print(f)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
