#!/usr/bin/env python3
"""Fails when a figure in the README's results tables is not the published leaderboard's.

    python3 tests/docs/check_readme_results.py [REPO_ROOT]

Each results table in README.md follows a marker naming the file it is taken from,

    <!-- leaderboard: reports/leaderboard/grop-synth-mini.leaderboard.csv -->

(the file `grop report` wrote, which the PublishedLeaderboard test checks against the per-pair
results). A table's first column is the method; its other columns are matched by their header:

    fallbacks, n, failures     -> fallbacks, n, failures (integers, "1,234" allowed)
    mean err. / median err.    -> mean_err_deg / median_err_deg
    Acc@15 / Acc@30            -> acc15_pct / acc30_pct ("35.7 [31.4, 40.2]": the interval too)
    s/pair                     -> mean_time_s
    vs best                    -> acc30_vs_best (the McNemar p, as written)
    anything starting "paper"  -> not checked (the paper's own figures)

A figure must be the file's value rounded to the decimals the README shows (so 0.08 stands for
0.0801, and 75.1 for 75.0697). Every row of the file must be in its table, each method once, and
every published leaderboard of the headline lists must have a table.

Tables in docs/*.md that quote leaderboard figures follow a marker saying which column holds
which figure (columns counted from 1; a cell may hold several figures joined by " / ", and an
empty cell is not checked):

    <!-- figures: method=1 4=grop-synth-mini:acc30_pct 7=lmo-mini:mean_err_deg/acc30_pct -->

Each figure must be the named leaderboard's (reports/leaderboard/LIST.leaderboard.csv) value for
the row's method, rounded to the decimals shown.
"""

import csv
import os
import re
import sys

from doc_tables import column_spec  # beside this script (Python puts its folder on the path)

FIGURES = re.compile(r"^<!-- figures: (.*) -->$")
HEADLINE = ["grop-synth-mini", "grop-synth-test", "grop-synth-inplane-mini", "lmo-mini"]
MARK = re.compile(r"^<!-- leaderboard: (\S+\.leaderboard\.csv) -->$")
COLUMNS = [  # (header test, csv field, kind)
    (lambda h: h.startswith("paper"), None, None),
    (lambda h: h.startswith("fallbacks"), "fallbacks", "int"),
    (lambda h: h.startswith("failures"), "failures", "int"),
    (lambda h: h == "n" or h.startswith("pairs"), "n", "int"),
    (lambda h: h.startswith("mean err"), "mean_err_deg", "num"),
    (lambda h: h.startswith("median err"), "median_err_deg", "num"),
    (lambda h: h.startswith("acc@15"), "acc15", "acc"),
    (lambda h: h.startswith("acc@30"), "acc30", "acc"),
    (lambda h: "s/pair" in h, "mean_time_s", "num"),
    (lambda h: h.startswith("vs best"), "acc30_vs_best", "str"),
]


def plain(cell):
    return re.sub(r"[*`]", "", cell).strip()


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def same(shown, value):
    """shown (README text) is value rounded to shown's decimals."""
    shown = shown.strip()
    decimals = len(shown.split(".")[1]) if "." in shown else 0
    return f"{float(value):.{decimals}f}" == shown


def check_table(path, rows_csv, header, body, errors, where):
    fields = []
    for h in header[1:]:
        key = plain(h).lower()
        for test, field, kind in COLUMNS:
            if test(key):
                fields.append((field, kind))
                break
        else:
            errors.append(f"{where}: column '{h}' is not a leaderboard column (rename it, or "
                          "start it with 'paper' if it is not GROP's)")
            fields.append((None, None))
    by_method = {r["method"]: r for r in rows_csv}
    seen = set()
    for line in body:
        row = cells(line)
        method = plain(row[0]).split(" ")[0]
        if method not in by_method:
            errors.append(f"{where}: method '{method}' is not in {path}")
            continue
        if method in seen:
            errors.append(f"{where}: method '{method}' twice")
        seen.add(method)
        ref = by_method[method]
        for (field, kind), cell in zip(fields, row[1:]):
            if field is None:
                continue
            text = plain(cell)
            if kind == "str":
                if text != ref[field]:
                    errors.append(f"{where}: {method} {field}: README '{text}', {path} "
                                  f"'{ref[field]}'")
                continue
            if kind == "int":
                number = text.split(" ")[0].replace(",", "")
                if number != ref[field]:
                    errors.append(f"{where}: {method} {field}: README '{text}', {path} "
                                  f"{ref[field]}")
                continue
            if kind == "acc":
                m = re.match(r"^([0-9.]+)(?:\s*\[([0-9.]+),\s*([0-9.]+)\])?$", text)
                if not m:
                    errors.append(f"{where}: {method} {field}: '{text}' is not a figure")
                    continue
                pairs = [(m.group(1), ref[field + "_pct"])]
                if m.group(2):
                    pairs += [(m.group(2), ref[field + "_lo"]), (m.group(3), ref[field + "_hi"])]
                for shown, value in pairs:
                    if not same(shown, value):
                        errors.append(f"{where}: {method} {field}: README '{shown}', {path} "
                                      f"{value}")
                continue
            if not re.match(r"^[0-9.]+$", text) or not same(text, ref[field]):
                errors.append(f"{where}: {method} {field}: README '{text}', {path} {ref[field]}")
    for method in by_method:
        if method not in seen:
            errors.append(f"{where}: {path} has '{method}', the table does not")


