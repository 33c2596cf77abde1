#!/usr/bin/env bash
# Installs every Debian 12 package that building, running and testing armada need.
# Idempotent: packages already present are left as they are.
set -euo pipefail
pkgs=(
  build-essential cmake pkg-config git
  libeigen3-dev libboost-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libmujoco-dev
  cyclonedds-dev cyclonedds-tools
  libzstd-dev liblz4-dev
  iproute2 nftables openssl procps python3
)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "install-deps: all ${#pkgs[@]} packages present"
