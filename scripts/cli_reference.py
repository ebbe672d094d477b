#!/usr/bin/env python3
"""Writes the generated blocks of docs/cli.md from the program's own --help texts.

    python3 scripts/cli_reference.py [--grop build/bin/grop] [--doc docs/cli.md]
    python3 scripts/cli_reference.py --check [--grop ...]   # the CTest check: exit 1 on a difference

Every subcommand, nested ones included (`grop pairs info`), is found by walking the
"Subcommands:" sections of `grop --help`, `grop SUB --help`, ... Each one's help text goes
between two markers in the page,

    <!-- BEGIN GENERATED: grop pairs info -->
    ```text
    (the output of `grop pairs info --help`)
    ```
    <!-- END GENERATED: grop pairs info -->

and everything outside the markers is hand-written prose, kept as it is. A command the page has
no markers for is added at the end under a heading of its own (move it where it belongs); markers
of a command the program no longer has are an error. --check writes the regenerated page to a
temporary file and compares it with the page, printing a unified diff of any difference.

docs/methods.md gets the same treatment for what `grop methods` prints (every method with each
option's type, default and help), between `<!-- BEGIN OUTPUT: grop methods -->` and
`<!-- END OUTPUT: grop methods -->`.

`grop train` lives in the LibTorch module (build/lib/grop/grop_torch_methods.so): when the
program cannot load it, its help cannot be read, and --check says so and leaves its block
unchecked (a build without LibTorch has no `grop train`); any other command that fails is an
error.
"""

import argparse
import difflib
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN = "<!-- BEGIN GENERATED: {} -->"
END = "<!-- END GENERATED: {} -->"
MARKER = re.compile(r"^<!-- (BEGIN|END) GENERATED: (grop(?: [a-z0-9-]+)*) -->$")
OUTPUT_BEGIN = "<!-- BEGIN OUTPUT: {} -->"
OUTPUT_END = "<!-- END OUTPUT: {} -->"
OUTPUTS = ["grop methods"]  # commands whose output docs/methods.md quotes


def run_help(grop, words, help_flag=True):
    """(ok, text): `grop WORDS --help`'s standard output, with the environment pinned."""
    env = dict(os.environ, COLUMNS="100", LC_ALL="C")
    proc = subprocess.run([grop] + words + (["--help"] if help_flag else []),
                          capture_output=True, text=True, env=env, timeout=60)
    if proc.returncode != 0:
        return False, (proc.stderr or proc.stdout).strip()
    return True, proc.stdout.rstrip("\n")


def subcommands(help_text):
    """The subcommand names a CLI11 help text lists under "Subcommands:"."""
    names, inside = [], False
    for line in help_text.splitlines():
        if line.strip() == "Subcommands:" or line.strip() == "SUBCOMMANDS:":
            inside = True
            continue
        if inside:
            if not line.strip():
                inside = False
                continue
            m = re.match(r"^  ([a-z0-9][a-z0-9-]*)(\s|$)", line)
            if m:
                names.append(m.group(1))
            elif not line.startswith("   "):
                inside = False
    return names


def collect(grop):
    """[(command, ok, text)] for `grop` and every subcommand below it, depth first."""
    out = []

    def walk(words):
        ok, text = run_help(grop, words)
        out.append((" ".join(["grop"] + words), ok, text))
        if ok:
            for name in subcommands(text):
                walk(words + [name])

    walk([])
    return out


def block(command, text):
    return [BEGIN.format(command), "```text", *text.splitlines(), "```", END.format(command)]


