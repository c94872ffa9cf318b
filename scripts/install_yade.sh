#!/usr/bin/env bash
# Install YADE (the Debian package 'yade', 2023.02a on Debian 13) for `jaxdem bench --peer` and
# `--peer-full`, the side-by-side runs of ../shared/peers/yade_ucs_jcfpm.py. Needs root (or sudo).
set -euo pipefail
if command -v yade >/dev/null 2>&1; then
  echo "yade is already installed: $(command -v yade)"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo -n"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get install -y yade || { $SUDO apt-get update && $SUDO apt-get install -y yade; }
command -v yade
