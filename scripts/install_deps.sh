#!/usr/bin/env bash
# Installs what Topple needs from Debian 12's packages. Idempotent and non-interactive:
# it does nothing when every package is already there. Run as root (or with sudo available).
set -euo pipefail
# Build and test dependencies (see docs/ARCHITECTURE.md for why each is here).
pkgs=(build-essential cmake g++ make pkg-config
      libtoml11-dev libcli11-dev libfmt-dev nlohmann-json3-dev libxxhash-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      python3 python3-matplotlib python3-numpy)
# Optional extras for the side-by-side benchmarks (bench/): LIGGGHTS, Yade, scipy for count_contacts.py.
if [[ "${1:-}" == "--bench" ]]; then pkgs+=(liggghts yade python3-scipy); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0
echo "install_deps: installing ${missing[*]}"
sudo=(); [[ $(id -u) -ne 0 ]] && sudo=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
