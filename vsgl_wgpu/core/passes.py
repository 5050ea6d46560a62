"""The two shapes of pass in the frame, a raster of the scene's triangles into attachments and a
compute dispatch, and the one way both bind resources: by the WGSL variable names.

A pass gives `bindings={"gbuffer_normal": gbuffer.normal, "params": params, ...}`. Building it
checks them against the shader (`shaders.declarations`, `shaders.used_bindings`): every binding
that its entry points reach is given exactly once, none is unknown or unused, and each value's
kind, format and access match the declaration. Layouts are explicit and hold exactly the
bindings the entry points use, so one shader file can hold several entry points that each use
part of its bindings. Whether a handle is read or written follows from its declaration
(`texture_2d` read, `texture_storage_2d` written, `var<storage, read_write>` written)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import wgpu

from ..scene.gpu_scene import SHADING_LAYOUT, VERTEX_LAYOUT, GpuScene
from .graph import Buffer, FrameGraph, Handle, Pass, Texture
from .shaders import BindingDecl, declarations, load_shader, used_bindings

WORKGROUP = 8  # 8×8 = 64 invocations, well inside WebGPU's 256

_DEPTH_FORMATS = ("depth32float", "depth24plus", "depth16unorm")
_SAMPLE_TYPE = {"rgba32float": "unfilterable-float", "rgba16float": "unfilterable-float",
                "rgba8unorm": "unfilterable-float", "r32float": "unfilterable-float",
                "r32uint": "uint"}


class BindingError(ValueError):
    """A pass's bindings do not match its shader; names the pass, the shader and the binding."""


@dataclass(frozen=True)
class BufferRange:
    """Part of a buffer bound to one binding (e.g. one record of a table per dispatch)."""

    buffer: Buffer | wgpu.GPUBuffer
    offset: int
    size: int


Bindable = Handle | wgpu.GPUBuffer | BufferRange


