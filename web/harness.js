// Browser harness: replays the frame recorded by tools/export_pass_io.py in this browser's
// WebGPU, from the project's WGSL files as they are (fetched from the served tree, `#include`
// resolved exactly like vsgl_wgpu/core/shaders.py). Data-driven: every object (buffers, textures,
// views, shader modules, pipelines, bind groups) and every command of every pass comes from the
// manifest, so a pass joins by appearing in the Python frame graph. Plain JS, no build step.
//
// Device: requestDevice() with no required limits or features: the WebGPU defaults. The only
// optional feature the Python side uses, timestamp-query (timing), is replaced by the portable
// path: each pass is its own submit, timed with queue.onSubmittedWorkDone().
//
// Modes (?mode=passes,frame): "passes" runs each pass alone on Python's inputs (textures as
// Python left them, buffers as Python wrote them) into fresh zeroed outputs; "frame" runs the
// whole frame from the host-written buffers only (raster passes included). With ?report=/report
// every output is POSTed back (raw texels, tightly packed rows) and then a JSON report.

const params = new URLSearchParams(location.search);
const MANIFEST_URL = new URL(params.get("manifest") || "/io/direct/manifest.json", location.href);
const MODES = (params.get("mode") || "passes,frame").split(",");
const REPORT = params.get("report");
const WGSL_BASE = new URL(params.get("wgsl") || "/wgsl/", location.href);

const BUFFER = { MAP_READ: 1, MAP_WRITE: 2, COPY_SRC: 4, COPY_DST: 8 };
const TEXTURE = { COPY_SRC: 1, COPY_DST: 2 };

const statusEl = document.getElementById("status");
const outEl = document.getElementById("out");
document.getElementById("manifest-url").textContent = MANIFEST_URL.pathname;

async function fetchOk(url) {
  const r = await fetch(url, { cache: "no-store" });
  if (!r.ok) throw new Error(`GET ${url}: ${r.status}`);
  return r;
}
const fetchText = async (url) => (await fetchOk(url)).text();
const fetchBytes = async (url) => new Uint8Array(await (await fetchOk(url)).arrayBuffer());

async function post(key, body, type = "application/octet-stream") {
  if (!REPORT) return;
  const r = await fetch(`${REPORT}/${key}`, { method: "POST", body, headers: { "Content-Type": type } });
  if (!r.ok) throw new Error(`POST ${key}: ${r.status}`);
}

// --- the include mechanism of vsgl_wgpu/core/shaders.py --------------------------------------------
// `^\s*#include\s+"([^"]+)"\s*$` (multi-line) replaced by the file (paths relative to wgsl/),
// itself resolved, each file at most once per shader. Python reads with universal newlines.
const INCLUDE = /^\s*#include\s+"([^"]+)"\s*$/gm;
const fileCache = new Map();

async function readWgsl(rel) {
  if (!fileCache.has(rel)) {
    fileCache.set(rel, fetchText(new URL(rel, WGSL_BASE)).then((t) => t.replace(/\r\n?/g, "\n")));
  }
  return fileCache.get(rel);
}

async function resolveIncludes(rel, seen = new Set()) {
  if (seen.has(rel)) return "";
  seen.add(rel);
  const text = await readWgsl(rel);
  let out = "";
  let last = 0;
  for (const m of text.matchAll(INCLUDE)) {
    out += text.slice(last, m.index) + (await resolveIncludes(m[1], seen));
    last = m.index + m[0].length;
  }
  return out + text.slice(last);
}

async function sha256(text) {
  const d = await crypto.subtle.digest("SHA-256", new TextEncoder().encode(text));
  return [...new Uint8Array(d)].map((b) => b.toString(16).padStart(2, "0")).join("");
}

// --- objects from the manifest ----------------------------------------------------------------

const camel = (s) => s.replace(/_([a-z0-9])/g, (_, c) => c.toUpperCase());
const isDepth = (format) => /^(depth|stencil)/.test(format);

class World {
  // One set of GPU objects, created lazily from the manifest's records.
  constructor(device, manifest, shaders) {
    this.device = device;
    this.m = manifest;
    this.shaders = shaders; // wgsl rel -> resolved text
    this.cache = new Map();
    this.modules = [];
  }

