"""Albedo (base colour) textures: sRGB 8-bit images with their mip chains, packed into one
storage buffer that the raster passes and the reference sample by hand (wgsl/common/texture.wgsl).

Why a storage buffer and not `texture_2d_array` + sampler: WebGPU's default limits allow 16
sampled textures per stage (one texture per material would cap scenes at 16 textured
materials), and an array needs one size for every layer (resampling each texture to a common
square, and at most 256 layers). One `array<u32>` binding holds any number of textures of any
size up to the 128 MiB storage-binding limit, needs no sampler binding, and the same WGSL
filter runs in the fragment passes (trilinear, level from the UV derivatives) and the reference's
compute shader (bilinear, level 0, like Mitsuba's `bitmap`). The cost is eight texel loads
and the sRGB decode per filtered sample in the shader.

Layout of one texture in the buffer (words from `offset`): level 0 (W×H texels, row 0 is v = 0,
the image's top row), then level 1 (max(W/2, 1) × max(H/2, 1)), ... down to 1×1; a texel is
RGBA8 sRGB packed as `unpack4x8unorm` reads it (R in the low byte). Mips are box-filtered in
linear light, then re-encoded. Wrap mode: repeat.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAX_SIDE = 4096  # larger images are downscaled on load (a 4096² mip chain is 85 MiB of texels)
MAX_BUFFER_BYTES = 134217728  # WebGPU's default max-storage-buffer-binding-size


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _linear_to_srgb8(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0.0, 1.0)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.round(s * 255).astype(np.uint8)


def _downsample(lin: np.ndarray, w: int, h: int) -> np.ndarray:
    """Box filter of a linear (H, W, 3) image to (h, w, 3) (PIL's BOX weights partial texels
    exactly, so odd sizes average correctly)."""
    from PIL import Image

    return np.stack([np.asarray(Image.fromarray(lin[..., c].astype(np.float32), "F")
                                .resize((w, h), Image.Resampling.BOX)) for c in range(3)], -1)


@dataclass(eq=False)
class AlbedoTexture:
    """One base-colour image: `levels[k]` is mip level k as uint8 sRGB (h, w, 3)."""

    name: str
    levels: list[np.ndarray] = field(repr=False)

    @property
    def size(self) -> tuple[int, int]:
        h, w = self.levels[0].shape[:2]
        return w, h

    def linear(self, level: int = 0) -> np.ndarray:
        """Level `level` as linear float32 (h, w, 3): what the GPU filters."""
        return srgb_to_linear(self.levels[level] / 255.0).astype(np.float32)

    @classmethod
    def from_srgb8(cls, name: str, image: np.ndarray) -> "AlbedoTexture":
        img = np.asarray(image)
        if img.ndim == 2:
            img = np.repeat(img[..., None], 3, -1)
        img = np.ascontiguousarray(img[..., :3], np.uint8)  # alpha ignored: surfaces are opaque
        h, w = img.shape[:2]
        if max(w, h) > MAX_SIDE:
            k = MAX_SIDE / max(w, h)
            w, h = max(1, round(w * k)), max(1, round(h * k))
            img = _linear_to_srgb8(_downsample(srgb_to_linear(img / 255.0), w, h))
        levels = [img]
        lin = srgb_to_linear(img / 255.0)
        while w > 1 or h > 1:
            w, h = max(1, w // 2), max(1, h // 2)
            lin = _downsample(lin, w, h)
            levels.append(_linear_to_srgb8(lin))
        return cls(name, levels)

    @classmethod
    def from_pil(cls, name: str, image) -> "AlbedoTexture":
        return cls.from_srgb8(name, np.asarray(image.convert("RGB")))

    @classmethod
    def from_file(cls, path: Path) -> "AlbedoTexture":
        from PIL import Image

        with Image.open(path) as im:
            return cls.from_pil(str(path), im)

    def words(self) -> np.ndarray:
        """Every level, packed RGBA8 (alpha 255) into uint32, level 0 first."""
        out = []
        for lv in self.levels:
            rgba = np.concatenate([lv, np.full(lv.shape[:2] + (1,), 255, np.uint8)], -1)
            out.append(np.ascontiguousarray(rgba).view(np.uint32).reshape(-1))
        return np.concatenate(out)


def pack_textures(textures: list[AlbedoTexture]) -> tuple[np.ndarray, list[int]]:
    """(uint32 words of all textures, each texture's first word)."""
    offsets, chunks, n = [], [], 0
    for t in textures:
        w = t.words()
        offsets.append(n)
        chunks.append(w)
        n += len(w)
    if 4 * n > MAX_BUFFER_BYTES:
        raise ValueError(f"albedo textures need {4 * n / 2**20:.0f} MiB, over WebGPU's default "
                         f"{MAX_BUFFER_BYTES / 2**20:.0f} MiB storage binding: use smaller images")
    words = np.concatenate(chunks) if chunks else np.zeros(0, np.uint32)
    return words.astype(np.uint32), offsets


def sample_bilinear(tex: AlbedoTexture, uv: np.ndarray) -> np.ndarray:
    """Level-0 bilinear lookup with repeat wrap, (N, 2) uv → (N, 3) linear: the reference's and
    Mitsuba's filter, in numpy (tests)."""
    lin = tex.linear(0).astype(np.float64)
    h, w = lin.shape[:2]
    st = np.asarray(uv, np.float64) * [w, h] - 0.5
    i0 = np.floor(st).astype(np.int64)
    f = st - i0
    x0, y0 = i0[:, 0] % w, i0[:, 1] % h
    x1, y1 = (x0 + 1) % w, (y0 + 1) % h
    fx, fy = f[:, :1], f[:, 1:]
    top = lin[y0, x0] * (1 - fx) + lin[y0, x1] * fx
    bot = lin[y1, x0] * (1 - fx) + lin[y1, x1] * fx
    return top * (1 - fy) + bot * fy
