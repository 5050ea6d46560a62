"""Export every frame-graph pass's inputs and outputs for the browser harness (web/), and write
docs/porting.md from the same record.

    .venv/bin/python tools/export_pass_io.py --out out/webgpu_io            # export + docs
    .venv/bin/python tools/export_pass_io.py --out out/webgpu_io --serve    # ... then serve the page

How: the Python renderer builds and runs one frame (timestamps off: the portable path) while a
recorder wraps wgpu-py's methods (device.create_*, texture.create_view,
pipeline.get_bind_group_layout, queue.write_buffer, buffer.write_mapped and the encoder / pass
encoder commands). Nothing in vsgl_wgpu is changed: the recorder only watches. It writes

- `manifest.json`: every GPU object the frame uses with its descriptor as wgpu-py got it
  (snake_case keys, objects as {"$ref": id}; shader modules as the WGSL file they came from, with
  the SHA-256 of the include-resolved text), and per graph pass its commands (begin_*_pass,
  set_pipeline, set_bind_group, draw, dispatch_workgroups, ...), the resources it reads and
  writes and which files hold their contents;
- `<id>.initial.bin` (buffers: contents at submit, kept from the host writes) and
  `<id>.final.bin` (buffers and textures after the frame, tightly packed rows, row 0 at the top).

The page replays exactly these objects and commands, so a pass joins the harness by appearing in
the graph. A pass reads textures as Python left them (only textures created with COPY_SRC, i.e.
`TextureSpec(readback=True)`, can be exported) and writes into fresh zeroed ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import hashlib
import http.server
import inspect
import json
import math
import re
import sys
import threading
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import wgpu  # noqa: E402
from wgpu.backends.wgpu_native import _api as native  # noqa: E402

from vsgl_wgpu.core.shaders import resolve_includes  # noqa: E402
from vsgl_wgpu.methods.vsgl.settings import VsglSettings  # noqa: E402

DEFAULT_SCENE = ROOT / "scenes" / "cornell_box.json"
DEFAULT_SIZE = (64, 64)
DEFAULT_RSM = 64
FRAMES = 2  # whole frames rendered, in Python and in the page (manifest "frames")

# bytes per texel of the formats a pass may use (WebGPU "texel block copy footprint")
TEXEL_BYTES = {
    "r8unorm": 1, "r8uint": 1, "r8sint": 1, "rg8unorm": 2, "r16float": 2, "r16uint": 2,
    "r16sint": 2, "rgba8unorm": 4, "rgba8unorm-srgb": 4, "bgra8unorm": 4, "bgra8unorm-srgb": 4,
    "rgba8uint": 4, "rgba8sint": 4, "rg16float": 4, "r32float": 4, "r32uint": 4, "r32sint": 4,
    "rgb10a2unorm": 4, "rg11b10ufloat": 4, "depth32float": 4, "rg32float": 8, "rg32uint": 8,
    "rg32sint": 8, "rgba16float": 8, "rgba16uint": 8, "rgba16sint": 8, "rgba32float": 16,
    "rgba32uint": 16, "rgba32sint": 16,
}

# --- recording -----------------------------------------------------------------------------------

_KINDS = {
    native.GPUBuffer: "buffer", native.GPUTexture: "texture", native.GPUTextureView: "view",
    native.GPUSampler: "sampler", native.GPUShaderModule: "shader",
    native.GPUBindGroupLayout: "bind_group_layout", native.GPUPipelineLayout: "pipeline_layout",
    native.GPUBindGroup: "bind_group", native.GPUComputePipeline: "compute_pipeline",
    native.GPURenderPipeline: "render_pipeline", native.GPUQuerySet: "query_set",
}

_CREATE = {  # device method -> kind of object it returns
    "create_buffer": "buffer", "create_texture": "texture", "create_sampler": "sampler",
    "create_shader_module": "shader", "create_bind_group_layout": "bind_group_layout",
    "create_pipeline_layout": "pipeline_layout", "create_bind_group": "bind_group",
    "create_compute_pipeline": "compute_pipeline", "create_render_pipeline": "render_pipeline",
    "create_query_set": "query_set",
}

_ENCODER_OPS = ("begin_compute_pass", "begin_render_pass", "copy_buffer_to_buffer",
                "copy_buffer_to_texture", "copy_texture_to_buffer", "copy_texture_to_texture",
                "clear_buffer")
_PASS_OPS = {
    native.GPUComputePassEncoder: ("set_pipeline", "set_bind_group", "dispatch_workgroups",
                                   "dispatch_workgroups_indirect", "end"),
    native.GPURenderPassEncoder: ("set_pipeline", "set_bind_group", "set_vertex_buffer",
                                  "set_index_buffer", "draw", "draw_indexed", "draw_indirect",
                                  "draw_indexed_indirect", "set_viewport", "set_scissor_rect",
                                  "set_blend_constant", "set_stencil_reference", "end"),
}
# optional features the harness leaves out (the portable path); recorded as dropped
_OPTIONAL_ARGS = ("timestamp_writes", "occlusion_query_set")


def _wgsl_files() -> dict[str, str]:
    """Every WGSL file under wgsl/, include-resolved, by its path relative to wgsl/."""
    out = {}
    for path in sorted((ROOT / "wgsl").rglob("*.wgsl")):
        rel = path.relative_to(ROOT / "wgsl").as_posix()
        try:
            out[rel] = resolve_includes(rel)
        except (FileNotFoundError, UnicodeDecodeError):
            continue  # a file being written (an include not there yet): no pass can use it
    return out


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


class Recorder:
    """Wraps wgpu-py's native classes while active; records objects, host writes and the
    commands of the graph pass whose `encode` is running."""

    def __init__(self):
        self.objects: dict[int, dict] = {}  # id(obj) -> record
        self.keep: list = []  # strong refs, so ids stay unique
        self.counts: dict[str, int] = {}
        self.shadow: dict[str, bytearray] = {}  # buffer id -> host-side contents
        self.pass_name: str | None = None
        self.commands: dict[str, list] = {}
        self.problems: list[str] = []
        self.paused = False  # the exporter's own readbacks are not part of the frame
        self._patches: list = []
        self._wgsl = _wgsl_files()
        self._by_text = {text: rel for rel, text in self._wgsl.items()}

    # object registry
    def register(self, obj, kind: str, **fields) -> dict:
        n = self.counts.get(kind, 0)
        self.counts[kind] = n + 1
        rec = {"id": f"{kind}{n}", "type": kind, **fields}
        self.objects[id(obj)] = rec
        self.keep.append(obj)
        return rec

    def ref(self, obj) -> dict:
        rec = self.objects.get(id(obj))
        if rec is None:
            kind = _KINDS.get(type(obj), type(obj).__name__)
            rec = self.register(obj, kind, unknown=True)
            self.problems.append(f"{rec['id']}: {kind} created outside the recorder")
        return {"$ref": rec["id"]}

    def ser(self, v):
        if isinstance(v, native.GPUObjectBase):
            return self.ref(v)
        if isinstance(v, dict):
            return {str(k): self.ser(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [self.ser(x) for x in v]
        if isinstance(v, (bool, int, float, str)) or v is None:
            return v
        if isinstance(v, (np.integer, np.floating)):
            return v.item()
        raise TypeError(f"cannot record {type(v).__name__}")

    # patching
    def _patch(self, cls, name, make):
        orig = getattr(cls, name)
        self._patches.append((cls, name, cls.__dict__.get(name)))
        setattr(cls, name, make(orig))

    def __enter__(self):
        for meth, kind in _CREATE.items():
            self._patch(native.GPUDevice, meth, functools.partial(self._wrap_create, kind=kind))
        self._patch(native.GPUTexture, "create_view", self._wrap_view)
        self._patch(native.GPUPipelineBase, "get_bind_group_layout", self._wrap_auto_layout)
        self._patch(native.GPUQueue, "write_buffer", self._wrap_write_buffer)
        self._patch(native.GPUBuffer, "write_mapped", self._wrap_write_mapped)
        for op in _ENCODER_OPS:
            self._patch(native.GPUCommandEncoder, op, functools.partial(self._wrap_op, op=op))
        for cls, ops in _PASS_OPS.items():
            for op in ops:
                self._patch(cls, op, functools.partial(self._wrap_op, op=op))
        return self

    def __exit__(self, *exc):
        for cls, name, orig in reversed(self._patches):
            if orig is None:
                delattr(cls, name)
            else:
                setattr(cls, name, orig)
        self._patches.clear()

    def _wrap_create(self, orig, kind):
        sig = inspect.signature(orig)

        def create(dev, *a, **kw):
            obj = orig(dev, *a, **kw)
            if self.paused:
                return obj
            desc = dict(sig.bind(dev, *a, **kw).arguments)
            desc.pop("self")
            if kind == "shader":
                code = desc.pop("code")
                rel = self._by_text.get(code)
                if rel is None:
                    self.problems.append(f"shader {desc.get('label')!r} is not a wgsl/ file")
                    desc["code"] = code
                else:
                    desc["wgsl"] = rel
                desc["sha256"] = sha256(code)
            if kind in ("buffer", "texture"):
                desc["usage"] = int(obj.usage)
            if kind == "texture":
                desc["size"] = list(obj.size)
                desc["format"] = str(obj.format)
                desc["mip_level_count"] = obj.mip_level_count
            rec = self.register(obj, kind, desc=self.ser(desc))
            if kind == "buffer":
                self.shadow[rec["id"]] = bytearray(obj.size)
            return obj

        return create

    def _wrap_view(self, orig):
        def create_view(tex, **kw):
            view = orig(tex, **kw)
            self.register(view, "view", texture=self.ref(tex), desc=self.ser(kw))
            return view

        return create_view

    def _wrap_auto_layout(self, orig):
        def get_bind_group_layout(pipeline, index):
            layout = orig(pipeline, index)
            self.register(layout, "bind_group_layout", pipeline=self.ref(pipeline), index=index)
            return layout

        return get_bind_group_layout

    def _host_write(self, buf, offset, data):
        rec = self.objects.get(id(buf))
        if rec is None:
            return
        raw = memoryview(data).cast("B")
        self.shadow[rec["id"]][offset : offset + raw.nbytes] = raw

    def _wrap_write_buffer(self, orig):
        def write_buffer(queue, buffer, buffer_offset, data, data_offset=0, size=None):
            orig(queue, buffer, buffer_offset, data, data_offset, size)
            raw = memoryview(data).cast("B")
            end = raw.nbytes if size is None else data_offset + size
            self._host_write(buffer, buffer_offset, raw[data_offset:end])

        return write_buffer

    def _wrap_write_mapped(self, orig):
        def write_mapped(buf, data, buffer_offset=None):
            orig(buf, data, buffer_offset)
            self._host_write(buf, buffer_offset or 0, data)

        return write_mapped

    def _wrap_op(self, orig, op):
        sig = inspect.signature(orig)

        def command(enc, *a, **kw):
            result = orig(enc, *a, **kw)
            if self.pass_name is None:
                return result
            args = dict(sig.bind(enc, *a, **kw).arguments)
            args.pop("self")
            cmd = {"op": op}
            if op.startswith("begin_"):  # one descriptor (keyword arguments)
                dropped = [k for k in _OPTIONAL_ARGS if args.pop(k, None) is not None]
                if dropped:
                    cmd["dropped"] = dropped
                cmd["desc"] = self.ser(args)
            else:  # positional, in the WebGPU order
                cmd["args"] = self.ser(list(args.values()))
            self.commands[self.pass_name].append(cmd)
            return result

        return command

    def watch(self, p, device, snapshot) -> None:
        """Attribute the commands `p.encode` issues to the graph pass `p`, and run the pass as
        its own submit so that `snapshot(p, "before" | "after")` sees the resources around it
        (same commands in the same order as one frame encoder: the same results)."""
        self.commands[p.name] = []
        encode = p.encode

        def watched(encoder, timestamp_writes):
            snapshot(p, "before")
            own = device.create_command_encoder(label=p.name)
            self.pass_name = p.name
            try:
                encode(own, None)
            finally:
                self.pass_name = None
            device.queue.submit([own.finish()])
            snapshot(p, "after")

        p.encode = watched


# --- WGSL reflection (for the manifest's binding tables and the docs) ---------------------------

_BINDING = re.compile(
    r"@group\((\d+)\)\s*@binding\((\d+)\)\s*var(?:<([^>]*)>)?\s+(\w+)\s*:\s*([^;]+);")
_WORKGROUP = re.compile(r"@compute\s+@workgroup_size\(([^)]*)\)\s*fn\s+(\w+)")
_COMMENT = re.compile(r"//[^\n]*")


def wgsl_bindings(code: str) -> list[dict]:
    code = _COMMENT.sub("", code)
    out = []
    for g, b, space, name, ty in _BINDING.findall(code):
        ty = " ".join(ty.split())
        if space:
            parts = [s.strip() for s in space.split(",")]
            kind = parts[0] if parts[0] == "uniform" else f"storage, {parts[1] if len(parts) > 1 else 'read'}"
        elif ty.startswith("texture_storage"):
            kind = "storage texture, " + ty.rstrip(">").split(",")[-1].strip()
        elif ty.startswith("texture"):
            kind = "texture"
        elif ty.startswith("sampler"):
            kind = "sampler"
        else:
            kind = "?"
        out.append({"group": int(g), "binding": int(b), "name": name, "type": ty, "kind": kind})
    return out


def wgsl_workgroup(code: str, entry: str) -> list[int] | None:
    for size, fn in _WORKGROUP.findall(_COMMENT.sub("", code)):
        if fn == entry:
            dims = [int(s.strip().rstrip("u")) for s in size.split(",") if s.strip()]
            return (dims + [1, 1])[:3]
    return None


# --- export --------------------------------------------------------------------------------------


def subresources(size, mips: int):
    """(level, width, height, layers) of a 2D texture's mip chain; files hold them in order."""
    w, h, layers = size
    return [(lv, max(1, w >> lv), max(1, h >> lv), layers) for lv in range(mips)]


