"""The WGSL passes run unchanged in a browser's WebGPU (headless Chromium: Dawn/Tint on
SwiftShader) and give wgpu-py's results (lavapipe) within stated float tolerances.

tools/export_pass_io.py records one Python frame (Cornell box, 64×64, RSM 64²) — every GPU object
and every command of every graph pass — and exports each pass's inputs and outputs; web/harness.js
fetches the WGSL files as they are, resolves the includes, recreates the recorded pipelines with
the WebGPU default limits and no optional features, runs each pass on Python's inputs (and then
the whole frame from the scene buffers alone) and POSTs the outputs back. New passes join by
appearing in the graph.

Tolerances (per output texture, per channel; measured margins are printed with -s):

- Compute passes: |Δ| ≤ 1e-5·|v| + 1e-3·max|v| (+ 1 ulp for float16 / 1 LSB for unorm8 targets).
  1e-5 relative covers f32 arithmetic differences; the absolute term is WGSL's accuracy for
  transcendentals: acos (spot falloff) is inherited from atan2, 4096 ULP in f32, i.e. up to
  2.4e-4 rad near the 50° cutoff, which moves the linear falloff by 2.4e-4 / (γ − β = 15°) ≈ 1e-3
  of the unattenuated radiance. Measured: with the spot's θ from acos, Δθ ≈ 5e-5 rad in the
  falloff ring (Δ ≤ 2.3e-4 W m⁻² sr⁻¹, 0.11 of the tolerance; lavapipe's acos was the biased
  one); with θ from atan2 (spot.wgsl since ec7e54b) Δ ≤ 1.2e-5. composite (add, mul, pow),
  rsm_mips, vsgl_build, vsgl_fis and vsgl_shade match to ≤ 5e-7.
  At most 2 % of the texels may be beyond that: the RSM gather's sample positions are
  floor(centre + r·(sin, cos)) and WGSL's sin/cos are only accurate to 2⁻¹¹ absolute, so a few
  pixels pick a neighbouring RSM texel (another VPL); measured 4 of 4096 in rsm_refine and 15 of
  1024 in the rotated low-resolution gather (whose samples reach the whole map).
  Integer outputs (counters, work lists) must be equal, or equal as a multiset: lists appended
  with atomicAdd come out in whatever order the invocations ran.
- Raster passes: the two rasterisers snap vertices to different sub-pixel grids (Vulkan allows
  as few as 4 sub-pixel bits, 1/16 px), so interpolated values at a pixel centre move by a
  fraction of a pixel's step, and pixels on triangle edges may see another triangle. Compared on
  "interior" pixels (no discontinuity in any Python target in their 3×3 neighbourhood):
  |Δ| ≤ 0.1 × the local pixel-to-pixel step + 1e-6·|v| (+ 1 ulp for float16: lavapipe converts
  to float16 rounding toward zero, SwiftShader to nearest). Measured: 0.02 px typical. Edge pixels
  may differ (coverage, which triangle), but at most 15 % of all pixels, and interior pixels must
  be at least a quarter of the covered ones (measured: 51 % G-buffer, 64 % RSM at 64²) so the
  rule cannot pass vacuously.
- A broken shader (a wrong constant in wgsl/common/brdf.wgsl and a WGSL syntax error in
  composite.wgsl, both injected at serve time) must fail these comparisons.

Skipped when Chromium is not installed (`apt-get install chromium`); with VSGL_REQUIRE_BROWSER=1
(set it in CI) a missing Chromium fails instead.
"""

from __future__ import annotations

import os
import re
import sys
import warnings
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))

import export_pass_io as xp  # noqa: E402

if xp.find_chromium() is None:
    if os.environ.get("VSGL_REQUIRE_BROWSER") == "1":
        raise RuntimeError("VSGL_REQUIRE_BROWSER=1 but Chromium is not installed (apt-get install chromium)")
    pytest.skip("Chromium not installed (apt-get install chromium; the binary /usr/lib/chromium/chromium "
                "or $VSGL_CHROMIUM): the WebGPU port check needs a browser", allow_module_level=True)

IMAGES = ROOT / "out" / "webgpu_port"  # PNGs of what is compared: Python | browser | mismatch