def regenerate(page, helps):
    """The page with every generated block replaced; (new_text, problems, unchecked)."""
    known = {c: (ok, t) for c, ok, t in helps}
    lines = page.splitlines()
    out, problems, unchecked, seen = [], [], [], set()
    i = 0
    while i < len(lines):
        m = MARKER.match(lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        kind, command = m.groups()
        if kind == "END":
            problems.append(f"line {i + 1}: END marker of '{command}' without its BEGIN")
            i += 1
            continue
        j = i + 1
        while j < len(lines) and lines[j] != END.format(command):
            if MARKER.match(lines[j]):
                break
            j += 1
        if j >= len(lines) or lines[j] != END.format(command):
            problems.append(f"line {i + 1}: BEGIN marker of '{command}' without its END")
            out.extend(lines[i:j])
            i = j
            continue
        seen.add(command)
        if command not in known:
            problems.append(f"line {i + 1}: '{command}' is not a subcommand of the program")
            out.extend(lines[i:j + 1])
        else:
            ok, text = known[command]
            if ok:
                out.extend(block(command, text))
            else:
                unchecked.append(f"'{command} --help' failed, its block is kept unchecked: {text}")
                out.extend(lines[i:j + 1])
        i = j + 1
    for command, ok, text in helps:
        if command in seen:
            continue
        if not ok:
            unchecked.append(f"'{command} --help' failed and the page has no block for it: {text}")
            continue
        out.extend(["", f"## `{command}`", "", *block(command, text)])
    return "\n".join(out) + "\n", problems, unchecked


def fill_outputs(page, grop):
    """The page with each OUTPUT block replaced by its command's output; (text, problems)."""
    lines, out, problems = page.splitlines(), [], []
    i = 0
    while i < len(lines):
        m = re.match(r"^<!-- BEGIN OUTPUT: (grop(?: [a-z0-9-]+)*) -->$", lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        command = m.group(1)
        try:
            j = lines.index(OUTPUT_END.format(command), i + 1)
        except ValueError:
            problems.append(f"line {i + 1}: BEGIN OUTPUT of '{command}' without its END")
            out.extend(lines[i:])
            break
        ok, text = run_help(grop, command.split()[1:], help_flag=False)
        if command not in OUTPUTS or not ok:
            problems.append(f"line {i + 1}: '{command}' failed or is not quoted here: {text}")
            out.extend(lines[i:j + 1])
        else:
            out.extend([OUTPUT_BEGIN.format(command), "```text", *text.splitlines(), "```",
                        OUTPUT_END.format(command)])
        i = j + 1
    return "\n".join(out) + "\n", problems


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--grop", default=os.path.join(ROOT, "build", "bin", "grop"))
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "cli.md"))
    ap.add_argument("--methods-doc", default=os.path.join(ROOT, "docs", "methods.md"))
    ap.add_argument("--check", action="store_true",
                    help="compare instead of writing; exit 1 when the page is not what the "
                         "program's --help gives")
    args = ap.parse_args()
    if not os.access(args.grop, os.X_OK):
        sys.exit(f"cli_reference: no program at {args.grop} (build it, or pass --grop)")
    with open(args.doc, encoding="utf-8") as f:
        page = f.read()
    helps = collect(args.grop)
    if not helps[0][1]:
        sys.exit(f"cli_reference: 'grop --help' failed: {helps[0][2]}")
    new, problems, unchecked = regenerate(page, helps)
    with open(args.methods_doc, encoding="utf-8") as f:
        methods_page = f.read()
    methods_new, methods_problems = fill_outputs(methods_page, args.grop)
    problems += [f"{args.methods_doc}: {p}" for p in methods_problems]
    if OUTPUT_BEGIN.format("grop methods") not in methods_page:
        problems.append(f"{args.methods_doc}: no <!-- BEGIN OUTPUT: grop methods --> block")
    for u in unchecked:
        print(f"cli_reference: note: {u}", file=sys.stderr)
    for p in problems:
        print(f"cli_reference: {args.doc}: {p}", file=sys.stderr)
    if args.check:
        with tempfile.NamedTemporaryFile("w", suffix=".md", delete=False, encoding="utf-8") as t:
            t.write(new)
        try:
            with open(t.name, encoding="utf-8") as f:
                regenerated = f.read()
        finally:
            os.unlink(t.name)
        stale = False
        for name, old_text, new_text in ((args.doc, page, regenerated),
                                         (args.methods_doc, methods_page, methods_new)):
            if new_text != old_text:
                sys.stdout.writelines(difflib.unified_diff(
                    old_text.splitlines(True), new_text.splitlines(True), name,
                    name + " (regenerated from the program)"))
                print(f"cli_reference: {name} differs from what the program prints; run "
                      "python3 scripts/cli_reference.py to regenerate it", file=sys.stderr)
                stale = True
        if stale:
            return 1
        if problems:
            return 1
        print(f"cli_reference: {args.doc} matches {len(helps) - len(unchecked)} --help texts, "
              f"{args.methods_doc} the output of grop methods")
        return 0
    if problems:
        return 1
    for name, old_text, new_text in ((args.doc, page, new),
                                     (args.methods_doc, methods_page, methods_new)):
        if new_text != old_text:
            with open(name, "w", encoding="utf-8") as f:
                f.write(new_text)
            print(f"cli_reference: wrote {name}")
        else:
            print(f"cli_reference: {name} is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