@dataclass
class ShaderBindings:
    """A pass's bindings, checked against its shader once, at construction."""

    pass_name: str
    shader: str
    entry_points: tuple[str, ...]
    values: dict[str, Bindable]
    decls: dict[str, BindingDecl] = field(init=False)
    reads: tuple[Handle, ...] = field(init=False)
    writes: tuple[Handle, ...] = field(init=False)

    def __post_init__(self) -> None:
        code = load_shader(self.shader)
        declared = declarations(code)
        used = used_bindings(code, self.entry_points)
        given = set(self.values)
        where = f"pass {self.pass_name} ({self.shader}, {'/'.join(self.entry_points)})"
        if unknown := sorted(given - set(declared)):
            raise BindingError(f"{where}: unknown binding(s) {unknown}; the shader declares "
                               f"{sorted(declared)}")
        if missing := sorted(used - given):
            raise BindingError(f"{where}: binding(s) {missing} not given")
        if unused := sorted(given - used):
            raise BindingError(f"{where}: binding(s) {unused} given but not used by the entry "
                               "point(s)")
        self.decls = {n: declared[n] for n in sorted(used, key=lambda n: (declared[n].group,
                                                                         declared[n].binding))}
        reads, writes = [], []
        for name, decl in self.decls.items():
            handle = self._check(where, decl, self.values[name])
            if handle is not None:
                (writes if decl.writes else reads).append(handle)
        self.reads, self.writes = tuple(reads), tuple(writes)

    @staticmethod
    def _check(where: str, decl: BindingDecl, value) -> Handle | None:
        """The graph handle behind `value` (None for a buffer the graph does not own), after
        checking that it fits the declaration."""
        def fail(what: str) -> BindingError:
            return BindingError(f"{where}: binding {decl.name!r} ({decl.type}"
                                f"{', ' + decl.space if decl.space else ''}): {what}")

        kind = decl.kind
        if kind in ("texture", "depth_texture", "storage_texture"):
            if not isinstance(value, Texture):
                raise fail(f"needs a texture, got {type(value).__name__}")
            if kind == "storage_texture" and value.format != decl.format:
                raise fail(f"the shader writes {decl.format}, {value.name} is {value.format}")
            if kind == "depth_texture" and value.format not in _DEPTH_FORMATS:
                raise fail(f"needs a depth texture, {value.name} is {value.format}")
            if kind == "texture" and _SAMPLE_TYPE.get(value.format) != decl.sample_type:
                raise fail(f"samples {decl.sample_type}, {value.name} is {value.format}")
            return value
        if kind == "sampler":
            raise fail("samplers are not bound through the graph")
        inner = value.buffer if isinstance(value, BufferRange) else value
        if isinstance(inner, Texture):
            raise fail(f"needs a buffer, got the texture {inner.name}")
        if kind == "uniform":
            if not (isinstance(inner, wgpu.GPUBuffer) and inner.usage & wgpu.BufferUsage.UNIFORM):
                raise fail("needs a uniform buffer")
            return None
        if isinstance(inner, Buffer):
            return inner
        if not (isinstance(inner, wgpu.GPUBuffer) and inner.usage & wgpu.BufferUsage.STORAGE):
            raise fail(f"needs a storage buffer, got {type(inner).__name__}")
        if decl.writes:
            raise fail(f"the shader writes it, but {inner.label or 'the buffer'} is a constant "
                       "input (give a graph buffer)")
        return None

    def register(self, graph: FrameGraph) -> None:
        """Tell the graph which texture usages these bindings need."""
        for name, decl in self.decls.items():
            value = self.values[name]
            if decl.kind == "storage_texture":
                graph.use(value, wgpu.TextureUsage.STORAGE_BINDING)
            elif decl.kind in ("texture", "depth_texture"):
                graph.use(value, wgpu.TextureUsage.TEXTURE_BINDING)

    def layouts(self, device, visibility: int) -> list[wgpu.GPUBindGroupLayout]:
        groups = max((d.group for d in self.decls.values()), default=0) + 1
        return [device.create_bind_group_layout(
                    label=f"{self.pass_name}.{g}",
                    entries=[d.layout_entry(visibility) for d in self.decls.values()
                             if d.group == g])
                for g in range(groups)]

    def bind_groups(self, graph: FrameGraph, layouts, values: dict[str, Bindable] | None = None
                    ) -> list[wgpu.GPUBindGroup]:
        """One bind group per layout; `values` overrides some bindings (same kinds), e.g. a
        per-dispatch BufferRange."""
        values = {**self.values, **(values or {})}
        return [graph.device.create_bind_group(
                    label=f"{self.pass_name}.{g}", layout=layout,
                    entries=[{"binding": d.binding, "resource": _resource(graph, values[n])}
                             for n, d in self.decls.items() if d.group == g])
                for g, layout in enumerate(layouts)]


def _resource(graph: FrameGraph, value: Bindable):
    if isinstance(value, Texture):
        return graph.view(value)
    if isinstance(value, BufferRange):
        buf = graph.gpu_buffer(value.buffer) if isinstance(value.buffer, Buffer) else value.buffer
        return {"buffer": buf, "offset": value.offset, "size": value.size}
    if isinstance(value, Buffer):
        return {"buffer": graph.gpu_buffer(value)}
    return {"buffer": value}


def cached_pipeline(graph: FrameGraph, key: tuple, make):
    """(layouts, pipeline) for `key` from the device's cache, made once by `make()`. The key
    holds what fixes them: the shader, its entry point, the bindings used (their declarations
    follow from the shader) and, for a raster, the target formats."""
    cache = graph.gpu.pipelines
    if key not in cache:
        cache[key] = make()
    return cache[key]


