"""A compute pass of several dispatches over the levels of the RSM mip pyramid (its build in
rsm_mips.py, the cut's top-down mark in vsgl_build.py), each dispatch with its own record of a
constant table bound at an aligned offset, all in one compute pass (each dispatch sees the
previous one's writes). The records stay in a storage buffer, not a uniform: lavapipe bakes
uniform values that drive loops into the shader and recompiles when they change
(WGPU_NOTES.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import wgpu

from ...core.graph import FrameGraph, Pass
from ...core.passes import Bindable, BufferRange, ShaderBindings, compute_pipeline

RECORD_STRIDE = 256  # min-storage-buffer-offset-alignment
RECORD_BYTES = 16  # four u32 per record


@dataclass(frozen=True)
class Step:
    entry: str  # the shader's entry point
    record: tuple[int, ...]  # up to four u32, bound as the shader's `record_binding`
    workgroups: tuple[int, int, int]


def add_level_steps(g: FrameGraph, name: str, shader: str, record_binding: str,
                    bindings: dict[str, dict[str, Bindable]], steps: list[Step]) -> LevelSteps:
    """Add one compute pass that dispatches `steps` in order; `bindings[entry]` are an entry
    point's bindings without the record."""
    table = np.zeros((len(steps), RECORD_STRIDE // 4), np.uint32)
    for i, s in enumerate(steps):
        table[i, :len(s.record)] = s.record
    records = g.device.create_buffer_with_data(
        label=f"{name}.records", data=table.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    first = BufferRange(records, 0, RECORD_BYTES)
    per_entry = {e: ShaderBindings(name, shader, (e,), {**b, record_binding: first})
                 for e, b in bindings.items()}
    for b in per_entry.values():
        b.register(g)
    p = LevelSteps(name, shader, record_binding, per_entry, records, steps)
    g.add(p)
    return p


@dataclass(eq=False)
class LevelSteps(Pass):
    name: str
    shader: str
    record_binding: str
    bindings: dict[str, ShaderBindings]
    records: wgpu.GPUBuffer
    steps: list[Step]
    kind: ClassVar[str] = "compute"

    def __post_init__(self) -> None:
        def union(handles):
            return tuple(dict.fromkeys(handles))

        self.reads = union(h for b in self.bindings.values() for h in b.reads)
        self.writes = union(h for b in self.bindings.values() for h in b.writes)

    def build(self, graph: FrameGraph) -> None:
        self.dispatches = []
        for i, step in enumerate(self.steps):
            bindings = self.bindings[step.entry]
            layouts, pipeline = compute_pipeline(graph, f"{self.name}.{step.entry}", bindings,
                                                 step.entry)
            groups = bindings.bind_groups(graph, layouts, {
                self.record_binding: BufferRange(self.records, i * RECORD_STRIDE, RECORD_BYTES)})
            self.dispatches.append((pipeline, groups, step.workgroups))

    def encode(self, encoder, timestamp_writes) -> None:
        kw = {"timestamp_writes": timestamp_writes} if timestamp_writes else {}
        cp = encoder.begin_compute_pass(label=self.name, **kw)
        for pipeline, groups, workgroups in self.dispatches:
            cp.set_pipeline(pipeline)
            for i, group in enumerate(groups):
                cp.set_bind_group(i, group)
            cp.dispatch_workgroups(*workgroups)
        cp.end()
