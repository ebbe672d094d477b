#!/usr/bin/env python3
"""Fails when a published list's count or sha256 in docs/protocols.md is not the list's own.

    python3 tests/docs/check_list_hashes.py [REPO_ROOT]

Reads the table rows of docs/protocols.md that name a list file, its pair count and its sha256,

    | `grop-synth-mini.json` | 512 | `1e9d6328...` | yes |

and compares them with the `count` and `sha256` fields of pairs/lists/FILE where it is in the
repository (the full-size jitter variants are not: `grop make-pairs` writes them). Every list in
pairs/lists/ must have a row.
"""

import json
import os
import re
import sys

ROW = re.compile(r"^\| `([^`]+\.json)`[^|]*\| ([0-9,]+) \| `([0-9a-f]{64})` \|")


def main():
    root = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.dirname(
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    page = os.path.join(root, "docs", "protocols.md")
    errors, rows = [], {}
    with open(page, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            m = ROW.match(line)
            if m:
                rows[m.group(1)] = (n, int(m.group(2).replace(",", "")), m.group(3))
    lists = os.path.join(root, "pairs", "lists")
    checked = 0
    for name in sorted(os.listdir(lists)):
        if not name.endswith(".json"):
            continue
        if name not in rows:
            errors.append(f"docs/protocols.md: no row for pairs/lists/{name}")
            continue
        with open(os.path.join(lists, name), encoding="utf-8") as f:
            data = json.load(f)
        n, count, sha = rows[name]
        if data.get("count") != count or data.get("sha256") != sha:
            errors.append(f"docs/protocols.md:{n}: {name}: {count} pairs, {sha}; the list has "
                          f"{data.get('count')} pairs, {data.get('sha256')}")
        checked += 1
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        return 1
    print(f"check_list_hashes: {checked} published lists match docs/protocols.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
