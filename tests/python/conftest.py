"""Fixtures of the Python module's tests (tests/CMakeLists.txt runs them through run_pytest.py
with PYTHONPATH at the build's python/ folder and GROP_BINARY at its `grop`)."""
import json
import os
import subprocess
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))
import gropdata  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="session")
def grop_binary():
    path = os.environ.get("GROP_BINARY", os.path.join(REPO, "build", "bin", "grop"))
    if not os.access(path, os.X_OK):
        pytest.fail("no grop program at %s (set GROP_BINARY)" % path)
    return path


class Cli:
    """Runs `grop`; returns (exit code, stdout, the error line without "grop: error: ")."""

    def __init__(self, binary):
        self.binary = binary

    def __call__(self, *args, check=False):
        p = subprocess.run([self.binary] + [os.fspath(a) for a in args], capture_output=True,
                           text=True)
        if check and p.returncode != 0:
            raise AssertionError("grop %s failed: %s" % (" ".join(map(str, args)), p.stderr))
        errors = [line[len("grop: error: "):] for line in p.stderr.splitlines()
                  if line.startswith("grop: error: ")]
        return p.returncode, p.stdout, errors[0] if errors else None

    def json(self, *args):
        code, out, err = self(*args)
        assert code == 0, err
        return json.loads(out)


@pytest.fixture(scope="session")
def cli(grop_binary):
    return Cli(grop_binary)


@pytest.fixture(scope="session")
def pairs_path(tmp_path_factory, grop_binary):
    """A 12-pair list of every kind of view (gropdata.make_list), per-object averaging."""
    return gropdata.make_list(str(tmp_path_factory.mktemp("list")), grop_binary, n=12)


@pytest.fixture(scope="session")
def pooled_path(tmp_path_factory, grop_binary):
    """The same kinds of pairs, 10 of them, pooled averaging."""
    return gropdata.make_list(str(tmp_path_factory.mktemp("pooled")), grop_binary, n=10, seed=4,
                              name="py-pooled", averaging="pooled")