def _read_texture(device, tex) -> bytes:
    """Portable readback, every mip level and layer: copy into a buffer with rows padded to 256
    bytes, map, strip the padding."""
    bpp = TEXEL_BYTES[str(tex.format)]
    out = []
    for level, w, h, layers in subresources(tex.size, tex.mip_level_count):
        row = (w * bpp + 255) // 256 * 256
        buf = device.create_buffer(size=row * h * layers,
                                   usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST)
        enc = device.create_command_encoder()
        enc.copy_texture_to_buffer({"texture": tex, "mip_level": level},
                                   {"buffer": buf, "offset": 0, "bytes_per_row": row, "rows_per_image": h},
                                   (w, h, layers))
        device.queue.submit([enc.finish()])
        buf.map_sync(wgpu.MapMode.READ)
        raw = np.frombuffer(buf.read_mapped(), np.uint8).reshape(layers * h, row)[:, : w * bpp].copy()
        buf.unmap()
        out.append(raw.tobytes())
    return b"".join(out)


def _walk_refs(v, out: list):
    if isinstance(v, dict):
        if "$ref" in v and len(v) == 1:
            out.append(v["$ref"])
        for x in v.values():
            _walk_refs(x, out)
    elif isinstance(v, list):
        for x in v:
            _walk_refs(x, out)


