"""Run a WGSL expression over arrays of test vectors on the GPU: the tests check shared WGSL
helpers (SG math, falloff) against numpy quadrature through exactly the code the passes use."""

from __future__ import annotations

import numpy as np
import wgpu

from .shaders import resolve_includes


def run_wgsl(device: wgpu.GPUDevice, includes: list[str], body: str, inputs: np.ndarray,
             outputs: int) -> np.ndarray:
    """For each row `a` of `inputs` (N × 4k float32, read as `a0..a{k-1}: vec4<f32>`),
    evaluate `body` (WGSL statements ending in `return vec4<f32>(...)` or an array of
    `outputs` vec4s assigned to `out`) and return N × 4·outputs float32."""
    inputs = np.ascontiguousarray(inputs, np.float32)
    n, width = inputs.shape
    assert width % 4 == 0
    k = width // 4
    src = "\n".join(resolve_includes(i, seen) for seen in [set()] for i in includes)
    args = ", ".join(f"a{i}: vec4<f32>" for i in range(k))
    loads = ", ".join(f"input[{k} * gid.x + {i}u]" for i in range(k))
    stores = "\n".join(f"  output[{outputs} * gid.x + {j}u] = out[{j}];" for j in range(outputs))
    code = f"""{src}
@group(0) @binding(0) var<storage, read> input: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> output: array<vec4<f32>>;
fn kernel({args}) -> array<vec4<f32>, {outputs}> {{
  var out: array<vec4<f32>, {outputs}>;
{body}
  return out;
}}
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {{
  if (gid.x >= {n}u) {{ return; }}
  let out = kernel({loads});
{stores}
}}
"""
    module = device.create_shader_module(code=code)
    pipeline = device.create_compute_pipeline(layout="auto",
                                              compute={"module": module, "entry_point": "main"})
    inp = device.create_buffer_with_data(data=inputs.tobytes(), usage=wgpu.BufferUsage.STORAGE)
    out = device.create_buffer(size=n * 16 * outputs,
                               usage=wgpu.BufferUsage.STORAGE | wgpu.BufferUsage.COPY_SRC)
    group = device.create_bind_group(layout=pipeline.get_bind_group_layout(0), entries=[
        {"binding": 0, "resource": {"buffer": inp}}, {"binding": 1, "resource": {"buffer": out}}])
    enc = device.create_command_encoder()
    cp = enc.begin_compute_pass()
    cp.set_pipeline(pipeline)
    cp.set_bind_group(0, group)
    cp.dispatch_workgroups(-(-n // 64), 1, 1)
    cp.end()
    device.queue.submit([enc.finish()])
    return np.frombuffer(device.queue.read_buffer(out), np.float32).reshape(n, 4 * outputs)
