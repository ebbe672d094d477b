"""Runs one of the Python module's test files with pytest, for CTest (tests/CMakeLists.txt
registers one CTest test per tests/python/test_*.py).

Exit codes: pytest's, except that a file which runs nothing never passes silently:
  - nothing collected because the file skipped itself (pytest.importorskip("torch") at module
    level, on a machine without it), or every test it has skipped: 77, which CTest reports as
    skipped (SKIP_RETURN_CODE), with pytest's reason printed;
  - nothing collected otherwise (no test functions, a renamed file, a wrong path): 1, a failure.

Each run has its own --basetemp (removed after): pytest's default numbered folders are shared by
the runs of a user, and `ctest -j` runs several at once, each pruning the others' old ones.
"""
import os
import shutil
import sys
import tempfile

try:
    import pytest
except ImportError:
    print("run_pytest.py: pytest is not installed for %s (python3-pytest; scripts/setup.sh)"
          % sys.executable)
    sys.exit(1)


class Outcomes:
    def __init__(self):
        self.collected = 0
        self.module_skips = []
        self.ran = 0
        self.skipped = 0

    def pytest_collectreport(self, report):
        if report.skipped:
            self.module_skips.append("%s: %s" % (report.nodeid, report.longrepr[-1]
                                                 if isinstance(report.longrepr, tuple)
                                                 else report.longrepr))

    def pytest_collection_finish(self, session):
        self.collected = len(session.items)

    def pytest_runtest_logreport(self, report):
        if report.when == "call" and not report.skipped:
            self.ran += 1
        elif report.skipped:
            self.skipped += 1


def main(args):
    o = Outcomes()
    base = tempfile.mkdtemp(prefix="grop-pytest-")
    try:
        rc = pytest.main(["-p", "no:cacheprovider", "-q", "-rs",
                          "--basetemp=" + os.path.join(base, "t")] + args, plugins=[o])
    finally:
        shutil.rmtree(base, ignore_errors=True)
    if rc == pytest.ExitCode.NO_TESTS_COLLECTED:
        if o.module_skips:
            print("run_pytest.py: skipped: " + "; ".join(o.module_skips))
            return 77
        print("run_pytest.py: pytest collected no tests from %s: failing, not passing with "
              "nothing run" % " ".join(args))
        return 1
    if rc == pytest.ExitCode.OK and o.ran == 0 and o.skipped > 0:
        print("run_pytest.py: every test was skipped")
        return 77
    return int(rc)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
