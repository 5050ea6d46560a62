"""WGSL sources: the one include mechanism, and uniform layouts read from the WGSL structs.

Include: a line `#include "common/spot.wgsl"` (path relative to `wgsl/`) is replaced by that
file, each file at most once per shader. WGSL has no preprocessor, so the same resolution must be
done by any port (the browser harness does it the same way: plain text substitution).

Uniform layouts: the WGSL struct is the single source of truth; `StructLayout.from_wgsl` computes
its byte offsets with the WGSL alignment rules so Python packs by field name and cannot drift.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .data import shipped

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)


def _read(rel: str) -> str:
    path = shipped("wgsl").joinpath(rel)
    if not path.is_file():
        raise FileNotFoundError(f"WGSL file not found: {rel} (in the package vsgl_wgpu.wgsl)")
    return path.read_text()


def resolve_includes(rel: str, _seen: set[str] | None = None) -> str:
    seen = set() if _seen is None else _seen
    if rel in seen:
        return ""
    seen.add(rel)
    text = _read(rel)
    return _INCLUDE.sub(lambda m: resolve_includes(m.group(1), seen), text)


@lru_cache(maxsize=None)
def load_shader(rel: str) -> str:
    """The WGSL of one pass, includes resolved."""
    return resolve_includes(rel)


# --- uniform struct layout (WGSL spec, "Alignment and Size") -----------------------------------

_SCALARS = {"f32": "f4", "u32": "u4", "i32": "i4"}
_TYPE = re.compile(r"^(vec([234])<(f32|u32|i32)>|mat4x4<f32>|f32|u32|i32)$")


def _align_size(wgsl_type: str) -> tuple[int, int, str, tuple[int, ...]]:
    m = _TYPE.match(wgsl_type)
    if not m:
        raise ValueError(f"unsupported uniform field type {wgsl_type!r}")
    if wgsl_type in _SCALARS:
        return 4, 4, _SCALARS[wgsl_type], ()
    if wgsl_type == "mat4x4<f32>":
        return 16, 64, "f4", (4, 4)
    n = int(m.group(2))
    return (8 if n == 2 else 16), 4 * n, _SCALARS[m.group(3)], (n,)


@dataclass(frozen=True)
class StructLayout:
    name: str
    fields: tuple[tuple[str, str, int, tuple[int, ...]], ...]  # name, dtype, offset, shape
    size: int

    @classmethod
    def from_wgsl(cls, source: str, struct: str) -> "StructLayout":
        m = re.search(r"struct\s+" + struct + r"\s*\{([^}]*)\}", source)
        if not m:
            raise ValueError(f"struct {struct} not found")
        body = re.sub(r"//[^\n]*", "", m.group(1))
        offset, max_align, fields = 0, 4, []
        for decl in filter(None, (d.strip() for d in body.split(","))):
            fname, ftype = (s.strip() for s in decl.split(":"))
            align, size, dtype, shape = _align_size(ftype)
            offset = (offset + align - 1) // align * align
            fields.append((fname, dtype, offset, shape))
            offset += size
            max_align = max(max_align, align)
        size = (offset + max_align - 1) // max_align * max_align
        return cls(struct, tuple(fields), size)

    def offset(self, name: str) -> int:
        for fname, _, offset, _ in self.fields:
            if fname == name:
                return offset
        raise KeyError(f"{self.name} has no field {name}")

    def pack(self, values: dict, out: np.ndarray | None = None) -> np.ndarray:
        """Pack `values` (every field, by name) into a uint8 array of `size` bytes."""
        names = {f[0] for f in self.fields}
        unknown = set(values) - names
        missing = names - set(values)
        if unknown or missing:
            raise KeyError(f"{self.name}: unknown {sorted(unknown)}, missing {sorted(missing)}")
        buf = np.zeros(self.size, np.uint8) if out is None else out
        for fname, dtype, offset, shape in self.fields:
            arr = np.asarray(values[fname], dtype=dtype)
            if arr.shape != shape:
                raise ValueError(f"{self.name}.{fname}: shape {arr.shape}, expected {shape}")
            if shape == (4, 4):  # WGSL matrices are column-major
                arr = arr.T
            raw = np.ascontiguousarray(arr).view(np.uint8).ravel()
            buf[offset : offset + raw.size] = raw
        return buf


@lru_cache(maxsize=None)
def struct_layout(rel: str, struct: str) -> StructLayout:
    return StructLayout.from_wgsl(load_shader(rel), struct)


# --- bindings: what a shader declares and what an entry point uses -----------------------------

_BINDING = re.compile(
    r"@group\((\d+)\)\s*@binding\((\d+)\)\s*var(?:<([^>]*)>)?\s+(\w+)\s*:\s*([^;]+);")
_ACCESS = {"read": "read-only", "write": "write-only", "read_write": "read-write"}
_SAMPLE = {"f32": "unfilterable-float", "u32": "uint", "i32": "sint"}


@dataclass(frozen=True)
class BindingDecl:
    """One `@group(g) @binding(b) var<space> name: type;` of a shader."""

    name: str
    group: int
    binding: int
    space: str  # "uniform", "storage, read", "storage, read_write" or "" (textures, samplers)
    type: str

    @property
    def kind(self) -> str:
        """uniform, storage, texture, depth_texture, storage_texture or sampler."""
        if self.space:
            return "uniform" if self.space.startswith("uniform") else "storage"
        if self.type.startswith("texture_storage_2d<"):
            return "storage_texture"
        if self.type == "texture_depth_2d":
            return "depth_texture"
        if self.type.startswith("texture_2d<"):
            return "texture"
        if self.type in ("sampler", "sampler_comparison"):
            return "sampler"
        raise ValueError(f"binding {self.name}: unsupported type {self.type!r}")

    @property
    def writes(self) -> bool:
        """Whether the shader may write through this binding."""
        if self.kind == "storage":
            return self.space.replace(" ", "").endswith(",read_write")
        return self.kind == "storage_texture"

    @property
    def format(self) -> str | None:
        """A storage texture's texel format."""
        if self.kind != "storage_texture":
            return None
        return self.type[len("texture_storage_2d<"):-1].split(",")[0].strip()

    @property
    def sample_type(self) -> str | None:
        if self.kind == "texture":
            return _SAMPLE[self.type[len("texture_2d<"):-1].strip()]
        return "depth" if self.kind == "depth_texture" else None

    def layout_entry(self, visibility: int) -> dict:
        entry = {"binding": self.binding, "visibility": visibility}
        kind = self.kind
        if kind == "uniform":
            entry["buffer"] = {"type": "uniform"}
        elif kind == "storage":
            entry["buffer"] = {"type": "storage" if self.writes else "read-only-storage"}
        elif kind == "storage_texture":
            access = self.type[:-1].split(",")[1].strip()
            entry["storage_texture"] = {"access": _ACCESS[access], "format": self.format,
                                        "view_dimension": "2d"}
        elif kind in ("texture", "depth_texture"):
            entry["texture"] = {"sample_type": self.sample_type, "view_dimension": "2d"}
        else:
            entry["sampler"] = {"type": "comparison" if self.type == "sampler_comparison"
                                else "non-filtering"}
        return entry


