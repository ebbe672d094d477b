#!/usr/bin/env python3
"""Runs the README's quick start and compares what each command prints with what the README shows.

    python3 tests/docs/check_quickstart.py --grop build/bin/grop [--readme README.md] [--keep DIR]

The quick start is the ```console block between the README's two markers,

    <!-- quickstart: ... -->
    ```console
    $ grop COMMAND ...        (a command; a line ending in \\ continues on the next)
    what it prints            (its standard output and error, together)
    ```
    <!-- /quickstart -->

Each command runs in bash, in a fresh temporary folder (the commands' relative paths are under
it), with the given program first on PATH as `grop`, and must exit 0. What it prints must be
what the README shows after both are normalised: times (`0.123 s`, `12.3 ms`, `45 pairs/s`,
`0.00012` in a time column) and the temporary folder's path. The repository's root is in
$GROP_ROOT for commands that read its files.
"""

import argparse
import difflib
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def steps(readme):
    """[(command, expected_lines)] of the marked console block."""
    with open(readme, encoding="utf-8") as f:
        lines = f.read().splitlines()
    try:
        start = next(i for i, l in enumerate(lines) if l.startswith("<!-- quickstart:"))
        end = next(i for i, l in enumerate(lines) if l.strip() == "<!-- /quickstart -->")
    except StopIteration:
        sys.exit(f"check_quickstart: {readme} has no <!-- quickstart: --> ... "
                 "<!-- /quickstart --> block")
    block = lines[start + 1:end]
    if not block or not block[0].startswith("```") or block[-1] != "```":
        sys.exit("check_quickstart: the quick start is not one ``` block between its markers")
    out, i, body = [], 0, block[1:-1]
    while i < len(body):
        line = body[i]
        if not line.startswith("$ "):
            if not out:
                sys.exit(f"check_quickstart: output before the first command: {line!r}")
            out[-1][1].append(line)
            i += 1
            continue
        command = line[2:]
        while command.endswith("\\") and i + 1 < len(body):
            i += 1
            command = command[:-1] + " " + body[i].strip()
        out.append((command, []))
        i += 1
    return out


TIME = [
    (re.compile(r"\b\d+(\.\d+)?(e-?\d+)? ?(s|ms|min)\b"), "<time>"),
    (re.compile(r"\b\d+(\.\d+)? pairs/s\b"), "<rate>"),
]


def normalise(text, tmp):
    text = text.replace(tmp + "/", "").replace(tmp, ".")
    lines = []
    for line in text.splitlines():
        for pattern, sub in TIME:
            line = pattern.sub(sub, line)
        lines.append(line.rstrip())
    while lines and not lines[-1]:
        lines.pop()
    return lines


def time_columns(lines):
    """Blanks the cells of Markdown-table columns whose header names a time."""
    out, timecols = [], None
    for line in lines:
        if line.startswith("|"):
            cells = line.strip("|").split("|")
            if timecols is None:
                timecols = {k for k, c in enumerate(cells) if "time" in c.lower()
                            or "s/pair" in c.lower()}
            elif not set(line) <= set("|:- "):
                cells = ["<time>" if k in timecols else c for k, c in enumerate(cells)]
            out.append("|" + "|".join(cells) + "|")
        else:
            timecols = None
            out.append(line)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grop", required=True)
    ap.add_argument("--readme", default=os.path.join(ROOT, "README.md"))
    ap.add_argument("--keep", help="run in this folder and keep it (must not exist)")
    args = ap.parse_args()
    grop = os.path.abspath(args.grop)
    if not os.access(grop, os.X_OK):
        sys.exit(f"check_quickstart: no program at {grop}")
    bindir = tempfile.mkdtemp(prefix="grop-qs-bin-")
    os.symlink(grop, os.path.join(bindir, "grop"))
    if args.keep:
        os.makedirs(args.keep)
        tmp = os.path.realpath(args.keep)
    else:
        tmp = os.path.realpath(tempfile.mkdtemp(prefix="grop-quickstart-"))
    env = dict(os.environ, PATH=bindir + os.pathsep + os.environ.get("PATH", ""),
               GROP_ROOT=ROOT, LC_ALL="C", COLUMNS="100")
    failures = 0
    try:
        for command, expected in steps(args.readme):
            proc = subprocess.run(["bash", "-c", "set -o pipefail; " + command], cwd=tmp,
                                  env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  text=True, timeout=300)
            got = time_columns(normalise(proc.stdout, tmp))
            want = time_columns(normalise("\n".join(expected), tmp))
            if proc.returncode != 0:
                print(f"check_quickstart: '$ {command}' exited {proc.returncode}:\n{proc.stdout}",
                      file=sys.stderr)
                failures += 1
                break
            if got != want:
                failures += 1
                print(f"check_quickstart: '$ {command}' printed other than the README shows "
                      "(after normalising times and paths):", file=sys.stderr)
                sys.stderr.writelines(l + "\n" for l in difflib.unified_diff(
                    want, got, "README.md", "the program", lineterm=""))
            else:
                print(f"ok: $ {command}")
    finally:
        shutil.rmtree(bindir, ignore_errors=True)
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print(f"check_quickstart: {failures} command(s) differ from the README's quick start",
              file=sys.stderr)
        return 1
    print("check_quickstart: the README's quick start prints what it shows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