DTYPES = {"rgba32float": np.float32, "rgba16float": np.float16, "rgba8unorm": np.uint8,
          "r32float": np.float32, "r32uint": np.uint32, "r32sint": np.int32,
          "rg32float": np.float32, "r16float": np.float16, "rg16float": np.float16,
          "rgba32uint": np.uint32, "rgba32sint": np.int32, "depth32float": np.float32}

OUTLIERS = 0.02  # compute passes: fraction of texels allowed beyond tolerance (see the docstring)
# u32 buffers whose words are f32 bit patterns (ISM depths, atomicMin'd: positive floats order
# like their bits), compared in ulps: Chromium's depths differ from lavapipe's by one ulp
# (fused multiply-adds); a counter or a list must match exactly instead.
FLOAT_BITS = {"ism.depth": 4}
# Left out of the whole-frame comparison (each pass's own comparison checks it exactly): the
# cut's per-block member counts, turned into prefix sums by cut_scan (vsgl_build.wgsl). In the
# whole frame upstream raster differences move a few clusters of the cut across its threshold
# (measured: 504 against 498 lights), which shifts every later sum of the 86 blocks; vsgl.cut
# and vsgl.lights, which they summarise, are compared.
FRAME_SKIP = {"vsgl.cut_blocks"}


def is_integer(fmt: str) -> bool:
    return "uint" in fmt or "sint" in fmt


BROKEN_CONSTANT = ("/wgsl/common/brdf.wgsl", r"const PI: f32 = [0-9.]+;", "const PI: f32 = 3.0;")
BROKEN_SYNTAX = ("/wgsl/frame/composite.wgsl", r"$", "\nthis is not WGSL;\n")


# --- comparison --------------------------------------------------------------------------------


def texels(manifest: dict, tid: str, raw: bytes) -> list[np.ndarray]:
    """A texture file as one (layers·H, W, C) array per mip level."""
    t = manifest["textures"][tid]
    dt = DTYPES[t["format"]]
    levels, offset = [], 0
    for _, w, h, layers in t["subresources"]:
        n = w * h * layers * t["texel_bytes"]
        levels.append(np.frombuffer(raw[offset : offset + n], dt).reshape(layers * h, w, -1))
        offset += n
    assert offset == len(raw), f"{t['label']}: {len(raw)} bytes, expected {offset}"
    return levels


def buffer_format(wgsl_type: str | None) -> str:
    """How to read a storage buffer: by its WGSL type; arrays of u32 / i32 (atomic or not) as
    integers, everything else (f32 arrays, structs of mostly f32) as f32."""
    ty = (wgsl_type or "").replace(" ", "")
    if re.fullmatch(r"(array<)?(atomic<)?u32>*", ty):
        return "r32uint"
    if re.fullmatch(r"(array<)?(atomic<)?i32>*", ty):
        return "r32sint"
    return "r32float"


def buffer_values(wgsl_type: str | None, raw: bytes) -> np.ndarray:
    dt = DTYPES[buffer_format(wgsl_type)]
    return np.frombuffer(raw[: len(raw) // 4 * 4], dt).reshape(-1, 1, 1)


def format_slack(fmt: str, py: np.ndarray) -> np.ndarray:
    """One unit in the last place of the storage format at the Python value."""
    if "16float" in fmt:
        a = np.abs(py).astype(np.float16)
        return (np.nextafter(a, np.float16(np.inf)) - a).astype(np.float64)
    if fmt.endswith("8unorm"):
        return np.ones(py.shape)
    return np.zeros(py.shape)


def _neighbourhood_max(a: np.ndarray) -> np.ndarray:
    p = np.pad(a, 1, mode="edge")
    h, w = a.shape
    return np.max([p[y : y + h, x : x + w] for y in range(3) for x in range(3)], axis=0)


def local_step(py: np.ndarray) -> np.ndarray:
    """Per pixel and channel, the largest difference to a 4-neighbour (the screen gradient)."""
    p = np.pad(py, ((1, 1), (1, 1), (0, 0)), mode="edge")
    h, w = py.shape[:2]
    return np.max([np.abs(p[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] - py)
                   for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0))], axis=0)


