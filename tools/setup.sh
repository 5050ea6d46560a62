#!/usr/bin/env bash
# Idempotent set-up on a fresh Debian/Ubuntu machine: a Vulkan driver (lavapipe) when none is
# installed, and the package with its test/tools extras in ./.venv. Quiet when all is there.
set -euo pipefail
cd "$(dirname "$0")/.."

have_icd() { compgen -G '/usr/share/vulkan/icd.d/*.json' >/dev/null || compgen -G '/etc/vulkan/icd.d/*.json' >/dev/null; }
apt_install() {
  local sudo=""; [ "$(id -u)" = 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "$@" >/dev/null
}
if ! have_icd; then
  echo "setup: no Vulkan driver found; installing lavapipe (mesa-vulkan-drivers)" >&2
  apt_install mesa-vulkan-drivers
fi
# Mitsuba's llvm variant (cross-checks) needs libLLVM >= 17; Debian 12's default 15 aborts it.
if command -v dpkg >/dev/null && ! dpkg -s libllvm19 >/dev/null 2>&1; then
  apt_install libllvm19 || echo "setup: libllvm19 not installed; Mitsuba falls back to scalar_rgb" >&2
fi
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
stamp=.venv/.vsgl-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/pip install -q --disable-pip-version-check -e '.[test,tools]'
  touch "$stamp"
fi