def declarations(source: str) -> dict[str, BindingDecl]:
    """Every binding the WGSL declares, by variable name."""
    return {name: BindingDecl(name, int(g), int(b), space.strip(), t.strip())
            for g, b, space, name, t in _BINDING.findall(_strip_comments(source))}


_FN = re.compile(r"\bfn\s+(\w+)\s*\(")
_IDENT = re.compile(r"\b[A-Za-z_]\w*\b")


def _strip_comments(source: str) -> str:
    return re.sub(r"//[^\n]*", "", source)


def _function_bodies(source: str) -> dict[str, str]:
    """Each function's text from its name to its closing brace (signature included, so that
    parameter types count as uses)."""
    bodies = {}
    for m in _FN.finditer(source):
        depth, i = 0, source.index("{", m.end())
        for j in range(i, len(source)):
            depth += {"{": 1, "}": -1}.get(source[j], 0)
            if depth == 0:
                bodies[m.group(1)] = source[m.start():j + 1]
                break
    return bodies


def used_bindings(source: str, entry_points: tuple[str, ...]) -> set[str]:
    """The bindings that the entry points reach: through their own bodies and every function
    they call, transitively. A pass binds exactly these, so a pass never declares a resource
    that its entry point does not touch."""
    code = _strip_comments(source)
    bodies = _function_bodies(code)
    missing = [e for e in entry_points if e not in bodies]
    if missing:
        raise ValueError(f"entry point(s) {missing} not found")
    seen, todo, names = set(), list(entry_points), set()
    while todo:
        fn = todo.pop()
        if fn in seen:
            continue
        seen.add(fn)
        idents = set(_IDENT.findall(bodies[fn]))
        names |= idents
        todo += [i for i in idents if i in bodies and i not in seen]
    return names & set(declarations(code))
