#!/usr/bin/env python3
"""Fails when a figure the README or docs/paper.md attributes to the paper is not in its tables.

    python3 tests/docs/check_paper_figures.py [REPO_ROOT] [PAPER.tex]

The paper is the LaTeX source in ../shared/seed/ (default: the one .txt file there); without it
the check is skipped (exit 77). Its tables are read by label: tab:co3d, tab:objaverse,
tab:linemod (columns SuperGlue ... Ours) and tab:aba (w/o att. ... Ours), rows Angular Error
(mean), Acc@30 and Acc@15.

- README.md: a column whose header starts "paper, Objaverse:" or "paper, LINEMOD:" and names its
  figures ("Acc@15 / Acc@30") holds them for the row's method: `ours` is the paper's Ours,
  `regress` Regress, `relpose` RelPose, or the paper's column named in brackets after the figures
  ("12.1 / 15.1 (SuperGlue)").
- docs/*.md: a table after a marker

      <!-- paper: row=1 2=objaverse:mean/acc30/acc15 -->

  has in column 2 the paper's figures for the paper column named in column 1 (the text before
  any " (" in the cell).
"""

import glob
import os
import re
import sys

from doc_tables import column_spec  # beside this script (Python puts its folder on the path)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
METRICS = {"angular error": "mean", "acc @ $30": "acc30", "acc @ $15": "acc15"}
README_NAMES = {"ours": "Ours", "regress": "Regress", "relpose": "RelPose"}
MARK = re.compile(r"^<!-- paper: (.*) -->$")


def clean(cell):
    cell = re.sub(r"\\textbf\{([^}]*)\}", r"\1", cell)
    cell = re.sub(r"\$\\text\{([^}]*)\}\*\$", r"\1*", cell)
    return cell.replace("$", "").strip()


def paper_tables(tex):
    """{label: {column: {metric: "61.5"}}}"""
    out = {}
    for body in re.findall(r"\\begin\{table\}(.*?)\\end\{table\}", tex, re.S):
        label = re.search(r"\\label\{tab:([^}]*)\}", body)
        tabular = re.search(r"\\begin\{tabular\}\{[^}]*\}(.*?)\\end\{tabular\}", body, re.S)
        if not label or not tabular:
            continue
        rows = [r.strip() for r in tabular.group(1).split("\\\\")]
        header, table = None, {}
        for row in rows:
            row = re.sub(r"\\(Xhline\{[^}]*\}|hline)", "", row).strip()
            if not row:
                continue
            cells = [c.strip() for c in row.split("&")]
            if header is None:
                header = [clean(c) for c in cells]
                continue
            name = cells[0].lower()
            metric = next((m for k, m in METRICS.items() if name.startswith(k)), None)
            if metric:
                for col, value in zip(header[1:], cells[1:]):
                    table.setdefault(col, {})[metric] = clean(value)
        out[label.group(1)] = table
    return out


def cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")]


def plain(cell):
    return re.sub(r"[*`]", "", cell).strip()


def tables_after(lines, i):
    j = i + 1
    while j < len(lines) and not lines[j].startswith("|"):
        j += 1
    rows = []
    while j < len(lines) and lines[j].startswith("|"):
        rows.append((j + 1, cells(lines[j])))
        j += 1
    return rows


def check(where, shown, names, paper, table, column, errors):
    figures = [f.strip() for f in shown.split(" / ")]
    if len(figures) != len(names):
        errors.append(f"{where}: '{shown}': {len(names)} figures expected")
        return
    ref = paper.get(table, {}).get(column)
    if ref is None:
        errors.append(f"{where}: the paper's table {table} has no column '{column}'")
        return
    for f, name in zip(figures, names):
        if ref.get(name) != f:
            errors.append(f"{where}: {column} {name} '{f}', the paper's {table}: {ref.get(name)}")


def main():
    root = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else ROOT
    if len(sys.argv) > 2:
        tex_path = sys.argv[2]
    else:
        found = glob.glob(os.path.join(root, "..", "shared", "seed", "*.txt"))
        if not found:
            print("check_paper_figures: no paper in ../shared/seed/: skipped")
            return 77
        tex_path = found[0]
    with open(tex_path, encoding="utf-8") as f:
        paper = paper_tables(f.read())
    for label in ("objaverse", "linemod", "aba"):
        if label not in paper:
            sys.exit(f"check_paper_figures: no table tab:{label} in {tex_path}")
    errors, count = [], 0
    # README: the "paper, DATASET: Acc@15 / Acc@30" columns.
    with open(os.path.join(root, "README.md"), encoding="utf-8") as f:
        lines = f.read().splitlines()
    i = 0
    while i < len(lines):
        if not lines[i].startswith("|"):
            i += 1
            continue
        header = cells(lines[i])
        rows = []
        j = i + 1
        while j < len(lines) and lines[j].startswith("|"):
            rows.append((j + 1, cells(lines[j])))
            j += 1
        for col, h in enumerate(header):
            m = re.match(r"^paper, (Objaverse|LINEMOD): (.*)$", h)
            if not m:
                continue
            table = m.group(1).lower()
            names = ["acc15" if "15" in x else "acc30" if "30" in x else "mean"
                     for x in m.group(2).split(" / ")]
            for n, row in rows[1:]:
                text = plain(row[col])
                if not text:
                    continue
                named = re.match(r"^(.*?) \(([^)]*)\)$", text)
                if named:
                    text, column = named.group(1), named.group(2)
                else:
                    column = README_NAMES.get(plain(row[0]))
                if column is None:
                    errors.append(f"README.md:{n}: no paper column for '{plain(row[0])}'")
                    continue
                check(f"README.md:{n}", text, names, paper, table, column, errors)
                count += 1
        i = j
    # docs/: the marked tables.
    for page in sorted(glob.glob(os.path.join(root, "docs", "*.md"))):
        with open(page, encoding="utf-8") as f:
            lines = f.read().splitlines()
        rel = os.path.relpath(page, root)
        for i, line in enumerate(lines):
            m = MARK.match(line.strip())
            if not m:
                continue
            row_col, spec = column_spec(m.group(1), "row")
            for n, row in tables_after(lines, i)[2:]:
                column = re.sub(r"`|\*\*", "", row[row_col - 1]).split(" (")[0].strip()
                for col, (table, names) in spec.items():
                    text = plain(row[col - 1])
                    if text:
                        check(f"{rel}:{n}", text, names, paper, table, column, errors)
                        count += 1
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        return 1
    print(f"check_paper_figures: {count} cells match the paper's tables ({tex_path})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