  conv(v) {
    if (Array.isArray(v)) return v.map((x) => this.conv(x));
    if (v === null) return undefined;
    if (typeof v === "object") {
      if ("$ref" in v) return this.get(v.$ref);
      const o = {};
      for (const [k, x] of Object.entries(v)) o[camel(k)] = this.conv(x);
      return o;
    }
    return v;
  }

  get(id) {
    if (!this.cache.has(id)) {
      const r = this.m.objects[id];
      if (!r) throw new Error(`manifest has no object ${id}`);
      this.cache.set(id, this.create(r));
    }
    return this.cache.get(id);
  }

  create(r) {
    const dev = this.device;
    switch (r.type) {
      case "buffer": {
        const d = r.desc;
        const usage = (d.usage & ~(BUFFER.MAP_READ | BUFFER.MAP_WRITE)) | BUFFER.COPY_SRC | BUFFER.COPY_DST;
        return dev.createBuffer({ label: d.label || r.id, size: d.size, usage });
      }
      case "texture": {
        const d = this.conv(r.desc);
        d.usage |= TEXTURE.COPY_SRC | (isDepth(d.format) ? 0 : TEXTURE.COPY_DST);
        return dev.createTexture(d);
      }
      case "view":
        return this.get(r.texture.$ref).createView(this.conv(r.desc));
      case "sampler":
        return dev.createSampler(this.conv(r.desc));
      case "shader": {
        const d = r.desc;
        const code = d.wgsl ? this.shaders[d.wgsl] : d.code;
        const module = dev.createShaderModule({ label: d.label || d.wgsl, code });
        this.modules.push([d.wgsl || d.label, module]);
        return module;
      }
      case "bind_group_layout":
        return r.pipeline ? this.get(r.pipeline.$ref).getBindGroupLayout(r.index)
                          : dev.createBindGroupLayout(this.conv(r.desc));
      case "pipeline_layout":
        return dev.createPipelineLayout(this.conv(r.desc));
      case "bind_group":
        return dev.createBindGroup(this.conv(r.desc));
      case "compute_pipeline":
        return dev.createComputePipeline(this.conv(r.desc));
      case "render_pipeline":
        return dev.createRenderPipeline(this.conv(r.desc));
      default:
        throw new Error(`cannot create ${r.type} (${r.id})`);
    }
  }

  async upload(id, bytes) {
    const r = this.m.objects[id];
    if (r.type === "buffer") {
      this.device.queue.writeBuffer(this.get(id), 0, bytes);
    } else {
      // every mip level and layer, in the order of the manifest's subresources
      const t = this.m.textures[id];
      let offset = 0;
      for (const [mipLevel, w, h, layers] of t.subresources) {
        const n = w * t.texel_bytes * h * layers;
        this.device.queue.writeTexture({ texture: this.get(id), mipLevel }, bytes.subarray(offset, offset + n),
          { bytesPerRow: w * t.texel_bytes, rowsPerImage: h }, [w, h, layers]);
        offset += n;
      }
    }
  }

  async read(id) {
    // Portable readback: copy into a buffer with rows padded to 256 bytes, map, strip; textures
    // every mip level and layer, concatenated in the manifest's order.
    const dev = this.device;
    const r = this.m.objects[id];
    const parts = [];
    const copies = r.type === "buffer" ? [null] : this.m.textures[id].subresources;
    for (const sub of copies) {
      const enc = dev.createCommandEncoder();
      let staging, row, w, h, layers, bpp;
      if (!sub) {
        staging = dev.createBuffer({ size: r.desc.size, usage: BUFFER.MAP_READ | BUFFER.COPY_DST });
        enc.copyBufferToBuffer(this.get(id), 0, staging, 0, r.desc.size);
      } else {
        let mipLevel;
        [mipLevel, w, h, layers] = sub;
        bpp = this.m.textures[id].texel_bytes;
        row = Math.ceil((w * bpp) / 256) * 256;
        staging = dev.createBuffer({ size: row * h * layers, usage: BUFFER.MAP_READ | BUFFER.COPY_DST });
        enc.copyTextureToBuffer({ texture: this.get(id), mipLevel },
          { buffer: staging, bytesPerRow: row, rowsPerImage: h }, [w, h, layers]);
      }
      dev.queue.submit([enc.finish()]);
      await staging.mapAsync(GPUMapMode.READ);
      const raw = new Uint8Array(staging.getMappedRange()).slice();
      staging.unmap();
      staging.destroy();
      if (!sub) {
        parts.push(raw);
      } else {
        const out = new Uint8Array(w * bpp * h * layers);
        for (let y = 0; y < h * layers; y++) out.set(raw.subarray(y * row, y * row + w * bpp), y * w * bpp);
        parts.push(out);
      }
    }
    const all = new Uint8Array(parts.reduce((n, p) => n + p.length, 0));
    let o = 0;
    for (const p of parts) { all.set(p, o); o += p.length; }
    return all;
  }