# Frames beside every method's defaults, for passes that only a non-default setting or scene
# builds: name -> (method, RenderSettings fields, scene or None for the default)
VARIANTS = {
    "vsgl-fis": ("vsgl", {"vsgl": VsglSettings(placement="fis")}, None),
    # VSGL with visibility: an ISM tile per VSGL, the per-pixel shading, the blur (fis: a fixed
    # count and order of VSGLs, so that tile j is the same light in both runs)
    "vsgl-visibility": ("vsgl", {"vsgl": VsglSettings(placement="fis", visibility="ism",
                                                      visibility_tile=16, visibility_points=4096,
                                                      visibility_points_per_light=256)}, None),
    # a spot and a point light: seven light views, their sums
    "two-lights": ("direct", None, ROOT / "scenes" / "two_lights.json"),
    # a directional light: the orthographic view through VSGL's passes
    "sun-vsgl": ("vsgl", None, ROOT / "scenes" / "sun.json"),
    # the VSGL shading's GPU shape (one pixel per invocation, VSGLs in workgroup memory), which
    # a browser on a GPU adapter runs; the methods' frames are exported on lavapipe (block shape)
    "vsgl-gpu-shape": ("vsgl", {"kernel_shape": "gpu"}, None),
}


def export(out_dir: Path, scene_path: Path = DEFAULT_SCENE, size=DEFAULT_SIZE,
           rsm_size: int = DEFAULT_RSM, method: str = "direct", settings: dict | None = None) -> dict:
    """Render one frame with the recorder on; write the manifest and resource files.
    `settings`: RenderSettings fields beside rsm_size (a variant's)."""
    from vsgl_wgpu.core.device import WEBGPU_DEFAULT_LIMITS, get_gpu
    from vsgl_wgpu.frame.renderer import Renderer, RenderSettings
    from vsgl_wgpu.scene.loader import load_scene

    out_dir.mkdir(parents=True, exist_ok=True)
    for old in out_dir.glob("*.bin"):
        old.unlink()
    gpu = get_gpu()
    device = gpu.device
    # the portable path: no optional features (the graph then times the frame on the host)
    portable = dataclasses.replace(gpu, features=frozenset(), pipelines={})  # all recorded
    scene = load_scene(scene_path)
    rec = Recorder()
    device = gpu.device
    snaps: dict[tuple[str, str, str], bytes | None] = {}  # (pass, before|after, resource name)

    def read_back(obj) -> bytes | None:
        rec.paused = True
        try:
            if isinstance(obj, native.GPUTexture):
                ok = obj.usage & wgpu.TextureUsage.COPY_SRC and str(obj.format) in TEXEL_BYTES
                return _read_texture(device, obj) if ok else None
            return bytes(device.queue.read_buffer(obj)) if obj.usage & wgpu.BufferUsage.COPY_SRC else None
        finally:
            rec.paused = False

    def graph_object(name: str):
        return graph.textures.get(name) or getattr(graph, "buffers", {}).get(name)

    def snapshot(p, when: str) -> None:
        specs = p.writes if when == "after" else p.reads + p.writes
        for spec in specs:
            snaps[(p.name, when, spec.name)] = read_back(graph_object(spec.name))

    with rec:
        renderer = Renderer(portable, scene, size[0], size[1], method,
                            RenderSettings(rsm_size=rsm_size, **(settings or {})))
        graph = renderer.graph
        for p in graph.passes:
            rec.watch(p, device, snapshot)
        renderer.frame()
    # The page runs the whole frame FRAMES times on one set of objects; so does Python, so that
    # the temporal average's history (frame/temporal.py) holds as many frames in both. The
    # passes' inputs and outputs are the first frame's; the later frames are the graph's own
    # (unwatched) and write what the first wrote to the host.
    for p in graph.passes:
        del p.encode
    graph._commands = None
    for _ in range(FRAMES - 1):
        renderer.frame()
    by_id = {r["id"]: (r, obj) for obj in rec.keep if (r := rec.objects.get(id(obj)))}
    objects = {r["id"]: r for r, _ in by_id.values()}

    # every texture's and buffer's contents after the frame; buffers also as the host wrote them
    files: dict[str, dict] = {}
    for rid, (r, obj) in by_id.items():
        if r["type"] == "texture":
            entry = files.setdefault(rid, {})
            data = read_back(obj)
            if data is not None:
                (out_dir / f"{rid}.final.bin").write_bytes(data)
                entry["final"] = f"{rid}.final.bin"
        elif r["type"] == "buffer":
            if obj.usage & (wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.MAP_WRITE):
                continue  # staging buffers: never bound by a pass
            entry = files.setdefault(rid, {})
            (out_dir / f"{rid}.initial.bin").write_bytes(bytes(rec.shadow[rid]))
            entry["initial"] = f"{rid}.initial.bin"
            data = read_back(obj)
            if data is not None:
                (out_dir / f"{rid}.final.bin").write_bytes(data)
                entry["final"] = f"{rid}.final.bin"

    res_by_name = {name: rec.objects[id(obj)]["id"] for name, obj in
                   [*graph.textures.items(), *getattr(graph, "buffers", {}).items()]}
    graph_ids = set(res_by_name.values())

    def snap_file(p, when: str, name: str, keep_zeros: bool) -> str | None:
        data = snaps.get((p.name, when, name))
        if data is None or (not keep_zeros and not any(data)):
            return None  # unreadable, or all zeros (what a fresh object holds)
        f = f"{res_by_name[name]}.{p.name}.{when}.bin"
        (out_dir / f).write_bytes(data)
        return f

    def resolve(ref: str) -> dict:
        return objects[ref]

    def texture_of(ref: str) -> str | None:
        r = resolve(ref)
        return r["texture"]["$ref"] if r["type"] == "view" else (ref if r["type"] == "texture" else None)

    passes = []
    for p in graph.passes:
        cmds = rec.commands[p.name]
        info = {"name": p.name, "kind": p.kind, "commands": cmds, "pipelines": [],
                "bindings": [], "dispatch": [], "draws": [], "attachments": [], "buffer_types": {},
                "unexported_inputs": [], "block": list(getattr(p, "block", (1, 1)))}
        pipeline = None
        buffers_read, buffers_written, textures_bound = set(), set(), set()
        for c in cmds:
            args = c.get("args", [])
            if c["op"] == "set_pipeline":
                pipeline = resolve(args[0]["$ref"])
                desc = pipeline["desc"]
                stage_descs = [desc[k] for k in ("compute", "vertex", "fragment") if k in desc]
                shader = resolve(stage_descs[0]["module"]["$ref"])
                code = rec._wgsl.get(shader["desc"].get("wgsl"), shader["desc"].get("code", ""))
                stages = {k: desc[k].get("entry_point") for k in ("compute", "vertex", "fragment")
                          if k in desc}
                pinfo = {"id": pipeline["id"], "wgsl": shader["desc"].get("wgsl"), "stages": stages,
                         "bindings": wgsl_bindings(code),
                         "layout": "auto" if desc.get("layout") == "auto" else "explicit"}
                if "compute" in stages:
                    pinfo["workgroup_size"] = wgsl_workgroup(code, stages["compute"])
                if "vertex" in desc:
                    pinfo["vertex_buffers"] = desc["vertex"].get("buffers", [])
                    pinfo["primitive"] = desc.get("primitive", {})
                    pinfo["depth_stencil"] = desc.get("depth_stencil")
                    pinfo["targets"] = [t["format"] for t in desc["fragment"].get("targets", [])]
                info["pipelines"].append(pinfo)
            elif c["op"] == "set_bind_group":
                group, bg = args[0], resolve(args[1]["$ref"])
                access = {b["binding"]: b for b in (info["pipelines"][-1]["bindings"] if info["pipelines"] else [])
                          if b["group"] == group}
                for e in bg["desc"]["entries"]:
                    res = e["resource"]
                    w = access.get(e["binding"], {})
                    row = {"group": group, "binding": e["binding"], "name": w.get("name"),
                           "type": w.get("type"), "kind": w.get("kind")}
                    if isinstance(res, dict) and "buffer" in res:
                        bid = res["buffer"]["$ref"]
                        row["buffer"] = bid
                        info["buffer_types"][bid] = w.get("type")
                        if w.get("kind") == "storage, read_write":
                            buffers_written.add(bid)
                        else:
                            buffers_read.add(bid)
                    elif isinstance(res, dict) and "$ref" in res:
                        tid = texture_of(res["$ref"])
                        if tid:
                            row["texture"] = tid
                            textures_bound.add(tid)
                        else:
                            row["object"] = res["$ref"]
                    info["bindings"].append(row)
            elif c["op"] in ("set_vertex_buffer", "set_index_buffer"):
                buffers_read.add(args[1 if c["op"] == "set_vertex_buffer" else 0]["$ref"])
            elif c["op"].startswith("dispatch"):
                info["dispatch"].append({"op": c["op"], "args": args})
            elif c["op"].startswith("draw"):
                info["draws"].append({"op": c["op"], "args": args})
            elif c["op"] == "begin_render_pass":
                d = c["desc"]
                for a in d.get("color_attachments", []):
                    info["attachments"].append({"texture": texture_of(a["view"]["$ref"]), "role": "colour",
                                                "load_op": a.get("load_op"), "store_op": a.get("store_op")})
                ds = d.get("depth_stencil_attachment")
                if ds:
                    info["attachments"].append({"texture": texture_of(ds["view"]["$ref"]), "role": "depth",
                                                "load_op": ds.get("depth_load_op"),
                                                "store_op": ds.get("depth_store_op")})
        reads = [res_by_name[t.name] for t in p.reads]
        writes = [res_by_name[t.name] for t in p.writes]
        undeclared = (textures_bound | buffers_read | buffers_written) & graph_ids - set(reads) - set(writes)
        for t in sorted(undeclared):
            rec.problems.append(f"{p.name}: binds {objects[t]['desc'].get('label')} it does not declare")
        for b in sorted(buffers_written - graph_ids):
            rec.problems.append(f"{p.name}: writes buffer {objects[b]['desc'].get('label') or b}, "
                                "which is not a graph resource")
        # inputs: graph resources as they were just before the pass (None: zeros); other buffers
        # as the host wrote them
        inputs = {}
        for spec in p.reads + p.writes:
            rid = res_by_name[spec.name]
            inputs[rid] = snap_file(p, "before", spec.name, keep_zeros=False)
            if snaps.get((p.name, "before", spec.name)) is None and spec in p.reads \
                    and any(spec in q.writes for q in graph.passes[: graph.passes.index(p)]):
                info["unexported_inputs"].append(spec.name)
        for b in sorted((buffers_read | buffers_written) - graph_ids):
            inputs[b] = files[b]["initial"]
        outputs = {}
        for spec in p.writes:  # None: cannot be read back (e.g. depth), not compared
            outputs[res_by_name[spec.name]] = snap_file(p, "after", spec.name, keep_zeros=True)
        # Without all its inputs a pass cannot run alone on Python's data; the whole-frame run in
        # the page still covers it. The fix: declare the input readback=True.
        info["isolated"] = not info["unexported_inputs"]
        info["reads"], info["writes"] = reads, writes
        info["inputs"], info["outputs"] = inputs, outputs
        passes.append(info)

    extents = {"screen": list(size), "rsm": [rsm_size, rsm_size]}

    def extent_of(label: str) -> str | None:
        handle = graph.handles.get(label)
        if handle is None or not hasattr(handle, "format"):
            return None
        if label.startswith("rsm.") and list(handle.size) == extents["rsm"]:
            return "rsm"  # the light's maps (the example's screen may have the same size)
        return "screen" if list(handle.size) == extents["screen"] else "grid"

    manifest = {
        "scene": str(Path(scene_path).resolve().relative_to(ROOT)) if Path(scene_path).resolve().is_relative_to(ROOT) else str(scene_path),
        "method": method,
        "extents": extents,
        "frames": FRAMES,
        "python": {"adapter": gpu.description, "wgpu": wgpu.__version__,
                   "features_used": sorted(portable.features),
                   "optional_features": sorted(gpu.features)},
        "webgpu_default_limits": WEBGPU_DEFAULT_LIMITS,
        "textures": {tid: {"label": objects[tid]["desc"].get("label"),
                           "format": objects[tid]["desc"]["format"],
                           "size": objects[tid]["desc"]["size"],
                           "texel_bytes": TEXEL_BYTES.get(objects[tid]["desc"]["format"]),
                           "subresources": subresources(objects[tid]["desc"]["size"],
                                                        objects[tid]["desc"]["mip_level_count"]),
                           "extent": extent_of(objects[tid]["desc"].get("label")),
                           **files.get(tid, {})}
                     for tid in objects if objects[tid]["type"] == "texture"},
        "buffers": {bid: {"label": objects[bid]["desc"].get("label"),
                          "size": objects[bid]["desc"]["size"], "graph": bid in graph_ids,
                          "usage": objects[bid]["desc"]["usage"], **files[bid]}
                    for bid in files if objects[bid]["type"] == "buffer"},
        "shaders": {rel: sha256(text) for rel, text in rec._wgsl.items()},
        "objects": objects,
        "passes": passes,
        "problems": rec.problems,
    }
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return manifest


