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
(cd "$root" && cargo build --release --quiet -p saltus-cli -p saltus-crosscheck --examples)
(cd "$root" && cargo build --release --quiet -p saltus-cli)
"$py" "$here/compare.py" --root "$root" --out "$here/out" "$@"
