"""examples/python_score.py, the worked example of docs/python.md: a method written in Python,
scored from Python, gets the figures `grop eval` gives its results file."""
import json
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_example_scores_as_grop_eval(cli, pairs_path, tmp_path):
    out = tmp_path / "moments.csv"
    p = subprocess.run([sys.executable, os.path.join(REPO, "examples", "python_score.py"),
                        "--pairs", pairs_path, "--out", str(out), "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    figures = json.loads(p.stdout)
    assert figures == cli.json("eval", "--pairs", pairs_path, "--results", out, "--json")
    assert figures["n"] == 12 and figures["missing"] == 0
    # Its table is grop eval's table.
    p = subprocess.run([sys.executable, os.path.join(REPO, "examples", "python_score.py"),
                        "--pairs", pairs_path, "--out", str(tmp_path / "again.csv"),
                        "--limit", "5"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    _, table, _ = cli("eval", "--pairs", pairs_path, "--results", tmp_path / "again.csv")
    assert p.stdout == table