def edge_mask(images: list[tuple[str, np.ndarray]]) -> np.ndarray:
    """Pixels next to a discontinuity of any Python target: a step to a neighbour larger than
    4× the target's median step (flat targets: any step beyond one ulp), or coverage changing."""
    edge = None
    for fmt, py in images:
        step = local_step(py).max(-1)
        slack = format_slack(fmt, py).max(-1)
        median = np.median(step)
        e = step > 4 * median + 2 * slack
        edge = e if edge is None else edge | e
    return _neighbourhood_max(edge.astype(np.uint8)).astype(bool)


def compare_pass(manifest: dict, p: dict, blobs: dict, prefix: str, io_dir: Path,
                 png_prefix: str = "pass") -> list[str]:
    """Problems (empty: the pass matches) of one pass's outputs."""
    problems = []
    outs = [(tid, f) for tid, f in p["outputs"].items() if f and tid in manifest["textures"]]
    pys, brs, fmt, names = {}, {}, {}, {}
    for tid, f in outs:
        key = f"{prefix}/{tid}"
        if key not in blobs:
            problems.append(f"{p['name']}: no output {manifest['textures'][tid]['label']} from the page")
            continue
        t = manifest["textures"][tid]
        py_levels = texels(manifest, tid, (io_dir / f).read_bytes())
        br_levels = texels(manifest, tid, blobs[key])
        for lv, (a, b) in enumerate(zip(py_levels, br_levels)):
            k = (tid, lv)
            pys[k], brs[k], fmt[k] = a.astype(np.float64), b.astype(np.float64), t["format"]
            names[k] = t["label"] + (f" mip {lv}" if lv else "")
    for bid, f in p["outputs"].items():  # storage buffers a pass writes
        if not f or bid in manifest["textures"]:
            continue
        key = f"{prefix}/{bid}"
        if key not in blobs:
            problems.append(f"{p['name']}: no output buffer {bid} from the page")
            continue
        ty = p["buffer_types"].get(bid)
        k = (bid, 0)
        pys[k] = buffer_values(ty, (io_dir / f).read_bytes()).astype(np.float64)
        brs[k] = buffer_values(ty, blobs[key]).astype(np.float64)
        fmt[k] = buffer_format(ty)
        names[k] = manifest["buffers"][bid]["label"] or bid
    if problems or not pys:
        return problems
    raster = p["kind"] == "render"
    if raster:
        ras = [k for k in pys if k[1] == 0 and k[0] in manifest["textures"]]  # the attachments
        edges = edge_mask([(fmt[t], pys[t]) for t in ras])
        covered = np.any([np.any(pys[t] != 0, -1) | np.any(brs[t] != 0, -1) for t in ras], axis=0)
        interior = ~edges & covered
    for tid in pys:
        py, br, label = pys[tid], brs[tid], names[tid]
        d = np.abs(py - br)
        slack = format_slack(fmt[tid], py)
        if raster and tid in ras:
            tol = 0.1 * local_step(py) + 1e-6 * np.abs(py) + slack
            bad = (d > tol).any(-1)
            bad_interior = bad & interior
            n_cov = max(int(covered.sum()), 1)
            msg = (f"{label}: {int(bad_interior.sum())} interior pixels off, {int((bad & ~interior).sum())} "
                   f"edge pixels off, interior {int(interior.sum())}/{n_cov} covered")
            if bad_interior.any():
                y, x = np.argwhere(bad_interior)[0]
                problems.append(f"{p['name']}: {msg}; e.g. ({x},{y}) python {py[y, x]} browser {br[y, x]}")
            elif bad.sum() > 0.15 * bad.size or interior.sum() < 0.25 * n_cov:
                problems.append(f"{p['name']}: {msg}: too many edge pixels")
            margin = np.max(np.where(interior[..., None], d / np.maximum(tol, 1e-300), 0))
        else:
            scale = np.abs(py).reshape(-1, py.shape[-1]).max(0)
            tol = 1e-5 * np.abs(py) + (0 if fmt[tid].endswith("8unorm") else 1e-3 * scale) + slack
            bad = (d > tol).any(-1)
            margin = np.max(d / np.maximum(tol, 1e-300)) if d.max() > 0 else 0.0
            ulps = FLOAT_BITS.get(label.split(" ")[0])
            if ulps is not None:
                d = np.abs(py.astype(np.int64) - br.astype(np.int64))
                bad = (d > ulps).any(-1)
                margin = float(d.max()) / ulps
                msg = f"{label}: f32 bits, {int(bad.sum())} words beyond {ulps} ulp, max {int(d.max())}"
            elif is_integer(fmt[tid]):
                # integers (counters, lists): exact, or the same multiset (atomicAdd appends in
                # whatever order the invocations run)
                same_set = np.array_equal(np.sort(py, axis=None), np.sort(br, axis=None))
                bad = (d > 0).any(-1) & (not same_set)
                margin = 0.0 if not bad.any() else np.inf
                msg = f"{label}: {'exact' if not d.any() else 'same multiset' if same_set else 'differs'}"
            else:
                msg = f"{label}: {int(bad.sum())} texels off, max |Δ| {d.max():.3g}"
            if bad.mean() > (OUTLIERS if ulps is not None or not is_integer(fmt[tid]) else 0):
                y, x = np.argwhere(bad)[0]
                problems.append(f"{p['name']}: {msg}; e.g. ({x},{y}) python {py[y, x]} browser {br[y, x]}")
        print(f"  {prefix} {p['name']:<10} {label:<20} {msg}; max |Δ|/tol on compared pixels {margin:.3f}")
        write_pngs(f"{png_prefix}_{p['name']}_{label}", py, br, bad)
    return problems