# --- docs/porting.md ------------------------------------------------------------------------------


def _extent_formula(n: int, wg: int, extents: dict, axis: int) -> str:
    for name, sym in (("screen", "WH"), ("rsm", "RR")):
        if name in extents and math.ceil(extents[name][axis] / wg) == n:
            return f"⌈{sym[axis]}/{wg}⌉" if wg > 1 else sym[axis]
    return str(n)


def _extent_name(d: dict) -> str:
    known = {"screen": "W×H", "rsm": "R×R"}
    if d.get("extent") in known:
        return known[d["extent"]]
    size = "×".join(map(str, d["size"][:2]))
    return f"`{d['extent']}` extent [{size}]" if d.get("extent") else size


def _pass_section(m: dict, p: dict, ext: dict, other_shape: bool = False) -> list[str]:
    """`other_shape`: the pass was described with other entry points (named in the heading)."""
    tex, buf = m["textures"], m["buffers"]

    def tname(t):
        d = tex[t]
        mips = d["subresources"][-1][0] + 1 if d.get("subresources") else 1
        return f"`{d['label']}` ({d['format']}, {_extent_name(d)}{f', {mips} mips' if mips > 1 else ''})"

    def bname(b):
        return f"`{buf[b]['label'] or b}` ({buf[b]['size']} B)"

    lines = []
    entries = "".join(f", `{e}`" for pi in p["pipelines"] for e in pi["stages"].values())
    lines.append(f"### `{p['name']}` ({p['kind']}{entries if other_shape else ''})")
    lines.append("")
    for pi in p["pipelines"]:
        stages = ", ".join(f"{k} `{v}`" for k, v in pi["stages"].items())
        layout = ("`auto`" if pi.get("layout") == "auto"
                  else "explicit, the bindings the entry point uses")
        lines.append(f"- Shader: `wgsl/{pi['wgsl']}` ({stages}); layout {layout}.")
        if "workgroup_size" in pi and pi["workgroup_size"]:
            wg = pi["workgroup_size"]
            lines.append(f"- Workgroup size: {wg[0]}×{wg[1]}×{wg[2]}.")
        if "vertex_buffers" in pi:
            for vb in pi["vertex_buffers"]:
                attrs = ", ".join(f"@location({a['shader_location']}) {a['format']} at {a['offset']}"
                                  for a in vb["attributes"])
                lines.append(f"- Vertex buffer: stride {vb['array_stride']} B, "
                             f"{vb.get('step_mode', 'vertex')} step: {attrs}.")
            prim = pi["primitive"]
            lines.append(f"- Primitive: {prim.get('topology', 'triangle-list')}, cull "
                         f"{prim.get('cull_mode', 'none')}.")
            ds = pi["depth_stencil"]
            if ds:
                lines.append(f"- Depth: {ds['format']}, compare `{ds.get('depth_compare')}`, "
                             f"write {str(ds.get('depth_write_enabled')).lower()}.")
            lines.append("- Colour targets: " + ", ".join(pi["targets"]) + ".")
    lines += ["", "| binding | WGSL | kind | bound to |", "|---|---|---|---|"]
    for b in p["bindings"]:
        what = (tname(b["texture"]) if "texture" in b else bname(b["buffer"]) if "buffer" in b
                else f"`{b.get('object')}`")
        lines.append(f"| {b['group']}.{b['binding']} | `{b['name']}: {b['type']}` | {b['kind']} | {what} |")
    if p["attachments"]:
        lines += ["", "| attachment | texture | load / store |", "|---|---|---|"]
        for a in p["attachments"]:
            lines.append(f"| {a['role']} | {tname(a['texture'])} | {a['load_op']} / {a['store_op']} |")
    lines.append("")
    for dd in p["dispatch"]:
        wg = (p["pipelines"][-1].get("workgroup_size") or [1, 1, 1])
        d = dd["args"]
        if dd["op"] == "dispatch_workgroups_indirect":
            b = d[0]["$ref"]
            by = ("an earlier pass" if any(b in q["writes"] for q in m["passes"])
                  else "the host")
            lines.append(f"- Indirect dispatch: the workgroup counts are read from {bname(b)} at byte "
                         f"{d[1]} (written by {by}); workgroup {wg[0]}×{wg[1]}×{wg[2]}.")
            continue
        d = (list(d) + [1, 1])[:3]
        blk = p.get("block", [1, 1])  # texels per invocation (ComputePass.block)
        f = [_extent_formula(d[k], wg[k] * blk[k], ext, k) if k < 2 else str(d[k]) for k in range(3)]
        each = f"; each invocation shades {blk[0]}×{blk[1]} texels" if blk != [1, 1] else ""
        lines.append(f"- Dispatch: {f[0]} × {f[1]} × {f[2]} workgroups "
                     f"[{' × '.join(str(x) for x in d)}]{each}.")
    for d in p["draws"]:
        lines.append(f"- `{d['op']}`({', '.join(map(str, d['args']))}): the scene's de-indexed "
                     "triangles (3 vertices each, from `vsgl_wgpu/scene/gpu_scene.py`).")
    lines.append("")
    return lines


