#!/usr/bin/env bash
# Installs the Debian 12 packages that the independent-reader tests (tests/js: the official
# MCAP / OMG IDL readers from npm, headless Chromium) need. Test-only: building and running
# armada never need them (see deploy/install-deps.sh for those).
#
#   chromium          always (Debian's build; puppeteer-core drives it, nothing is downloaded)
#   iproute2, nftables  always: the multihost tests (network namespaces, veth, packet loss)
#   openssl           always: the security test makes its CA and certificates
#   clang-14, libfuzzer-14-dev, libclang-rt-14-dev
#                     always: the fuzz targets (ctest label fuzz) are built with clang's
#                     libFuzzer and sanitizers (the main build uses g++)
#   libfastrtps-dev, fastddsgen
#                     always: Fast DDS 2.9 programs against armada's services with
#                     dds.representation: xcdr1 (ctest label external, tests/external/fastdds;
#                     without them those tests skip, or fail under ARMADA_TESTS_MUST_RUN=1)
#   slurm-wlm, munge  always: the cluster tests (ctest label cluster) start munged, slurmctld and
#                     slurmd on this machine (tests/support/slurm_cluster.py; docs/cluster.md)
#   nodejs, npm       only when the `node` / `npm` commands are missing, so that a node
#                     installed otherwise (e.g. nodesource) is left alone
#
# The npm packages themselves are installed by the test setup (ctest's js.npm_ci runs
# `npm ci` from tests/js/package-lock.json into the build tree). Idempotent: apt-get runs,
# after an update, only when something is missing.
set -euo pipefail

pkgs=(chromium iproute2 nftables openssl clang-14 libfuzzer-14-dev libclang-rt-14-dev libfastrtps-dev fastddsgen slurm-wlm munge)
command -v node >/dev/null 2>&1 || pkgs+=(nodejs)
command -v npm >/dev/null 2>&1 || pkgs+=(npm)

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=()
  [ "$(id -u)" -eq 0 ] || SUDO=(sudo)
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

node_version=$(node --version 2>/dev/null || true)
npm_version=$(npm --version 2>/dev/null || true)
chromium_version=$(/usr/bin/chromium --version 2>/dev/null | head -n1 || true)
if ! command -v clang++-14 >/dev/null 2>&1; then
  echo "install-test-deps: clang++-14 missing after install" >&2
  exit 1
fi
if [ -z "$node_version" ] || [ -z "$npm_version" ] || [ -z "$chromium_version" ]; then
  echo "install-test-deps: missing after install: node='${node_version}' npm='${npm_version}' chromium='${chromium_version}'" >&2
  exit 1
fi
major=${node_version#v}
major=${major%%.*}
if [ "$major" -lt 18 ]; then
  echo "install-test-deps: node ${node_version} is too old (the reader tests need node >= 18)" >&2
  exit 1
fi
echo "install-test-deps: present: ${chromium_version} (/usr/bin/chromium), node ${node_version} ($(command -v node)), npm ${npm_version}${missing:+; installed: ${missing[*]}}"
