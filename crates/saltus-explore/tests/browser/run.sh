#!/usr/bin/env bash
# The browser tests of `saltus explore` (issue #25): builds the CLI (release: the latencies are
# measured), installs Debian's chromium if it is missing and
# playwright, pytest and Pillow from PyPI into a virtual environment (never `playwright install`:
# the browser is Debian's), and runs tests/browser/test_explore.py.
#
# Artefacts (screenshots of each view, latency.json) go to $ARTEFACTS, by default
# target/explore-browser. Skips, with a message and exit status 0, only where no browser can be
# installed. Environment: PROFILE (cargo profile, default release; the latency limits are
# asserted only for release, recorded for any), ARTEFACTS, CHROMIUM.
set -euo pipefail
root="$(cd "$(dirname "$0")/../../../.." && pwd)"
cd "$root"
export PROFILE="${PROFILE:-release}"
profile="$PROFILE"
export ARTEFACTS="${ARTEFACTS:-$root/target/explore-browser}"
chromium="${CHROMIUM:-/usr/bin/chromium}"

if [ ! -x "$chromium" ]; then
    if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
        echo "explore browser tests: installing Debian's chromium"
        apt-get update -qq >/dev/null 2>&1 || true
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1 || true
    fi
fi
if [ ! -x "$chromium" ]; then
    echo "explore browser tests: SKIPPED: no browser at $chromium and none could be installed (apt-get install chromium failed or is not available)"
    exit 0
fi
# The library's figures need no system font (a bundled one); the page's text uses the browser's
# default sans-serif, which chromium brings through its fontconfig dependencies.

venv="$root/target/explore-browser-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q playwright pytest pillow

# SALTUS_BIN: a CLI already built (CI passes the one of `cargo test --release --workspace`);
# else it is built here.
if [ -z "${SALTUS_BIN:-}" ]; then
    cargo build -q --profile "$profile" -p saltus-cli --bin saltus
    dir="$root/target/$([ "$profile" = dev ] && echo debug || echo "$profile")"
    SALTUS_BIN="$dir/saltus"
fi
export SALTUS_BIN CHROMIUM="$chromium"

rm -rf "$ARTEFACTS"
mkdir -p "$ARTEFACTS"
uptime > "$ARTEFACTS/uptime.txt"
"$venv/bin/python" -m pytest -q "$root/crates/saltus-explore/tests/browser/test_explore.py" "$@"
echo "explore browser tests: screenshots and latency.json in $ARTEFACTS"