def porting_doc(manifests: dict[str, dict]) -> str:
    """The porting guide for every method's frame (`manifests`: method -> export manifest)."""
    m = next(iter(manifests.values()))
    ext = m["extents"]

    lines = [
        "# Porting to WebGPU",
        "",
        "<!-- generated by tools/export_pass_io.py from the frame graph; do not edit by hand"
        " (tests/test_webgpu_port.py fails when it is out of date) -->",
        "",
        "Every pass of the frame is plain WebGPU: the WGSL files under `wgsl/` run unchanged in a",
        "browser (checked in CI against headless Chromium, Dawn/Tint on SwiftShader, by",
        "`tests/test_webgpu_port.py`), with the **WebGPU default limits** and **no optional",
        "features**. A port follows this page: the passes in order, what each binds, the formats",
        "and the dispatch / draw sizes.",
        "",
        "## Shader sources",
        "",
        "WGSL has no preprocessor. A line `#include \"common/x.wgsl\"` (path relative to `wgsl/`,",
        "the whole line, regex `^\\s*#include\\s+\"([^\"]+)\"\\s*$` in multi-line mode) is replaced",
        "by that file's text, itself resolved the same way, each file at most once per shader",
        "(a second include of a file becomes the empty string). `vsgl_wgpu/core/shaders.py` and",
        "`web/harness.js` do exactly this; the harness checks that the two give byte-identical text",
        "(SHA-256). Uniform structs (`struct Frame` in `wgsl/common/frame.wgsl`) are laid out by",
        "the WGSL alignment rules; Python reads the layout from the WGSL text.",
        "",
        "## Device",
        "",
        "- Limits: the WebGPU defaults (`vsgl_wgpu/core/device.py` `WEBGPU_DEFAULT_LIMITS`, the same",
        "  table the browser grants to `requestDevice()` without `requiredLimits`).",
        "- Optional features: none are needed. `timestamp-query` is used by the Python side only to",
        "  time passes; without it the graph times the whole frame on the host, and the page times",
        "  each pass with `queue.onSubmittedWorkDone()`.",
        "- Bind groups: listed per pass below (group.binding). Every pipeline has an explicit",
        "  layout that holds exactly the bindings its entry points reach (`vsgl_wgpu/core/shaders.py`",
        "  `used_bindings`); passes bind resources by the WGSL variable names",
        "  (`vsgl_wgpu/core/passes.py`), and the binding numbers are the shader's.",
        "- Textures are created with the usages their readers and writers need (TEXTURE_BINDING for",
        "  reads, RENDER_ATTACHMENT or STORAGE_BINDING for writes, COPY_SRC for readback); only",
        "  `textureLoad` is used, so no float32-filterable is needed.",
        "- Kernel shapes: `vsgl_shade` has two entry points that compute the same image,",
        "  `shade_blocks` (a 4×8 pixel block per invocation, for CPU adapters: lavapipe, SwiftShader)",
        "  and `shade_pixels` (one pixel per invocation, batches of 64 VSGLs in 4 KiB of workgroup",
        "  memory, for GPUs); Python picks by adapter (`--kernel-shape auto`), and a port on a GPU",
        "  takes `shade_pixels` (the `vsgl-gpu-shape` frame below).",
        "",
        "Sizes below: W×H the screen, R×R the RSM; numbers in brackets are for the exported",
        f"example (`{m['scene']}`, W×H = {ext['screen'][0]}×{ext['screen'][1]}, R = {ext['rsm'][0]}).",
        "",
        "## Frame resources",
        "",
        "| texture | format | size | usage (all methods) |",
        "|---|---|---|---|",
    ]
    usage_names = [(1, "COPY_SRC"), (2, "COPY_DST"), (4, "TEXTURE_BINDING"), (8, "STORAGE_BINDING"),
                   (16, "RENDER_ATTACHMENT")]
    buf_usage = [(4, "COPY_SRC"), (8, "COPY_DST"), (32, "VERTEX"), (64, "UNIFORM"), (128, "STORAGE"),
                 (256, "INDIRECT")]
    seen, buffers_rows, tex_rows = set(), [], {}
    for mm in manifests.values():  # usages: the union over the methods
        for t, d in mm["textures"].items():
            if d["extent"] is None:
                continue
            row = tex_rows.setdefault(d["label"], [d, 0])
            row[1] |= mm["objects"][t]["desc"]["usage"]
    for label, (d, u) in tex_rows.items():
        lines.append(f"| `{label}` | {d['format']} | {_extent_name(d)} | "
                     + " \\| ".join(n for bit, n in usage_names if u & bit) + " |")
    for mm in manifests.values():
        for b, d in mm["buffers"].items():
            if not d.get("graph") or d["label"] in seen:
                continue
            seen.add(d["label"])
            buffers_rows.append(f"| `{d['label']}` | {d['size']} B | "
                                + " \\| ".join(n for bit, n in buf_usage if d["usage"] & bit) + " |")
    if buffers_rows:
        lines += ["", "| buffer (graph) | size [at the example size] | usage |", "|---|---|---|", *buffers_rows]
    lines += ["", "## Methods: the passes of each frame, in order", ""]
    for method, mm in manifests.items():
        lines.append(f"- `{method}`: " + " → ".join(f"`{p['name']}`" for p in mm["passes"]))
    lines += ["", "## Passes", ""]
    described = set()  # a pass once per shape: a setting may pick another entry point
    for mm in manifests.values():
        for p in mm["passes"]:
            shape = (p["name"], *(e for pi in p["pipelines"] for e in pi["stages"].values()))
            if shape in described:
                continue
            other = any(name == p["name"] for name, *_ in described)
            described.add(shape)
            lines += _pass_section(mm, p, ext, other)
    lines += [
        "## Running the passes in a browser",
        "",
        "```sh",
        ".venv/bin/python tools/export_pass_io.py --out out/webgpu_io --serve",
        "```",
        "",
        "renders the example frame of every method in Python, exports every pass's inputs and",
        "outputs to `out/webgpu_io/<method>/` and serves `web/`, `wgsl/` and the export on http://127.0.0.1:8000/ —",
        "open http://127.0.0.1:8000/web/index.html?manifest=/io/direct/manifest.json (or another",
        "method) in a browser with WebGPU (Chrome on Linux: start it with `--enable-unsafe-webgpu`;",
        "`--chromium` instead of `--serve` runs it headless and prints the report). The page (`web/harness.js`, plain JavaScript, no build",
        "step) fetches the WGSL files as they are, resolves the includes, recreates the recorded",
        "pipelines and bind groups, runs each pass on Python's inputs, then the whole frame from the",
        "scene buffers alone, and shows each output's largest difference from the Python result.",
        "The CI test does the same in headless Chromium (`--headless=new --enable-unsafe-webgpu`)",
        "and compares in Python.",
        "",
    ]
    return "\n".join(lines)


