#!/usr/bin/env bash
# Installs everything driftflow needs to build and test, from Debian 12's own packages.
# Idempotent and without prompts: installed packages are left alone, and the package lists are
# refreshed only when a package cannot be found.
set -euo pipefail

packages=(
  gcc g++ cmake ninja-build pkg-config
  libeigen3-dev libtbb-dev libnanoflann-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  doctest-dev libbenchmark-dev time
  # rebuilds of unchanged sources from its cache
  ccache
  # the hardening checks: clang with libFuzzer and its sanitizer runtimes, cppcheck
  clang libclang-rt-14-dev cppcheck
  # the Python package (bindings/python) and its tests: numpy arrays in and out, pytest, and
  # Dask distributed for driftflow.dask; numpy is also the independent check of the Allan
  # estimators (tests/allan_reference.py)
  python3 python3-numpy python3-dev pybind11-dev python3-pytest python3-distributed python3-dask
  # the MQTT plugin (plugins/mqtt) and its tests: libmosquitto, a real broker on loopback, the
  # mosquitto_pub/mosquitto_sub clients, and openssl for the TLS test's certificates
  libmosquitto-dev mosquitto mosquitto-clients openssl
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages are installed"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: run as root or install sudo" >&2; exit 1; }
  sudo="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
echo "install-deps: installing ${missing[*]}"
if ! $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"; then
  echo "install-deps: refreshing the package lists and trying again"
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
