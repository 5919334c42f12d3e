#!/usr/bin/env bash
# Compares two golden runs of tools/golden/run.sh: files must be byte-identical, except that
# PNG figures are compared by their pixels (png_pixels.py) and
# wall-clock durations ("in 3.5 s", "took 3.5 s", "seconds": 3.5) and the repository's path (a run
# from another worktree) are redacted in text files.
# Usage: tools/golden/compare.sh BEFORE AFTER
set -uo pipefail
A="$1"; B="$2"; bad=0
redact() { sed -E 's#/[^ ",:]*/examples/#<repo>/examples/#g; s/(in|took) [0-9]+(\.[0-9]+)? s/\1 <t> s/g; s/Run time: [0-9.]+ s/Run time: <t> s/g; s/"(elapsed_s|seconds|wall_s|run_time_s)": ?[0-9.e+-]+/"\1":<t>/g' "$1"; }
while IFS= read -r line; do
    case "$line" in
        Only\ in*) echo "$line"; bad=1 ;;
        Files\ *) f1=$(echo "$line" | awk '{print $2}'); f2=$(echo "$line" | awk '{print $4}')
            case "$f1" in
                # Figures: the same pixels, whatever bytes the encoder wrote.
                *.png) if ! python3 "$(dirname "$0")/png_pixels.py" "$f1" "$f2"; then echo "DIFFER: $f1"; bad=1; fi ;;
                *) if ! cmp -s <(redact "$f1") <(redact "$f2"); then echo "DIFFER: $f1"; bad=1; fi ;;
            esac ;;
    esac
done < <(diff -rq "$A" "$B")
[ $bad = 0 ] && echo "golden outputs identical"
exit $bad