# --- serving ------------------------------------------------------------------------------------


class Results:
    """What the page POSTs back: output bytes by path, and the final JSON report."""

    def __init__(self):
        self.blobs: dict[str, bytes] = {}
        self.report: dict | None = None
        self.done = threading.Event()


def make_server(io_dir: Path, port: int = 0, overrides: dict[str, str] | None = None,
                results: Results | None = None, quiet: bool = True):
    """A loopback HTTP server: the repository's web/ and wgsl/, `io_dir` at /io/, `overrides` (path ->
    text) served instead of files (the test's broken shaders), POST /report/... into results."""
    overrides = overrides or {}
    results = results if results is not None else Results()
    root = ROOT.resolve()
    io_root = Path(io_dir).resolve()

    class Handler(http.server.BaseHTTPRequestHandler):
        def log_message(self, fmt, *args):
            if not quiet:
                sys.stderr.write("serve: " + fmt % args + "\n")

        def _send(self, code, body: bytes, ctype="application/octet-stream"):
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self):
            path = unquote(urlparse(self.path).path)
            if path in overrides:
                return self._send(200, overrides[path].encode(), "text/plain; charset=utf-8")
            if path.startswith("/io/"):
                base, rel = io_root, path[4:]
            elif path.startswith(("/web/", "/wgsl/")):  # the page and the shaders, nothing else
                base, rel = root, path.lstrip("/")
            else:
                return self._send(404, b"not found", "text/plain")
            target = (base / rel).resolve()
            if not target.is_relative_to(base) or not target.is_file():
                return self._send(404, b"not found", "text/plain")
            ctype = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                     ".json": "application/json", ".wgsl": "text/plain; charset=utf-8",
                     ".md": "text/plain; charset=utf-8"}.get(target.suffix, "application/octet-stream")
            self._send(200, target.read_bytes(), ctype)

        def do_POST(self):
            path = unquote(urlparse(self.path).path)
            body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
            if not path.startswith("/report/"):
                return self._send(404, b"not found", "text/plain")
            key = path[len("/report/"):]
            if key == "done":
                results.report = json.loads(body)
            else:
                results.blobs[key] = body
            try:
                self._send(200, b"ok", "text/plain")
            except OSError:  # the browser went away (it is closed once the report is in)
                pass
            if key == "done":
                results.done.set()

    server = http.server.ThreadingHTTPServer(("127.0.0.1", port), Handler)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    return server, results