  encode(enc, commands) {
    let pe = null;
    for (const c of commands) {
      if (c.op === "begin_compute_pass") pe = enc.beginComputePass(this.conv(c.desc));
      else if (c.op === "begin_render_pass") pe = enc.beginRenderPass(this.conv(c.desc));
      else {
        const target = pe || enc;
        const fn = camel(c.op);
        if (typeof target[fn] !== "function") throw new Error(`no ${fn} on ${target}`);
        target[fn](...this.conv(c.args));
        if (c.op === "end") pe = null;
      }
    }
  }

  async compileMessages() {
    const out = [];
    for (const [name, module] of this.modules) {
      const info = await module.getCompilationInfo();
      for (const msg of info.messages) {
        if (msg.type === "error") out.push(`${name}:${msg.lineNum}:${msg.linePos}: ${msg.message}`);
      }
    }
    this.modules = [];
    return out;
  }

  destroy() {
    for (const o of this.cache.values()) if (o && typeof o.destroy === "function") o.destroy();
    this.cache.clear();
  }
}

async function scoped(device, fn) {
  // Validation, internal and out-of-memory errors of everything fn does, plus what it throws.
  const kinds = ["validation", "internal", "out-of-memory"];
  for (const k of kinds) device.pushErrorScope(k);
  let result;
  const errors = [];
  try {
    result = await fn();
  } catch (e) {
    errors.push(`exception: ${e && e.message ? e.message : e}`);
  }
  for (let i = 0; i < kinds.length; i++) {
    const e = await device.popErrorScope();
    if (e) errors.push(`${e.constructor.name}: ${e.message}`);
  }
  return { result, errors };
}

// --- comparison shown on the page (the CI test compares in Python) ---------------------------

function f16(h) {
  const s = h & 0x8000 ? -1 : 1;
  const e = (h >> 10) & 0x1f;
  const f = h & 0x3ff;
  if (e === 0) return s * f * 2 ** -24;
  if (e === 31) return f ? NaN : s * Infinity;
  return s * (1 + f / 1024) * 2 ** (e - 15);
}

function decode(bytes, format) {
  const b = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  if (/32float/.test(format)) return new Float32Array(b);
  if (/16float/.test(format)) return Array.from(new Uint16Array(b), f16);
  if (/32uint/.test(format)) return new Uint32Array(b);
  if (/32sint/.test(format)) return new Int32Array(b);
  return new Uint8Array(b);
}

function maxDiff(a, b, format) {
  if (!format) return a.length === b.length && a.every((x, i) => x === b[i]) ? 0 : NaN;
  const x = decode(a, format);
  const y = decode(b, format);
  let m = 0;
  for (let i = 0; i < x.length; i++) m = Math.max(m, Math.abs(x[i] - y[i]));
  return x.length === y.length ? m : NaN;
}

// --- runs --------------------------------------------------------------------------------------

function ioUrl(file) {
  return new URL(file, MANIFEST_URL);
}

