"""Present: blit a linear radiance texture of the frame graph into the window's texture
(wgsl/frame/present.wgsl), with exposure and a tone map (clamp, ACES or AgX); the sRGB encoding is the target format's
(bgra8unorm-srgb, the usual canvas format) or the shader's for a plain unorm target, never both.

Not a frame-graph pass: its target is the canvas texture, which changes every frame. Everything
else is built once: the pipeline per target format, and per renderer (`bind`) one bind group per
source image. A source texture the graph did not create with TEXTURE_BINDING (e.g. the total,
which only the composite writes) gets a copy target of the same format, filled by one
texture-to-texture copy in the present encoder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import wgpu

from ..core.shaders import load_shader, struct_layout
from .tonemap import TONEMAPS

SHADER = "frame/present.wgsl"
LAYOUT = struct_layout(SHADER, "Present")
MODE_RADIANCE, MODE_ERROR = 0, 1


@dataclass
class _Source:
    bind_group: wgpu.GPUBindGroup
    size: tuple[int, int]
    copy_from: wgpu.GPUTexture | None  # copied into copy_to before the blit
    copy_to: wgpu.GPUTexture | None


@dataclass(frozen=True)
class ReferenceBinding:
    """A reference image in a storage buffer: `array<vec4<f32>>`, row-major from `offset`."""

    buffer: wgpu.GPUBuffer
    offset: int  # in vec4 elements
    width: int
    height: int


class Presenter:
    def __init__(self, device: wgpu.GPUDevice, target_format: str):
        self.device = device
        self.format = target_format
        self.encode_srgb = not target_format.endswith("-srgb")
        module = device.create_shader_module(label=SHADER, code=load_shader(SHADER))
        self.pipeline = device.create_render_pipeline(
            label="present",
            layout="auto",
            vertex={"module": module, "entry_point": "vs_main", "buffers": []},
            primitive={"topology": "triangle-list", "cull_mode": "none"},
            fragment={"module": module, "entry_point": "fs_main",
                      "targets": [{"format": target_format}]},
        )
        self.uniform = device.create_buffer(
            label="present.params", size=LAYOUT.size,
            usage=wgpu.BufferUsage.UNIFORM | wgpu.BufferUsage.COPY_DST,
        )
        self._bytes = np.zeros(LAYOUT.size, np.uint8)
        self._packed_key = None
        self._dummy_reference = ReferenceBinding(
            device.create_buffer(label="present.no_reference", size=16,
                                 usage=wgpu.BufferUsage.STORAGE), 0, 1, 1)
        self.reference = self._dummy_reference
        self.sources: dict[str, _Source] = {}
        self._textures: dict[str, wgpu.GPUTexture] = {}

    # --- built once per renderer / reference ---------------------------------------------------

    def bind(self, textures: dict[str, wgpu.GPUTexture],
             reference: ReferenceBinding | None = None) -> None:
        """One bind group per named source texture (rgba float, any size)."""
        self._textures = dict(textures)
        self.reference = reference or self._dummy_reference
        layout = self.pipeline.get_bind_group_layout(0)
        self.sources = {}
        for name, tex in self._textures.items():
            copy_from = copy_to = None
            view_tex = tex
            if not tex.usage & wgpu.TextureUsage.TEXTURE_BINDING:
                if not tex.usage & wgpu.TextureUsage.COPY_SRC:
                    raise ValueError(f"present: texture {name} can be neither sampled nor copied")
                copy_from = tex
                copy_to = view_tex = self.device.create_texture(
                    label=f"present.{name}", size=tex.size, format=tex.format,
                    usage=wgpu.TextureUsage.TEXTURE_BINDING | wgpu.TextureUsage.COPY_DST,
                )
            bind_group = self.device.create_bind_group(
                label=f"present.{name}", layout=layout,
                entries=[
                    {"binding": 0, "resource": {"buffer": self.uniform}},
                    {"binding": 1, "resource": view_tex.create_view()},
                    {"binding": 2, "resource": {"buffer": self.reference.buffer}},
                ],
            )
            self.sources[name] = _Source(bind_group, (tex.size[0], tex.size[1]), copy_from, copy_to)
        self._packed_key = None

    def set_reference(self, reference: ReferenceBinding | None) -> None:
        """Rebind with another reference buffer (when the reference is rebuilt, not per frame)."""
        self.bind(self._textures, reference)

    @property
    def has_reference(self) -> bool:
        return self.reference is not self._dummy_reference

    # --- per frame -----------------------------------------------------------------------------

    def _write_params(self, source: _Source, dst_size, exposure, mode, error_gain,
                      tonemap: str) -> None:
        ref = self.reference
        key = (source.size, tuple(dst_size), exposure, mode, error_gain, ref.offset, ref.width,
               ref.height, tonemap)
        if key == self._packed_key:
            return
        LAYOUT.pack({
            "src_size": source.size, "dst_size": tuple(dst_size), "exposure": exposure,
            "error_gain": error_gain, "mode": mode, "encode_srgb": int(self.encode_srgb),
            "ref_offset": ref.offset, "ref_width": ref.width, "ref_height": ref.height,
            "tonemap": TONEMAPS.index(tonemap),
        }, out=self._bytes)
        self.device.queue.write_buffer(self.uniform, 0, self._bytes)
        self._packed_key = key

    def encode(self, encoder: wgpu.GPUCommandEncoder, target: wgpu.GPUTextureView,
               target_size: tuple[int, int], source: str, exposure: float = 1.0,
               mode: int = MODE_RADIANCE, error_gain: float = 4.0, tonemap: str = "clamp") -> None:
        src = self.sources[source]
        if mode == MODE_ERROR and not self.has_reference:
            mode = MODE_RADIANCE
        self._write_params(src, target_size, float(exposure), mode, float(error_gain), tonemap)
        if src.copy_from is not None:
            encoder.copy_texture_to_texture(
                {"texture": src.copy_from}, {"texture": src.copy_to}, src.copy_from.size)
        rp = encoder.begin_render_pass(
            label="present",
            color_attachments=[{"view": target, "load_op": "clear", "store_op": "store",
                                "clear_value": (0, 0, 0, 1)}],
        )
        rp.set_pipeline(self.pipeline)
        rp.set_bind_group(0, self.sources[source].bind_group)
        rp.draw(3)
        rp.end()

    # --- screenshots (not per frame) -----------------------------------------------------------

    def render_to_array(self, size: tuple[int, int], source: str, **kw) -> np.ndarray:
        """What `encode` puts on screen, rendered into an offscreen texture of the same format
        and read back: uint8 (H, W, 3) RGB, row 0 at the top."""
        w, h = size
        tex = self.device.create_texture(
            label="present.screenshot", size=(w, h, 1), format=self.format,
            usage=wgpu.TextureUsage.RENDER_ATTACHMENT | wgpu.TextureUsage.COPY_SRC,
        )
        enc = self.device.create_command_encoder()
        self.encode(enc, tex.create_view(), size, source, **kw)
        row = (w * 4 + 255) // 256 * 256
        buf = self.device.create_buffer(
            size=row * h, usage=wgpu.BufferUsage.MAP_READ | wgpu.BufferUsage.COPY_DST)
        enc.copy_texture_to_buffer(
            {"texture": tex}, {"buffer": buf, "offset": 0, "bytes_per_row": row, "rows_per_image": h},
            (w, h, 1))
        self.device.queue.submit([enc.finish()])
        buf.map_sync(wgpu.MapMode.READ)
        raw = np.frombuffer(buf.read_mapped(), np.uint8).reshape(h, row)[:, : w * 4]
        img = raw.reshape(h, w, 4).copy()
        buf.unmap()
        buf.destroy()
        tex.destroy()
        if self.format.startswith("bgra"):
            img = img[..., [2, 1, 0, 3]]
        return np.ascontiguousarray(img[..., :3])