def load_board(root, name, cache):
    if name not in cache:
        path = os.path.join(root, "reports", "leaderboard", name + ".leaderboard.csv")
        with open(path, newline="", encoding="utf-8") as f:
            cache[name] = {r["method"]: r for r in csv.DictReader(f)}
    return cache[name]


def check_doc_figures(root, page, errors):
    """Checks the tables of PAGE that follow a <!-- figures: --> marker; their names."""
    with open(os.path.join(root, page), encoding="utf-8") as f:
        lines = f.read().splitlines()
    cache, checked = {}, []
    for i, line in enumerate(lines):
        m = FIGURES.match(line.strip())
        if not m:
            continue
        method_col, spec = column_spec(m.group(1), "method")
        j = i + 1
        while j < len(lines) and not lines[j].startswith("|"):
            j += 1
        rows = []
        while j < len(lines) and lines[j].startswith("|"):
            rows.append((j + 1, cells(lines[j])))
            j += 1
        for n, row in rows[2:]:
            method = plain(row[method_col - 1]).split(" ")[0]
            for col, (board, fields) in spec.items():
                text = plain(row[col - 1])
                if not text:
                    continue
                where = f"{page}:{n}"
                try:
                    ref = load_board(root, board, cache)
                except OSError:
                    errors.append(f"{where}: no leaderboard {board}")
                    continue
                if method not in ref:
                    errors.append(f"{where}: method '{method}' is not in {board}'s leaderboard")
                    continue
                shown = [t.strip() for t in text.split(" / ")]
                if len(shown) != len(fields):
                    errors.append(f"{where}: '{text}': {len(fields)} figures expected")
                    continue
                for t, field in zip(shown, fields):
                    value = ref[method][field]
                    if not re.match(r"^[0-9.]+$", t) or not same(t, value):
                        errors.append(f"{where}: {method} {board} {field}: '{t}', the "
                                      f"leaderboard {value}")
        checked.append(f"{page}:{i + 1}")
    return checked


def main():
    root = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.dirname(
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    readme = os.path.join(root, "README.md")
    with open(readme, encoding="utf-8") as f:
        lines = f.read().splitlines()
    errors, checked = [], []
    i = 0
    while i < len(lines):
        m = MARK.match(lines[i].strip())
        if not m:
            i += 1
            continue
        path = m.group(1)
        where = f"README.md:{i + 1}"
        j = i + 1
        while j < len(lines) and not lines[j].startswith("|"):
            j += 1
        table = []
        while j < len(lines) and lines[j].startswith("|"):
            table.append(lines[j])
            j += 1
        if len(table) < 3:
            errors.append(f"{where}: no table after the marker")
            i = j
            continue
        full = os.path.join(root, path)
        if not os.path.exists(full):
            errors.append(f"{where}: {path} does not exist")
            i = j
            continue
        with open(full, newline="", encoding="utf-8") as f:
            rows_csv = list(csv.DictReader(f))
        check_table(path, rows_csv, cells(table[0]), table[2:], errors, where)
        checked.append(path)
        i = j
    for page in sorted(os.listdir(os.path.join(root, "docs"))):
        if page.endswith(".md"):
            checked += check_doc_figures(root, os.path.join("docs", page), errors)
    for name in HEADLINE:
        path = f"reports/leaderboard/{name}.leaderboard.csv"
        if path not in checked:
            errors.append(f"README.md: no results table marked as taken from {path}")
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        print(f"check_readme_results: {len(errors)} figure(s) differ from the published files",
              file=sys.stderr)
        return 1
    print(f"check_readme_results: {len(checked)} tables match " + ", ".join(checked))
    return 0


if __name__ == "__main__":
    sys.exit(main())
