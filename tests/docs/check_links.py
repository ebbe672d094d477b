#!/usr/bin/env python3
"""Fails when a relative link in README.md or docs/*.md does not resolve to a file of the repo.

    python3 tests/docs/check_links.py [REPO_ROOT]

Checks every Markdown link [text](target) and image ![alt](target) whose target is not a URL:
the path, relative to the page, must exist; a #fragment must be a heading of the target page
(GitHub's anchors: lower case, punctuation dropped, spaces as hyphens). Code blocks are skipped.
Every Markdown table row must have its header's number of cells. Also fails when README.md grows past the front page's bounds (300 lines, 25 KB: issue 44): the
reference belongs in docs/.
"""

import os
import re
import sys

README_MAX_LINES, README_MAX_BYTES = 300, 25 * 1024
# Pages written on other branches at the same time; linked by name before they land.
PENDING = {"docs/python.md", "docs/captures.md"}
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def anchors(path):
    out, fence = set(), False
    counts = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.lstrip().startswith("```"):
                fence = not fence
                continue
            m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
            if fence or not m:
                continue
            slug = m.group(1).strip().lower()
            slug = re.sub(r"[^\w\- ]", "", slug).replace(" ", "-")
            n = counts.get(slug, 0)
            counts[slug] = n + 1
            out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def main():
    root = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.dirname(
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    pages = ["README.md"] + sorted(
        os.path.join("docs", p) for p in os.listdir(os.path.join(root, "docs"))
        if p.endswith(".md"))
    errors, count = [], 0
    with open(os.path.join(root, "README.md"), "rb") as f:
        data = f.read()
    nlines = data.count(b"\n")
    if nlines > README_MAX_LINES or len(data) > README_MAX_BYTES:
        errors.append(f"README.md: {nlines} lines, {len(data)} bytes: over "
                      f"{README_MAX_LINES} lines or {README_MAX_BYTES} bytes (move reference "
                      "material into docs/)")
    for page in pages:
        fence = False
        with open(os.path.join(root, page), encoding="utf-8") as f:
            lines = f.read().splitlines()
        header = None  # cells of the table being read: every row must have as many
        for n, line in enumerate(lines, 1):
            if line.lstrip().startswith("```"):
                fence = not fence
                continue
            if fence:
                continue
            if line.startswith("|"):
                cells = len(re.sub(r"\\\|", "", line).strip().strip("|").split("|"))
                if header is None:
                    header = cells
                elif cells != header:
                    errors.append(f"{page}:{n}: a table row of {cells} cells under a header "
                                  f"of {header}")
            else:
                header = None
            for target in LINK.findall(re.sub(r"`[^`]*`", "", line)):
                if re.match(r"^[a-z]+:", target):
                    continue
                count += 1
                path, _, frag = target.partition("#")
                full = os.path.normpath(os.path.join(root, os.path.dirname(page), path)) \
                    if path else os.path.join(root, page)
                rel = os.path.relpath(full, root)
                if not full.startswith(os.path.abspath(root)) and not os.path.exists(full):
                    errors.append(f"{page}:{n}: {target}: outside the repository")
                    continue
                if not os.path.exists(full):
                    if rel not in PENDING:
                        errors.append(f"{page}:{n}: {target}: no such file ({rel})")
                    continue
                if frag and full.endswith(".md") and frag not in anchors(full):
                    errors.append(f"{page}:{n}: {target}: no heading '#{frag}' in {rel}")
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        return 1
    print(f"check_links: {count} relative links in {len(pages)} pages resolve")
    return 0


if __name__ == "__main__":
    sys.exit(main())
