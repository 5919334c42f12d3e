#!/usr/bin/env python3
"""Checks that an output only gained information: every JSON key of BEFORE is in AFTER with the
same value (recursively; lists the same length; numbers compared as the text JSON wrote, so a
last-digit change shows), and every CSV column of BEFORE is in AFTER with the same cells. Lists
the keys and columns AFTER added and any CSV columns that moved. Exit 1 on any loss or change.
Usage: tools/golden/subset.py BEFORE AFTER   (JSON lines or CSV files, by extension/content)"""
import csv, json, sys
from decimal import Decimal

def load_json(path):
    with open(path) as f:
        return [json.loads(l, parse_float=Decimal) for l in f if l.strip()]

def walk(a, b, where, added, bad):
    if isinstance(a, dict):
        if not isinstance(b, dict):
            bad.append(f"{where}: object became {type(b).__name__}"); return
        for k in b:
            if k not in a:
                added.add(f"{where}.{k}".lstrip("."))
        for k, v in a.items():
            if k not in b:
                bad.append(f"{where}.{k}: missing"); continue
            walk(v, b[k], f"{where}.{k}", added, bad)
    elif isinstance(a, list):
        if not isinstance(b, list) or len(a) != len(b):
            bad.append(f"{where}: list changed length"); return
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{where}[]", added, bad)
    elif a != b or type(a) is not type(b):
        bad.append(f"{where}: {a!r} -> {b!r}")

def main(before, after):
    added, bad = set(), []
    try:
        a, b = load_json(before), load_json(after)
        if len(a) != len(b):
            bad.append("number of JSON documents changed")
        for x, y in zip(a, b):
            walk(x, y, "", added, bad)
    except (json.JSONDecodeError, UnicodeDecodeError):
        with open(before) as f:
            ra = list(csv.reader(f))
        with open(after) as f:
            rb = list(csv.reader(f))
        ha, hb = ra[0], rb[0]
        if len(ra) != len(rb):
            bad.append("row count changed")
        for j, name in enumerate(ha):
            if name not in hb:
                bad.append(f"column {name}: missing"); continue
            k = hb.index(name)
            if any(x[j] != y[k] for x, y in zip(ra[1:], rb[1:])):
                bad.append(f"column {name}: cells changed")
        added = {c for c in hb if c not in ha}
        kept = [c for c in hb if c in ha]
        if kept != ha:
            print(f"{after}: columns moved: {','.join(kept)}")
    if added:
        print(f"{after}: added {', '.join(sorted(added))}")
    for m in bad[:20]:
        print(f"{after}: {m}")
    return 1 if bad else 0

if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
