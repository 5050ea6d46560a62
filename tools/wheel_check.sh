#!/usr/bin/env bash
# CI's packaging check (issue 15): build the wheel, install it into a clean venv (dependencies
# from the package index, not this checkout's .venv) and render a shipped scene from a directory
# outside the repository through the `vsgl-wgpu` console script, so that a missing module,
# shader, scene file or undeclared dependency fails here rather than for a user.
set -euo pipefail
cd "$(dirname "$0")/.."
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
.venv/bin/python -m pip wheel -q --disable-pip-version-check --no-deps . -w "$work/wheel" >/dev/null
python3 -m venv "$work/venv"  # not .venv's: nothing of the checkout's environment
"$work/venv/bin/pip" install -q --disable-pip-version-check "$work"/wheel/*.whl 2>/dev/null
mkdir "$work/elsewhere"
cd "$work/elsewhere"
for scene in cornell_box.json gltf_demo.glb; do
  "$work/venv/bin/vsgl-wgpu" render "$scene" --method vsgl --size 32x24 --out "out_${scene%%.*}"
  test -s "out_${scene%%.*}/total.png" && test -s "out_${scene%%.*}/total.npy"
done
"$work/venv/bin/python" -c "import vsgl_wgpu; r = vsgl_wgpu.render('cornell_box.json', 'rsm', size=(16, 12)); assert r.total.shape == (12, 16, 3) and r.total.mean() > 0"
echo "wheel check: installed from the wheel and rendered from $PWD"
