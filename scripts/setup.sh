#!/usr/bin/env bash
# Installs, with apt, whatever aimppi needs that this Debian 12 machine lacks.
# Idempotent: does nothing when every package is present.
#   --with-sumo   also Eclipse SUMO (Debian's sumo: the simulator, netconvert
#                 and libsumo), for the SUMO bridge (aimppi sumo, docs/sumo.md);
#                 left out by default, it is some 100 MB
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libtbb-dev libeigen3-dev libxsimd-dev xtl-dev librandom123-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev libboost-dev
  python3 python3-numpy python3-matplotlib python3-torch libopenblas0-pthread
  python3-dev pybind11-dev python3-pytest python3-distributed
)

for arg in "$@"; do
  case "$arg" in
    --with-sumo) packages+=(sumo) ;;
    *) echo "setup: unknown option $arg (known: --with-sumo)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install packages" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
