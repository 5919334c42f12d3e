#!/usr/bin/env bash
# Side-by-side comparison of saltus with scipy's solve_ivp (and diffsol) on the Fig-6 sweep.
# Installs its own Python dependencies into bench/compare/.venv.
#   bash bench/compare/run.sh           full run (several minutes), writes bench/compare/out/
#   bash bench/compare/run.sh --quick   tiny sizes (the CI smoke run)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" || { rm -rf "$venv"; python3 -m virtualenv "$venv" 2>/dev/null; } || true
fi
if [ -x "$venv/bin/python" ]; then
    py="$venv/bin/python"
else
    # No venv module: fall back to the user site of the machine's Python.
    py=python3
    pip_user=--user
fi
"$py" -m pip install --quiet --disable-pip-version-check ${pip_user:-} numpy scipy matplotlib mpmath
# The examples with the workspace's features (what `cargo test --release --workspace` built, so
# after it this compiles nothing); the CLI unless SALTUS_BIN names one already built.
(cd "$root" && cargo build --release --quiet --workspace --examples)
if [ -z "${SALTUS_BIN:-}" ]; then
    (cd "$root" && cargo build --release --quiet -p saltus-cli)
fi
export SALTUS_BIN="${SALTUS_BIN:-$root/target/release/saltus}"
"$py" "$here/compare.py" --root "$root" --out "$here/out" "$@"