CHROMIUM_ENV = "VSGL_CHROMIUM"  # path to a Chromium binary (default: Debian's)
CHROMIUM_FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu-sandbox", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--disable-quic", "--enable-unsafe-webgpu")


def find_chromium() -> str | None:
    """The Chromium binary itself (Debian's /usr/bin/chromium is a wrapper script)."""
    import os
    import shutil

    for cand in (os.environ.get(CHROMIUM_ENV), "/usr/lib/chromium/chromium",
                 shutil.which("chromium-browser"), shutil.which("chromium")):
        if cand and Path(cand).is_file() and os.access(cand, os.X_OK):
            return cand
    return None


def run_page(io_dir: Path, overrides: dict[str, str] | None = None, mode: str = "passes,frame",
             timeout: float = 180.0, chromium: str | None = None,
             manifest: str = "/io/manifest.json") -> tuple[dict, dict[str, bytes], str]:
    """Serve the page, open it in headless Chromium, wait for its report.

    Returns (report, posted blobs by key, Chromium's log). Raises RuntimeError when the page
    reports nothing in `timeout` seconds or Chromium exits first."""
    import os
    import signal
    import subprocess
    import tempfile
    import time

    chromium = chromium or find_chromium()
    if chromium is None:
        raise RuntimeError("Chromium not found (apt-get install chromium, or set $VSGL_CHROMIUM)")
    server, results = make_server(io_dir, 0, overrides)
    url = (f"http://127.0.0.1:{server.server_port}/web/index.html?manifest={manifest}"
           f"&report=/report&mode={mode}")
    with tempfile.TemporaryDirectory(prefix="vsgl-chromium-") as profile, \
            tempfile.TemporaryFile() as log:
        proc = subprocess.Popen([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", url],
                                stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        try:
            deadline = time.monotonic() + timeout
            while not results.done.wait(0.2):
                if proc.poll() is not None:
                    raise RuntimeError(f"Chromium exited ({proc.returncode}) before the page reported")
                if time.monotonic() > deadline:
                    raise RuntimeError(f"no report from the page within {timeout:.0f} s")
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)  # Chromium and its own child processes
                try:
                    proc.wait(10)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait()
            server.shutdown()
            server.server_close()
            log.seek(0)
            text = log.read().decode(errors="replace")
        if not results.done.is_set():
            raise RuntimeError(f"no report from the page; Chromium log:\n{text[-4000:]}")
    return results.report, results.blobs, text


def export_all(out: Path, scene: Path = DEFAULT_SCENE, size=DEFAULT_SIZE, rsm_size: int = DEFAULT_RSM,
               methods=None) -> dict[str, dict]:
    """Every method's frame and every variant's, each into out/<name>/ (`methods`: only these
    names)."""
    from vsgl_wgpu.frame.renderer import METHODS

    frames = {m: (m, None, None) for m in METHODS} | VARIANTS
    return {name: export(out / name, own or scene, size, rsm_size, meth, settings)
            for name, (meth, settings, own) in frames.items() if not methods or name in methods}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "webgpu_io")
    ap.add_argument("--scene", type=Path, default=DEFAULT_SCENE)
    ap.add_argument("--size", default=f"{DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}")
    ap.add_argument("--rsm-size", type=int, default=DEFAULT_RSM)
    ap.add_argument("--method", action="append",
                    help=f"only these methods or variants (default: all; variants: {', '.join(VARIANTS)})")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "porting.md",
                    help="where to write the porting guide (default scene, sizes and all methods only)")
    ap.add_argument("--serve", action="store_true", help="then serve the page on 127.0.0.1")
    ap.add_argument("--port", type=int, default=8000)
    ap.add_argument("--chromium", action="store_true",
                    help="then run the page in headless Chromium and print its report")
    args = ap.parse_args(argv)
    w, h = (int(s) for s in args.size.split("x"))
    manifests = export_all(args.out, args.scene, (w, h), args.rsm_size, args.method)
    for meth, m in manifests.items():
        print(f"{meth}: exported {len(m['passes'])} passes ({', '.join(p['name'] for p in m['passes'])}) "
              f"to {args.out / meth}")
        for p in m["problems"]:
            print(f"  problem: {p}", file=sys.stderr)
    default = (args.scene.resolve(), (w, h), args.rsm_size) == (DEFAULT_SCENE, DEFAULT_SIZE, DEFAULT_RSM)
    if default and not args.method:
        args.docs.parent.mkdir(parents=True, exist_ok=True)
        args.docs.write_text(porting_doc(manifests))
        print(f"wrote {args.docs}")
    if args.chromium:
        for meth, m in manifests.items():
            report, _, _ = run_page(args.out, manifest=f"/io/{meth}/manifest.json")
            print(f"== {meth}: adapter {report.get('adapter')}, errors {report.get('errors')}")
            for p in report.get("passes", []):
                print(f"  {p['name']:<16} {p['ms'] or 0:8.2f} ms  errors={p['errors']}")
            if report.get("frame"):
                print("  frame errors:", report["frame"]["errors"])
    if args.serve:
        server, results = make_server(args.out, args.port, quiet=False)
        for meth in manifests:
            print(f"open http://127.0.0.1:{server.server_port}/web/index.html?manifest=/io/{meth}/manifest.json")
        print("(Ctrl-C stops)")
        try:
            while True:
                results.done.wait()
                results.done.clear()
                print(json.dumps(results.report.get("summary", {}), indent=1))
        except KeyboardInterrupt:
            server.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