def write_pngs(name: str, py: np.ndarray, br: np.ndarray, bad: np.ndarray) -> None:
    """Python | browser | mismatching pixels (red), 4× enlarged, for people to look at."""
    import imageio.v3 as iio

    IMAGES.mkdir(parents=True, exist_ok=True)
    a, b = py[..., :3], br[..., :3]
    if a.shape[-1] == 1:
        a, b = np.repeat(a, 3, -1), np.repeat(b, 3, -1)
    # sentinels (an empty ISM texel, a cut's marks read as floats) are not finite: scaled
    # over the finite values, shown at the ends of the range
    both = np.concatenate([a.ravel(), b.ravel()]).astype(np.float64)
    both = both[np.isfinite(both)]
    lo, hi = (both.min(), both.max()) if both.size else (0.0, 1.0)
    norm = lambda x: (np.clip(np.nan_to_num((x - lo) / (hi - lo + 1e-30), nan=0.0, posinf=1.0,  # noqa: E731
                                            neginf=0.0), 0, 1) * 255).astype(np.uint8)
    mk = np.zeros(a.shape, np.uint8)
    mk[bad] = (255, 0, 0)
    row = np.concatenate([norm(a), norm(b), mk], 1)
    iio.imwrite(IMAGES / f"{name}.png", np.kron(row, np.ones((4, 4, 1), np.uint8)))


