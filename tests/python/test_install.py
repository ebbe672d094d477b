"""`cmake --install` puts the package where the prefix's Python finds it: installed into a
virtual environment (with Debian's NumPy from the system site packages), `import grop` works
from any folder without PYTHONPATH, and runs (GROP_BUILD_DIR from CTest)."""
import os
import subprocess
import sys

import pytest


def test_install_into_a_venv(tmp_path, pairs_path):
    build = os.environ.get("GROP_BUILD_DIR")
    if not build:
        pytest.skip("GROP_BUILD_DIR not set (CTest sets it)")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip",
                    str(venv)], check=True)
    p = subprocess.run(["cmake", "--install", build, "--prefix", str(venv)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "GROP_TORCH_MODULE")}
    code = ("import grop, sys; p = grop.load_pairs(sys.argv[1]); s = p.sample(0); "
            "print(grop.__file__); print(s.reference.crop.shape); "
            "import grop._location as l; print(l.TORCH_MODULE)")
    p = subprocess.run([str(venv / "bin" / "python3"), "-c", code, pairs_path],
                       capture_output=True, text=True, cwd=str(tmp_path), env=env)
    assert p.returncode == 0, p.stderr
    where, shape, torch_module = p.stdout.splitlines()
    assert where.startswith(str(venv)) and shape == "(256, 256, 3)"
    assert torch_module == "" or torch_module.startswith(str(venv))
