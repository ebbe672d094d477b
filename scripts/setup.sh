#!/usr/bin/env bash
# Installs every build and run dependency of GROP from Debian 12's archive.
# Nothing is vendored or downloaded from anywhere else. Idempotent: re-running is cheap.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git clang-format python3
  libeigen3-dev
  libopencv-dev libopencv-contrib-dev
  libassimp-dev
  libosmesa6-dev
  nlohmann-json3-dev
  libcli11-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libssl-dev
  libtorch-dev
  # The pretrained networks' weights (nets/weights/*.onnx) are read through ONNX's protobuf
  # classes (nets/onnx_weights.h); no ONNX runtime is packaged or needed.
  libonnx-dev libprotobuf-dev
  # LibTorch links the reference BLAS unless an optimised one is present: OpenBLAS made the
  # attention layers 8x faster on these machines.
  libopenblas0-pthread libopenblas-dev
  # Plots for the reports (gnuplot-nox has the svg and pngcairo terminals).
  gnuplot-nox
  # The report test opens index.html in a real headless browser (skipped when absent).
  chromium
  # tests/scripts/slurm_cluster_test.sh runs scripts/slurm_shards.sh on a private one-node Slurm
  # cluster (slurmctld, slurmd, MUNGE); skipped when absent. The test starts the daemons itself.
  slurm-wlm munge
  # scripts/fuzz.sh: clang 14 and its compiler-rt (libFuzzer's -fsanitize=fuzzer, ASan, UBSan).
  clang-14 libclang-rt-14-dev
  # The Python module `import grop` (python/, docs/python.md): pybind11 and Python's headers to
  # build it, NumPy for its arrays, pytest for its tests, venv for the test that installs it into
  # a virtual environment; PyTorch only for grop.PairDataset and its test (the module itself
  # does not need it).
  pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest python3-torch python3-venv
)

# shellcheck source=lib/apt_install.sh
source "$(dirname "$0")/lib/apt_install.sh"
apt_install_missing "${packages[@]}"