# --- fixtures -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Every method's frame (renderer.METHODS) and every variant's (export_pass_io.VARIANTS: passes
    only non-default settings build), each exported to its own directory."""
    out = tmp_path_factory.mktemp("webgpu_io")
    return out, xp.export_all(out)


@pytest.fixture(scope="module")
def page(exported):
    out, manifests = exported
    return {meth: xp.run_page(out, manifest=f"/io/{meth}/manifest.json")[:2] for meth in manifests}


def _broken(path_pattern_new) -> dict[str, str]:
    path, pattern, new = path_pattern_new
    text = (ROOT / path.lstrip("/")).read_text()
    broken, n = re.subn(pattern, lambda _: new, text, count=1)
    assert n == 1 and broken != text, f"could not inject the error into {path}: update the test"
    return {path: broken}


@pytest.fixture(scope="module")
def broken_page(exported):
    out, _ = exported
    overrides = {**_broken(BROKEN_CONSTANT), **_broken(BROKEN_SYNTAX)}
    report, blobs, _ = xp.run_page(out, overrides, mode="passes", manifest="/io/direct/manifest.json")
    return report, blobs


# --- tests ---------------------------------------------------------------------------------------


def test_export_is_complete(exported):
    _, manifests = exported
    for meth, m in manifests.items():
        assert [p["name"] for p in m["passes"]], f"{meth}: no passes recorded"
        assert m["problems"] == [], f"{meth}: " + "\n".join(m["problems"])
        for p in m["passes"]:
            assert p["commands"], f"{meth}/{p['name']}: no commands recorded"
            for pi in p["pipelines"]:
                assert pi["wgsl"], f"{meth}/{p['name']}: a shader that is not a wgsl/ file"


def test_browser_device_is_core_webgpu(page, exported):
    _, manifests = exported
    for meth, (report, _) in page.items():
        assert report["errors"] == [], f"{meth}: " + "\n".join(report["errors"])
        assert report["device_features"] in ([], ["core-features-and-limits"]), report["device_features"]
        browser = {k.lower(): v for k, v in report["limits"].items()}  # maxTextureDimension1D, ...
        for name, value in manifests[meth]["webgpu_default_limits"].items():
            got = browser.get(name.replace("-", ""))
            assert got == value, f"browser limit {name} = {got}, Python's WebGPU default {value}"


def test_wgsl_resolves_and_compiles_identically(page):
    report, _ = page["direct"]
    for rel, s in report["shaders"].items():
        assert s["match"], f"{rel}: the page's include resolution differs from vsgl_wgpu/core/shaders.py"
    for rel, errs in report["compile"].items():
        assert errs == [], f"{rel} does not compile in the browser:\n" + "\n".join(errs)


def test_each_pass_matches_python(page, exported):
    out, manifests = exported
    problems = []
    for meth, m in manifests.items():
        report, blobs = page[meth]
        ran = {r["name"]: r for r in report["passes"]}
        assert list(ran) == [p["name"] for p in m["passes"]]
        for p in m["passes"]:
            r = ran[p["name"]]
            print(f"  {meth}: browser {p['name']:<16} {r['ms']:.1f} ms (first run, compilation included)")
            problems += [f"{meth}/{p['name']}: {e}" for e in r["errors"]]
            if not p["isolated"]:
                warnings.warn(f"{meth}/{p['name']} compared only in the whole frame: its input(s) "
                              f"{', '.join(p['unexported_inputs'])} need TextureSpec(readback=True)")
                continue
            problems += [f"{meth}/{e}" for e in
                         compare_pass(m, p, blobs, f"pass/{p['name']}", out / meth, png_prefix=meth)]
    assert not problems, "\n".join(problems)


def test_whole_frame_in_the_browser(page, exported):
    """Stretch: every pass chained in the page from the host-written buffers alone. Raster edge
    pixels differ and the differences travel downstream: positions a few hundredths of a pixel
    apart move every downstream value by that fraction of its screen gradient (measured: 0.2 % on
    the top of the tall block, next to the light), and edge pixels see other surfaces. So every
    output gets the compute tolerance plus 0.1 × its local pixel step, and at most 5 % of its
    pixels may be beyond that; 15 % after a blur of binary visibility tests (ISM lookups flip at
    shadow edges where a position moved, measured 1.73 % of ism.raw, and the blur spreads
    each flip to its neighbours: 5.7 % of ism_blur.out with the 4×4 window, 7.3 % since it
    fills classes from a 6×6 window near creases; with the receiver-plane lookup 2.44 % of
    ism.raw and 12.5 % of ism_blur.out, the extra flips not yet traced to a cause, while each
    pass on identical inputs agrees: test_each_pass_matches_python). VSGL's shadow ratio is
    its blurred visibility and gets the same bound (measured 5.0 %, vsgl_blur.out 5.5 %), as does
    the temporal average of the indirect image, which holds its input's differences (ISM 9.25 %
    as ism_blur.out, VSGL with visibility 6.88 % as its shadow ratio), and ISM's near field,
    which adds its light to ism_blur.out's. Since ISM's VPLs give up their near field's share,
    a weight that moves with the VPLs' and receivers' positions near contacts, ism.raw differs
    on 3.74 % and ism_blur.out on 13.8 % (ism_near.out 9.2 %, the total 0.7 %), hence 15 %."""
    out, manifests = exported
    problems = []
    for meth, m in manifests.items():
        report, blobs = page[meth]
        frame = report["frame"]
        assert frame["errors"] == [], f"{meth}: " + "\n".join(frame["errors"])
        print(f"  {meth}: browser frame, ms per pass (second frame):",
              {k: round(v, 1) for k, v in frame["frames"][-1].items()})
        last = {}
        for p in m["passes"]:  # every resource a pass wrote, compared in its final state
            for rid, f in p["outputs"].items():
                if f:
                    last[rid] = (p, f)
        # the final state after the manifest's `frames` whole frames, as the page ran them (a
        # temporal history holds that many frames; stateless passes wrote the same each frame)
        kinds = {**m["textures"], **m["buffers"]}
        last = {rid: (p, kinds[rid].get("final", f)) for rid, (p, f) in last.items()}
        for rid, (p, f) in last.items():
            if rid in m["textures"]:
                fmt, label = m["textures"][rid]["format"], m["textures"][rid]["label"]
                pys = texels(m, rid, (out / meth / f).read_bytes())
                brs = texels(m, rid, blobs[f"frame/{rid}"])
            else:
                ty = p["buffer_types"].get(rid)
                fmt = buffer_format(ty)
                label = m["buffers"][rid]["label"] or rid
                pys = [buffer_values(ty, (out / meth / f).read_bytes())]
                brs = [buffer_values(ty, blobs[f"frame/{rid}"])]
            if label in FRAME_SKIP:
                continue
            if label in FLOAT_BITS:  # depths as floats: upstream raster differences move them
                fmt = "r32float"
                pys, brs = [a.view(np.float32) for a in pys], [a.view(np.float32) for a in brs]
            for lv, (py, br) in enumerate(zip(pys, brs)):
                py, br = py.astype(np.float64), br.astype(np.float64)
                name = label + (f" mip {lv}" if lv else "")
                scale = np.abs(py).reshape(-1, py.shape[-1]).max(0)
                tol = 1e-5 * np.abs(py) + 1e-3 * scale + format_slack(fmt, py)
                tol = tol + 0.1 * local_step(py)  # raster positions move by sub-pixel amounts
                bad = (np.abs(py - br) > tol).any(-1)
                if is_integer(fmt):  # lists (atomic appends, any order): the elements not shared
                    a, b = Counter(py.ravel().tolist()), Counter(br.ravel().tolist())
                    bad = np.zeros(py.size, bool)
                    bad[: sum(((a - b) + (b - a)).values())] = True
                print(f"  {meth}: frame {name:<24} {bad.mean() * 100:5.2f} % beyond tolerance")
                write_pngs(f"{meth}_frame_{name}", py, br, bad)
                blurred = (name.endswith("_blur.out") or name == "vsgl_shadow_ratio.out"
                           or name in ("ism_near.out", "temporal.filtered", "temporal.history"))
                if bad.mean() > (0.15 if blurred else 0.05):
                    problems.append(f"{meth}: {name}: {bad.mean() * 100:.1f} % differ")
    assert not problems, "\n".join(problems)


def test_broken_shader_fails_the_comparison(broken_page, exported):
    """The harness cannot pass silently: with PI = 3 in brdf.wgsl the direct pass must fail the
    comparison, and composite.wgsl with a syntax error must be reported; passes that do not use
    the broken code still match (the check is per pass)."""
    report, blobs = broken_page
    out, manifests = exported
    m, out = manifests["direct"], out / "direct"
    ran = {r["name"]: r for r in report["passes"]}
    verdict = {}
    for p in m["passes"]:
        problems = ran[p["name"]]["errors"] + compare_pass(m, p, blobs, f"pass/{p['name']}", out,
                                                           png_prefix="broken")
        verdict[p["name"]] = problems
    assert verdict["direct"], "a wrong constant in brdf.wgsl went unnoticed"
    assert any("compile" in e.lower() or "error" in e.lower() for e in ran["composite"]["errors"]), \
        ran["composite"]["errors"]
    assert verdict["composite"], "a WGSL syntax error went unnoticed"
    assert report["compile"]["frame/composite.wgsl"], "the page did not report composite.wgsl's error"
    assert not report["shaders"]["frame/composite.wgsl"]["match"]
    for name in ("gbuffer", "shadow"):
        assert verdict[name] == [], f"{name} does not use the broken code: {verdict[name]}"


def test_porting_doc_is_current(exported):
    _, manifests = exported
    doc = (ROOT / "docs" / "porting.md").read_text()
    assert doc == xp.porting_doc(manifests), ("docs/porting.md is out of date: run "
                                      ".venv/bin/python tools/export_pass_io.py")
