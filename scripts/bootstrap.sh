#!/usr/bin/env bash
# Idempotent set-up: installs the Debian packages erodem needs, only if missing.
set -euo pipefail
pkgs=(g++ cmake make libeigen3-dev libcgal-dev libboost-dev libgmp-dev libmpfr-dev libhdf5-dev hdf5-tools libgsl-dev
      libnlopt-cxx-dev libssl-dev catch2 libcli11-dev nlohmann-json3-dev
      python3 python3-h5py python3-numpy python3-matplotlib)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "bootstrap: installing ${missing[*]}"
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
