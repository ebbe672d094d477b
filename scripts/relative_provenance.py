#!/usr/bin/env python3
"""Rewrites the absolute paths that results provenance files record into the form `grop` now
writes (grop/results.h, RecordedPath): relative to the results file's folder when the named file
lies in this repository. For provenance written before that rule, such as the published
leaderboards' (reports/leaderboard/*/), whose paths named the machine that ran them
(/work/main/...).

Only the path strings change, in place, byte for byte elsewhere; each path is matched to a file of
this checkout by its longest suffix that exists here, and refused when the file's content does not
match what the provenance recorded (the sha256 of a method's input, the pair list's own hash).

    python3 scripts/relative_provenance.py reports/leaderboard/*/*.json
"""
import hashlib
import json
import os
import re
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def in_repo(abs_path):
    parts = abs_path.strip("/").split("/")
    for i in range(len(parts)):
        candidate = os.path.join(REPO, *parts[i:])
        if os.path.isfile(candidate):
            return candidate
    return None


def check(found, entry, key, prov_file):
    if key == "inputs" and entry.get("sha256"):
        with open(found, "rb") as f:
            got = hashlib.sha256(f.read()).hexdigest()
        if got != entry["sha256"]:
            sys.exit(f"{prov_file}: {found} has sha256 {got}, the provenance recorded {entry['sha256']}")
    if key == "pairs" and entry.get("sha256"):
        with open(found, encoding="utf-8") as f:
            got = json.load(f).get("sha256")
        if got != entry["sha256"]:
            sys.exit(f"{prov_file}: {found} is list {got}, the provenance recorded {entry['sha256']}")


def main(files):
    changed = 0
    for prov_file in files:
        with open(prov_file, encoding="utf-8") as f:
            text = f.read()
        prov = json.loads(text)
        if prov.get("format") != "grop-results-provenance":
            continue
        folder = os.path.dirname(os.path.abspath(prov_file))
        entries = [("pairs", prov.get("pairs", {}))]
        entries += [("inputs", e) for e in (prov.get("method", {}).get("inputs") or {}).values()]
        for key, entry in entries:
            path = entry.get("path", "")
            if not path.startswith("/"):
                continue
            found = in_repo(path)
            if not found:
                continue  # outside this repository: stays absolute, as grop writes it
            check(found, entry, key, prov_file)
            rel = os.path.relpath(found, folder)
            old = '"path": ' + json.dumps(path)
            if text.count(old) < 1:
                sys.exit(f"{prov_file}: cannot find {old}")
            text = text.replace(old, '"path": ' + json.dumps(rel))
        if text != open(prov_file, encoding="utf-8").read():
            with open(prov_file + ".tmp", "w", encoding="utf-8") as f:
                f.write(text)
            os.replace(prov_file + ".tmp", prov_file)
            changed += 1
    print(f"{changed} of {len(files)} files rewritten")


if __name__ == "__main__":
    main(sys.argv[1:])
