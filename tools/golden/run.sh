#!/usr/bin/env bash
# Golden outputs of the CLI: runs every case of cases.txt with the given binary into OUT (one
# directory per case: the files it wrote, stdout, stderr, rc). Compare two runs with `diff -r`.
# Usage: tools/golden/run.sh BINARY OUT [CASE-PATTERN]
set -uo pipefail
S="$(realpath "$1")"; OUT="$2"; PAT="${3:-.}"
R="$(cd "$(dirname "$0")/../.." && pwd)"
mkdir -p "$OUT"
while IFS=$'\t' read -r name args; do
    [[ -z "$name" || "$name" == \#* ]] && continue
    [[ "$name" =~ $PAT ]] || continue
    d="$OUT/$name"; rm -rf "$d"; mkdir -p "$d/files"
    start=$(date +%s.%N)
    (cd "$d/files" && S="$S" R="$R" bash -c "\"\$S\" ${args//\$S/\"\$S\"}" >"$d/stdout" 2>"$d/stderr"; echo $? >"$d/rc")
    end=$(date +%s.%N)
    printf '%-22s rc=%s %6.2fs\n' "$name" "$(cat "$d/rc")" "$(echo "$end - $start" | bc)"
done < "$R/tools/golden/cases.txt"
