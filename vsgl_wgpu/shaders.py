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
from pathlib import Path

import numpy as np

WGSL_DIR = Path(__file__).resolve().parent.parent / "wgsl"

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)


def _read(rel: str) -> str:
    path = WGSL_DIR / rel
    if not path.is_file():
        raise FileNotFoundError(f"WGSL file not found: {path}")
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


# --- bind group layouts from the WGSL declarations ----------------------------------------------

_BINDING = re.compile(
    r"@group\((\d+)\)\s*@binding\((\d+)\)\s*var(?:<([^>]*)>)?\s+\w+\s*:\s*([^;]+);")
_ACCESS = {"read": "read-only", "write": "write-only", "read_write": "read-write"}
_SAMPLE = {"f32": "unfilterable-float", "u32": "uint", "i32": "sint"}


def _layout_entry(binding: int, space: str, wgsl_type: str, visibility: int) -> dict:
    entry = {"binding": binding, "visibility": visibility}
    t = wgsl_type.strip()
    if space:
        parts = [p.strip() for p in space.split(",")]
        if parts[0] == "uniform":
            entry["buffer"] = {"type": "uniform"}
        else:
            writable = len(parts) > 1 and parts[1] == "read_write"
            entry["buffer"] = {"type": "storage" if writable else "read-only-storage"}
    elif t.startswith("texture_storage_2d<"):
        fmt, access = (p.strip() for p in t[len("texture_storage_2d<"):-1].split(","))
        entry["storage_texture"] = {"access": _ACCESS[access], "format": fmt,
                                    "view_dimension": "2d"}
    elif t.startswith("texture_2d<"):
        entry["texture"] = {"sample_type": _SAMPLE[t[len("texture_2d<"):-1].strip()],
                            "view_dimension": "2d"}
    elif t == "texture_depth_2d":
        entry["texture"] = {"sample_type": "depth", "view_dimension": "2d"}
    elif t in ("sampler", "sampler_comparison"):
        entry["sampler"] = {"type": "comparison" if t == "sampler_comparison" else "non-filtering"}
    else:
        raise ValueError(f"no bind group layout for a binding of type {t!r}")
    return entry


def bind_group_layout_entries(source: str, visibility: int) -> dict[int, list[dict]]:
    """Per group, the layout entries the WGSL declares: explicit layouts let one bind group
    serve every entry point of a shader, whichever bindings each of them uses (an `auto` layout
    holds only the bindings its entry point touches)."""
    groups: dict[int, list[dict]] = {}
    for g, b, space, t in _BINDING.findall(source):
        groups.setdefault(int(g), []).append(_layout_entry(int(b), space, t, visibility))
    return groups
