"""A frame's commands, recorded once and replayed every frame through wgpu-native's C calls.

Why: wgpu-py rebuilds every command's C structs from Python dicts, wraps each call in its error
capture and makes a Python object per pass encoder. On the 2-core lavapipe machine (wgpu-py
0.32) a compute pass cost 26 µs of Python through it and a render pass 93 µs, against 4 and 9 µs
for the same C calls with their arguments converted once; ISM's 15 passes took 0.95 ms to
encode, VSGL's 10 0.85 ms (issue #17). So passes keep encoding through wgpu-py's API
(`Pass.encode`), once: the graph hands them a `Recorder`, which takes the commands they use and
stores each as its C function with its arguments converted; `Commands.replay` issues them into a
frame's command encoder.

`merge`: consecutive compute passes without timestamp writes become one compute pass (a
dispatch sees the previous dispatch's writes inside a pass as across passes: each dispatch is
its own usage scope in WebGPU); wgpu-native's `finish` cost 14 µs per compute pass on lavapipe,
about half of it per pass rather than per dispatch. State a pass sets twice in a row (the same
pipeline, the same bind group at an index) is issued once.

Errors: the replayed calls skip wgpu-py's error capture; wgpu-native validates a command
encoder's commands when it is finished, and `finish` goes through wgpu-py, which raises: a wrong
command fails in the graph's first frame, with wgpu's message. The C functions and the
`_internal` handles are wgpu-py 0.32's (pyproject pins wgpu < 0.33).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import wgpu
from wgpu.backends.wgpu_native import ffi, lib
from wgpu.backends.wgpu_native._api import (
    new_array,
    new_struct,
    new_struct_p,
    to_c_string_view,
)


@dataclass(eq=False)
class _Pass:
    """One compute or render pass: its descriptor and the (C function, arguments) it issues."""

    render: bool
    descriptor: object  # cffi WGPUComputePassDescriptor * / WGPURenderPassDescriptor *
    merge: bool  # a following compute pass may join it (keeping this one's label)
    calls: list[tuple] = field(default_factory=list)
    state: dict = field(default_factory=dict)  # what is set: "pipeline", bind group indices


class Commands:
    """The recorded frame: `replay(encoder)` issues it into a wgpu-py command encoder."""

    def __init__(self, steps: list, keep: list):
        self._steps = steps  # (fn, args) on the encoder, or (begin, descriptor, calls, end, release)
        self._keep = keep  # the wgpu-py objects whose handles the calls hold

    @property
    def pass_count(self) -> int:
        """The compute and render passes one replay begins."""
        return sum(len(s) == 5 for s in self._steps)

    def replay(self, encoder: wgpu.GPUCommandEncoder) -> None:
        e = encoder._internal
        for step in self._steps:
            if len(step) == 2:
                step[0](e, *step[1])
                continue
            begin, descriptor, calls, end, release = step
            p = begin(e, descriptor)
            for fn, args in calls:
                fn(p, *args)
            end(p)
            release(p)


class Recorder:
    """Takes the commands the graph's passes issue (the part of GPUCommandEncoder and its pass
    encoders that they use); `commands()` is the recording."""

    def __init__(self, merge: bool):
        self._merge = merge
        self._steps: list = []  # _Pass, or (fn, args) on the encoder
        self._keep: list = []

    def _encoder_call(self, fn, *args) -> None:
        self._steps.append((fn, args))

    def _timestamps(self, writes: dict | None):
        if writes is None:
            return ffi.NULL
        self._keep.append(writes["query_set"])
        return new_struct_p(
            "WGPUPassTimestampWrites *", querySet=writes["query_set"]._internal,
            beginningOfPassWriteIndex=writes.get("beginning_of_pass_write_index",
                                                 lib.WGPU_QUERY_SET_INDEX_UNDEFINED),
            endOfPassWriteIndex=writes.get("end_of_pass_write_index",
                                           lib.WGPU_QUERY_SET_INDEX_UNDEFINED))

    # --- GPUCommandEncoder -------------------------------------------------------------------

    def begin_compute_pass(self, *, label: str = "", timestamp_writes: dict | None = None
                           ) -> _PassRecorder:
        last = self._steps[-1] if self._steps else None
        if (self._merge and timestamp_writes is None and isinstance(last, _Pass)
                and not last.render and last.merge):
            return _PassRecorder(self, last)
        p = _Pass(False, new_struct_p("WGPUComputePassDescriptor *",
                                      label=to_c_string_view(label),
                                      timestampWrites=self._timestamps(timestamp_writes)),
                  self._merge and timestamp_writes is None)
        self._steps.append(p)
        return _PassRecorder(self, p)

    def begin_render_pass(self, *, label: str = "", color_attachments,
                          depth_stencil_attachment: dict | None = None,
                          timestamp_writes: dict | None = None) -> _PassRecorder:
        colors = [self._color_attachment(a) for a in color_attachments]
        depth = ffi.NULL
        if depth_stencil_attachment is not None:
            d = depth_stencil_attachment
            self._keep.append(d["view"])
            depth = new_struct_p(
                "WGPURenderPassDepthStencilAttachment *", view=d["view"]._internal,
                depthLoadOp=d["depth_load_op"], depthStoreOp=d["depth_store_op"],
                depthClearValue=float(d.get("depth_clear_value", 0.0)), depthReadOnly=False,
                stencilLoadOp=0, stencilStoreOp=0, stencilClearValue=0, stencilReadOnly=False)
        p = _Pass(True, new_struct_p(
            "WGPURenderPassDescriptor *", label=to_c_string_view(label),
            colorAttachments=new_array("WGPURenderPassColorAttachment[]", colors),
            colorAttachmentCount=len(colors), depthStencilAttachment=depth,
            timestampWrites=self._timestamps(timestamp_writes), occlusionQuerySet=ffi.NULL),
            False)
        self._steps.append(p)
        return _PassRecorder(self, p)

    def _color_attachment(self, a: dict):
        self._keep.append(a["view"])
        r, g, b, alpha = a.get("clear_value", (0, 0, 0, 0))
        return new_struct(
            "WGPURenderPassColorAttachment", view=a["view"]._internal, resolveTarget=ffi.NULL,
            loadOp=a["load_op"], storeOp=a["store_op"],
            clearValue=new_struct("WGPUColor", r=r, g=g, b=b, a=alpha),
            depthSlice=lib.WGPU_DEPTH_SLICE_UNDEFINED)

    def clear_buffer(self, buffer: wgpu.GPUBuffer, offset: int = 0, size: int | None = None
                     ) -> None:
        self._keep.append(buffer)
        self._encoder_call(lib.wgpuCommandEncoderClearBuffer, buffer._internal, int(offset),
                           lib.WGPU_WHOLE_SIZE if size is None else int(size))

    def copy_buffer_to_buffer(self, source: wgpu.GPUBuffer, source_offset: int,
                              destination: wgpu.GPUBuffer, destination_offset: int,
                              size: int) -> None:
        self._keep += [source, destination]
        self._encoder_call(lib.wgpuCommandEncoderCopyBufferToBuffer, source._internal,
                           int(source_offset), destination._internal, int(destination_offset),
                           int(size))

    def resolve_query_set(self, query_set: wgpu.GPUQuerySet, first_query: int, query_count: int,
                          destination: wgpu.GPUBuffer, destination_offset: int) -> None:
        self._keep += [query_set, destination]
        self._encoder_call(lib.wgpuCommandEncoderResolveQuerySet, query_set._internal,
                           int(first_query), int(query_count), destination._internal,
                           int(destination_offset))

    def commands(self) -> Commands:
        steps = []
        for s in self._steps:
            if not isinstance(s, _Pass):
                steps.append(s)
            elif s.render:
                steps.append((lib.wgpuCommandEncoderBeginRenderPass, s.descriptor, s.calls,
                              lib.wgpuRenderPassEncoderEnd, lib.wgpuRenderPassEncoderRelease))
            else:
                steps.append((lib.wgpuCommandEncoderBeginComputePass, s.descriptor, s.calls,
                              lib.wgpuComputePassEncoderEnd, lib.wgpuComputePassEncoderRelease))
        return Commands(steps, self._keep)


class _PassRecorder:
    """GPUComputePassEncoder / GPURenderPassEncoder, recording into one _Pass."""

    def __init__(self, recorder: Recorder, p: _Pass):
        self._recorder, self._pass = recorder, p

    def _call(self, compute_fn, render_fn, *args) -> None:
        self._pass.calls.append((render_fn if self._pass.render else compute_fn, args))

    def _set(self, key, obj) -> bool:
        """Whether `obj` changes the pass's state at `key` (recorded, then)."""
        if self._pass.state.get(key) is obj:
            return False
        self._pass.state[key] = obj
        self._recorder._keep.append(obj)
        return True

    def set_pipeline(self, pipeline) -> None:
        if self._set("pipeline", pipeline):
            self._call(lib.wgpuComputePassEncoderSetPipeline, lib.wgpuRenderPassEncoderSetPipeline,
                       pipeline._internal)

    def set_bind_group(self, index: int, bind_group: wgpu.GPUBindGroup) -> None:
        if self._set(int(index), bind_group):
            self._call(lib.wgpuComputePassEncoderSetBindGroup,
                       lib.wgpuRenderPassEncoderSetBindGroup, int(index), bind_group._internal,
                       0, ffi.NULL)

    def dispatch_workgroups(self, x: int, y: int = 1, z: int = 1) -> None:
        self._call(lib.wgpuComputePassEncoderDispatchWorkgroups, None, int(x), int(y), int(z))

    def dispatch_workgroups_indirect(self, buffer: wgpu.GPUBuffer, offset: int) -> None:
        self._recorder._keep.append(buffer)
        self._call(lib.wgpuComputePassEncoderDispatchWorkgroupsIndirect, None, buffer._internal,
                   int(offset))

    def set_vertex_buffer(self, slot: int, buffer: wgpu.GPUBuffer, offset: int = 0,
                          size: int | None = None) -> None:
        self._recorder._keep.append(buffer)
        self._call(None, lib.wgpuRenderPassEncoderSetVertexBuffer, int(slot), buffer._internal,
                   int(offset), lib.WGPU_WHOLE_SIZE if not size else int(size))

    def draw(self, vertex_count: int, instance_count: int = 1, first_vertex: int = 0,
             first_instance: int = 0) -> None:
        self._call(None, lib.wgpuRenderPassEncoderDraw, int(vertex_count), int(instance_count),
                   int(first_vertex), int(first_instance))

    def end(self) -> None:
        """The pass ends when the next command outside it is recorded."""