def compute_pipeline(graph: FrameGraph, label: str, bindings: ShaderBindings, entry_point: str):
    """(layouts, pipeline) of one entry point of `bindings.shader`, from the device's cache."""
    device = graph.device

    def make():
        module = device.create_shader_module(label=bindings.shader,
                                             code=load_shader(bindings.shader))
        layouts = bindings.layouts(device, wgpu.ShaderStage.COMPUTE)
        return layouts, device.create_compute_pipeline(
            label=label,
            layout=device.create_pipeline_layout(bind_group_layouts=layouts),
            compute={"module": module, "entry_point": entry_point},
        )

    return cached_pipeline(
        graph, ("compute", bindings.shader, entry_point, tuple(bindings.decls)), make)


def add_compute(graph: FrameGraph, name: str, shader: str, bindings: dict[str, Bindable], *,
                entry_point: str = "main", size: tuple[int, int] | None = None,
                block: tuple[int, int] = (1, 1), invocations: int | None = None,
                workgroups: tuple[int, int, int] | None = None, indirect: Buffer | None = None,
                clear: tuple[Buffer, ...] = ()) -> "ComputePass":
    """Add one compute dispatch to the graph. Exactly one of: `size` (8×8 workgroups over a
    2D extent, one invocation per `block` of texels), `invocations` (1D, workgroups of 64),
    `workgroups` (the counts outright) or `indirect` (counts a previous pass wrote into that
    buffer, at byte 4). `clear` buffers are zeroed before the dispatch."""
    dispatch = [d is not None for d in (size, invocations, workgroups, indirect)]
    if sum(dispatch) != 1:
        raise ValueError(f"{name}: give exactly one of size, invocations, workgroups, indirect")
    if size is not None:
        bx, by = WORKGROUP * block[0], WORKGROUP * block[1]
        workgroups = (-(-size[0] // bx), -(-size[1] // by), 1)
    elif invocations is not None:
        workgroups = (-(-invocations // 64), 1, 1)
    p = ComputePass(name, ShaderBindings(name, shader, (entry_point,), bindings), entry_point,
                    workgroups, indirect, clear, block)
    p.bindings.register(graph)
    graph.add(p)
    return p


@dataclass(eq=False)
class ComputePass(Pass):
    name: str
    bindings: ShaderBindings
    entry_point: str
    workgroups: tuple[int, int, int] | None
    indirect: Buffer | None
    clear: tuple[Buffer, ...]
    block: tuple[int, int] = (1, 1)  # texels per invocation (documented in docs/porting.md)
    kind: ClassVar[str] = "compute"

    def __post_init__(self) -> None:
        self.shader = self.bindings.shader
        # the dispatch arguments are read by this pass; cleared buffers are written
        self.reads = self.bindings.reads + ((self.indirect,) if self.indirect else ())
        self.writes = self.bindings.writes + tuple(b for b in self.clear
                                                   if b not in self.bindings.writes)

    def build(self, graph: FrameGraph) -> None:
        device = graph.device
        layouts, self.pipeline = compute_pipeline(graph, self.name, self.bindings,
                                                  self.entry_point)
        self.groups = self.bindings.bind_groups(graph, layouts)
        self.clear_buffers = [graph.gpu_buffer(b) for b in self.clear]
        self.indirect_buffer = graph.gpu_buffer(self.indirect) if self.indirect else None
        limit = device.limits["max-compute-workgroups-per-dimension"]
        if self.workgroups and max(self.workgroups) > limit:
            raise ValueError(f"{self.name}: {self.workgroups} workgroups exceed the device's "
                             f"limit of {limit} per dimension")

    def encode(self, encoder, timestamp_writes) -> None:
        for buf in self.clear_buffers:
            encoder.clear_buffer(buf)
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        cp = encoder.begin_compute_pass(label=self.name, **kw)
        cp.set_pipeline(self.pipeline)
        for i, group in enumerate(self.groups):
            cp.set_bind_group(i, group)
        if self.indirect_buffer is not None:
            cp.dispatch_workgroups_indirect(self.indirect_buffer, 4)
        else:
            cp.dispatch_workgroups(*self.workgroups)
        cp.end()


def add_scene_raster(graph: FrameGraph, name: str, shader: str, scene: GpuScene,
                     bindings: dict[str, Bindable], targets: tuple[Texture, ...],
                     depth: Texture, clear: tuple[float, float, float, float] = (0, 0, 0, 0),
                     constants: dict[str, float] | None = None) -> "SceneRasterPass":
    """Add a raster of the scene's triangles into colour `targets` (cleared to `clear`) and a
    `depth` target; `constants` are the fragment shader's pipeline-overridable constants."""
    if depth.format not in _DEPTH_FORMATS:
        raise BindingError(f"pass {name}: the depth target {depth.name} is {depth.format}")
    p = SceneRasterPass(name, ShaderBindings(name, shader, ("vs_main", "fs_main"), bindings),
                        scene, targets, depth, clear, dict(constants or {}))
    p.bindings.register(graph)
    for t in (*targets, depth):
        graph.use(t, wgpu.TextureUsage.RENDER_ATTACHMENT)
    graph.add(p)
    return p


@dataclass(eq=False)
class SceneRasterPass(Pass):
    name: str
    bindings: ShaderBindings
    scene: GpuScene
    targets: tuple[Texture, ...]
    depth: Texture
    clear: tuple[float, float, float, float]
    constants: dict[str, float] = field(default_factory=dict)
    kind: ClassVar[str] = "render"

    def __post_init__(self) -> None:
        self.shader = self.bindings.shader
        self.reads = self.bindings.reads
        self.writes = (*self.targets, self.depth)

    def build(self, graph: FrameGraph) -> None:
        device = graph.device
        key = ("render", self.shader, tuple(self.bindings.decls),
               tuple(t.format for t in self.targets), self.depth.format,
               tuple(sorted(self.constants.items())))
        layouts, self.pipeline = cached_pipeline(graph, key, lambda: self._make_pipeline(device))
        self.groups = self.bindings.bind_groups(graph, layouts)
        self._describe(graph)

    def _make_pipeline(self, device):
        module = device.create_shader_module(label=self.shader, code=load_shader(self.shader))
        layouts = self.bindings.layouts(
            device, wgpu.ShaderStage.VERTEX | wgpu.ShaderStage.FRAGMENT)
        return layouts, device.create_render_pipeline(
            label=self.name,
            layout=device.create_pipeline_layout(bind_group_layouts=layouts),
            # geometry (also ISM's storage input) and the shading attributes (smooth normals,
            # UVs) in two buffers: scene/gpu_scene.py
            vertex={"module": module, "entry_point": "vs_main",
                    "buffers": [VERTEX_LAYOUT, SHADING_LAYOUT]},
            primitive={"topology": "triangle-list", "cull_mode": "none"},  # two-sided surfaces
            depth_stencil={
                "format": self.depth.format,
                "depth_write_enabled": True,
                "depth_compare": "less",
            },
            fragment={
                "module": module,
                "entry_point": "fs_main",
                "targets": [{"format": t.format} for t in self.targets],
                **({"constants": self.constants} if self.constants else {}),
            },
        )

    def _describe(self, graph: FrameGraph) -> None:
        """The pass descriptor, built once: a frame only adds its timestamp writes."""
        self.descriptor = {
            "label": self.name,
            "color_attachments": [
                {"view": graph.view(t), "load_op": "clear", "store_op": "store",
                 "clear_value": self.clear}
                for t in self.targets
            ],
            "depth_stencil_attachment": {
                "view": graph.view(self.depth),
                "depth_load_op": "clear",
                "depth_store_op": "store",
                "depth_clear_value": 1.0,
            },
        }

    def encode(self, encoder, timestamp_writes) -> None:
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        rp = encoder.begin_render_pass(**self.descriptor, **kw)
        rp.set_pipeline(self.pipeline)
        for i, group in enumerate(self.groups):
            rp.set_bind_group(i, group)
        rp.set_vertex_buffer(0, self.scene.vertices)
        rp.set_vertex_buffer(1, self.scene.shading)
        rp.draw(self.scene.vertex_count)
        rp.end()