async function runPasses(device, m, shaders, view) {
  const results = [];
  for (const p of m.passes) {
    const world = new World(device, m, shaders);
    const res = { name: p.name, kind: p.kind, errors: [], ms: null, outputs: {} };
    const inputs = await Promise.all(Object.entries(p.inputs).map(
      async ([id, file]) => [id, file ? await fetchBytes(ioUrl(file)) : null]));
    const { errors } = await scoped(device, async () => {
      for (const [id, bytes] of inputs) {
        if (bytes) await world.upload(id, bytes); // null: never written, zeros
        else world.get(id);
      }
      await device.queue.onSubmittedWorkDone();
      const enc = device.createCommandEncoder({ label: p.name });
      world.encode(enc, p.commands);
      const cmd = enc.finish();
      const t0 = performance.now();
      device.queue.submit([cmd]);
      await device.queue.onSubmittedWorkDone();
      res.ms = performance.now() - t0;
    });
    res.errors.push(...errors, ...(await world.compileMessages()));
    for (const [id, file] of Object.entries(p.outputs)) {
      if (!file) continue; // not exported by Python (no COPY_SRC): nothing to compare with
      const got = await world.read(id);
      await post(`pass/${p.name}/${id}`, got);
      const want = await fetchBytes(ioUrl(file));
      const fmt = m.textures[id] ? m.textures[id].format : null;
      res.outputs[id] = { bytes: got.length, max_abs_diff_vs_python: maxDiff(got, want, fmt) };
    }
    world.destroy();
    results.push(res);
    view(res);
  }
  return results;
}

async function runFrame(device, m, shaders, repeats = m.frames) {
  // The whole frame on one set of objects; the only inputs are the host-written buffers.
  const world = new World(device, m, shaders);
  const res = { errors: [], frames: [], outputs: {} };
  const buffers = Object.entries(m.buffers).filter(([, b]) => b.initial);
  const data = await Promise.all(buffers.map(async ([id, b]) => [id, await fetchBytes(ioUrl(b.initial))]));
  const { errors } = await scoped(device, async () => {
    for (const [id, bytes] of data) await world.upload(id, bytes);
    for (let k = 0; k < repeats; k++) {
      const times = {};
      for (const p of m.passes) {
        const enc = device.createCommandEncoder({ label: p.name });
        world.encode(enc, p.commands);
        const cmd = enc.finish();
        const t0 = performance.now();
        device.queue.submit([cmd]);
        await device.queue.onSubmittedWorkDone();
        times[p.name] = performance.now() - t0;
      }
      res.frames.push(times);
    }
  });
  res.errors.push(...errors, ...(await world.compileMessages()));
  for (const [id, t] of Object.entries(m.textures)) {
    if (!t.final || !world.cache.has(id)) continue;
    const got = await world.read(id);
    await post(`frame/${id}`, got);
    res.outputs[id] = { bytes: got.length, max_abs_diff_vs_python:
      maxDiff(got, await fetchBytes(ioUrl(t.final)), t.format) };
  }
  for (const [id, b] of Object.entries(m.buffers)) {
    if (!b.final || !world.cache.has(id)) continue;
    const got = await world.read(id);
    await post(`frame/${id}`, got);
    res.outputs[id] = { bytes: got.length, max_abs_diff_vs_python: maxDiff(got, await fetchBytes(ioUrl(b.final))) };
  }
  world.destroy();
  return res;
}

function table(title, rows, cols) {
  const h = document.createElement("h2");
  h.textContent = title;
  const t = document.createElement("table");
  t.innerHTML = `<tr>${cols.map((c) => `<th>${c}</th>`).join("")}</tr>`;
  outEl.append(h, t);
  return (cells, bad) => {
    const tr = document.createElement("tr");
    tr.className = bad ? "bad" : "ok";
    tr.innerHTML = cells.map((c) => `<td>${c}</td>`).join("");
    t.append(tr);
  };
}

