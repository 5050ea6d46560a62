#!/usr/bin/env bash
# Idempotent set-up on a fresh Debian/Ubuntu machine; quiet when all is there.
#   tools/setup.sh        what rendering needs: a Vulkan driver (lavapipe) when none is
#                         installed, and the package with its runtime dependencies in ./.venv
#   tools/setup.sh test   that, plus the test and tool stack: Mitsuba, FLIP, OpenEXR, pytest,
#                         matplotlib, glfw (pip), libLLVM, Xvfb, xdotool, Chromium (Debian)
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-runtime}"
case "$mode" in
  runtime|test) ;;
  *) echo "usage: tools/setup.sh [test]" >&2; exit 2 ;;
esac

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
# Test and tool dependencies from Debian: libLLVM >= 17 for Mitsuba's llvm variant (Debian 12's
# default 15 aborts it), Xvfb/xdotool/xwd for the window test, Chromium for the WebGPU port test.
if [ "$mode" = test ] && command -v dpkg >/dev/null; then
  missing=()
  for pkg in libllvm19 xvfb xdotool x11-apps chromium; do
    dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}" >&2
    apt_install "${missing[@]}" || echo "setup: could not install ${missing[*]}; those tests skip" >&2
  fi
fi
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
# One stamp per mode: the runtime install never pulls the test stack; `test` adds it once.
if [ "$mode" = test ]; then spec='.[test,tools]'; else spec='.'; fi
stamp=".venv/.vsgl-installed-$mode"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/pip install -q --disable-pip-version-check -e "$spec"
  touch "$stamp"
fi
