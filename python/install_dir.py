"""Prints the folder under an install prefix where that prefix's Python looks for packages.

Usage: install_dir.py PREFIX (run by `cmake --install`, python/CMakeLists.txt). Run with the
prefix's own python3 when it has one (a venv, a conda prefix): its platlib. Otherwise Debian's
layout: /usr -> /usr/lib/python3/dist-packages, /usr/local -> /usr/local/lib/python3.X/dist-packages
(both on Debian's sys.path), any other prefix -> PREFIX/lib/python3.X/site-packages (add it to
PYTHONPATH).
"""
import os
import sys
import sysconfig

prefix = os.path.realpath(sys.argv[1])
if prefix in (os.path.realpath(sys.prefix), os.path.realpath(sys.exec_prefix)) and \
        sys.prefix != sys.base_prefix:
    print(sysconfig.get_path("platlib"))  # a virtual environment's own site-packages
elif prefix == "/usr":
    print("/usr/lib/python3/dist-packages")
elif prefix == "/usr/local":
    print("/usr/local/lib/python%d.%d/dist-packages" % sys.version_info[:2])
else:
    print(sysconfig.get_path("platlib", "posix_prefix", vars={"base": prefix, "platbase": prefix}))