async function main() {
  const report = { errors: [], passes: [], frame: null, shaders: {}, compile: {} };
  const uncaptured = [];
  try {
    if (!navigator.gpu) throw new Error("navigator.gpu missing: no WebGPU in this browser");
    const adapter = await navigator.gpu.requestAdapter();
    if (!adapter) throw new Error("requestAdapter() gave no adapter (Chrome on Linux: --enable-unsafe-webgpu)");
    const device = await adapter.requestDevice(); // WebGPU default limits, no features
    device.addEventListener("uncapturederror", (e) => uncaptured.push(e.error.message));
    device.lost.then((info) => uncaptured.push(`device lost: ${info.reason} ${info.message}`));
    const info = adapter.info || {};
    report.adapter = { vendor: info.vendor, architecture: info.architecture, device: info.device,
                       description: info.description, is_fallback: adapter.isFallbackAdapter };
    report.adapter_features = [...adapter.features].sort();
    report.device_features = [...device.features].sort();
    report.limits = {};
    for (const k in device.limits) if (typeof device.limits[k] === "number") report.limits[k] = device.limits[k];
    report.user_agent = navigator.userAgent;

    const m = await (await fetchOk(MANIFEST_URL)).json();
    // every WGSL file: resolve as Python does, compare the text (SHA-256); compile every
    // top-level file (the passes' shaders and the others) to catch Tint-only errors
    const shaders = {};
    for (const [rel, want] of Object.entries(m.shaders)) {
      shaders[rel] = await resolveIncludes(rel);
      report.shaders[rel] = { sha256: await sha256(shaders[rel]), python_sha256: want };
      report.shaders[rel].match = report.shaders[rel].sha256 === want;
    }
    const rowS = table("WGSL files (include-resolved, compiled by this browser)", [],
      ["file", "same text as Python", "compile errors"]);
    for (const rel of Object.keys(shaders)) {
      let errs = [];
      if (!rel.startsWith("common/")) {  // common/ holds the included helpers
        const { errors } = await scoped(device, async () => {
          const mod = device.createShaderModule({ label: rel, code: shaders[rel] });
          const ci = await mod.getCompilationInfo();
          return ci.messages.filter((x) => x.type === "error")
            .map((x) => `${rel}:${x.lineNum}:${x.linePos}: ${x.message}`);
        }).then((r) => ({ errors: [...(r.result || []), ...r.errors] }));
        errs = errors;
        report.compile[rel] = errs;
      }
      rowS([rel, report.shaders[rel].match, errs.join("<br>") || (rel.startsWith("common/") ? "(included)" : "none")],
        !report.shaders[rel].match || errs.length);
    }

    if (MODES.includes("passes")) {
      const row = table("Each pass on Python's inputs", [], ["pass", "ms", "errors", "outputs: max |Δ| vs Python"]);
      report.passes = await runPasses(device, m, shaders, (r) => row([r.name, r.ms?.toFixed(2),
        r.errors.join("<br>") || "none",
        Object.entries(r.outputs).map(([id, o]) => `${m.textures[id]?.label || id}: ${o.max_abs_diff_vs_python}`).join("<br>")],
        r.errors.length));
    }
    if (MODES.includes("frame")) {
      report.frame = await runFrame(device, m, shaders);
      const row = table("The whole frame from the scene buffers", [], ["texture", "max |Δ| vs Python"]);
      for (const [id, o] of Object.entries(report.frame.outputs)) {
        row([(m.textures[id] || m.buffers[id]).label || id, o.max_abs_diff_vs_python], false);
      }
      if (report.frame.errors.length) row(["errors", report.frame.errors.join("<br>")], true);
    }
  } catch (e) {
    report.errors.push(`fatal: ${e && e.stack ? e.stack : e}`);
  }
  report.errors.push(...uncaptured.map((x) => `uncaptured: ${x}`));
  const nErr = report.errors.length + report.passes.reduce((n, p) => n + p.errors.length, 0)
             + (report.frame ? report.frame.errors.length : 0);
  report.summary = { passes: report.passes.map((p) => p.name), errors: nErr };
  statusEl.textContent = nErr ? `done with ${nErr} error(s)` : "done, no errors";
  statusEl.className = nErr ? "bad" : "ok";
  if (report.errors.length) {
    const pre = document.createElement("pre");
    pre.textContent = report.errors.join("\n");
    outEl.prepend(pre);
  }
  window.__report = report;
  try {
    await post("done", JSON.stringify(report), "application/json");
  } catch (e) {
    statusEl.textContent += ` (report not sent: ${e.message})`;
  }
}

window.addEventListener("unhandledrejection", (e) => post("done", JSON.stringify({ errors: [`unhandled: ${e.reason}`] }), "application/json"));
main();
