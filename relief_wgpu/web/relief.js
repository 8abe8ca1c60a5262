// The page of `relief-wgpu web`: draws the scene the manifest describes with the browser's WebGPU,
// as relief_wgpu/renderer.py draws it. Everything scene-specific (bind-group layouts, uniform
// block layouts and their values, maps, shaders, techniques and their parameters, the camera)
// comes from manifest.json, which Python writes; this file only knows how to read it.
// Drag to orbit, wheel to zoom. window.relief is the page's interface for tests.

const status = document.getElementById("status");
const say = (text) => { status.textContent = text; };
window.relief = { ready: false, errors: [] };
const fail = (error) => { window.relief.errors.push(String(error?.message ?? error)); say(window.relief.errors.join("\n")); };
window.addEventListener("error", (event) => fail(event.error ?? event.message));
window.addEventListener("unhandledrejection", (event) => fail(event.reason));
const manifest = await (await fetch("manifest.json")).json();

async function fetchBytes(file) {
    const response = await fetch(file);
    if (!response.ok) throw new Error(`${file}: ${response.status} ${response.statusText}`);
    return new Uint8Array(await response.arrayBuffer());
}

// --- camera: relief_wgpu/camera.py look_at and perspective (row-major), sent column-major ------
const sub3 = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const unit = (a) => { const n = Math.hypot(...a); return a.map((x) => x / n); };

function lookAt(eye, target, up) {
    const forward = unit(sub3(target, eye));
    const right = unit(cross(forward, up));
    const trueUp = cross(right, forward);
    const back = forward.map((x) => -x);
    return [[...right, -dot(right, eye)], [...trueUp, -dot(trueUp, eye)], [...back, -dot(back, eye)], [0, 0, 0, 1]];
}

function perspective(fov, aspect, near, far) {
    const f = 1 / Math.tan((fov * Math.PI) / 360);
    return [[f / aspect, 0, 0, 0], [0, f, 0, 0], [0, 0, far / (near - far), (near * far) / (near - far)], [0, 0, -1, 0]];
}

const columnMajor = (m) => [0, 1, 2, 3].flatMap((c) => [0, 1, 2, 3].map((r) => m[r][c]));

// --- uniform blocks packed by the layouts Python generated (material.block_layout) -------------
function blockSize(layout) {
    return Math.max(...layout.map((f) => f.offset + 4 * f.count));
}

function pack(layout, values) {
    const buffer = new ArrayBuffer(blockSize(layout));
    const view = new DataView(buffer);
    for (const field of layout) {
        const value = [values[field.name]].flat();
        for (let k = 0; k < field.count; k++) {
            const at = field.offset + 4 * k;
            if (field.type === "i32") view.setInt32(at, value[k] ?? 0, true);
            else view.setFloat32(at, value[k] ?? 0, true);
        }
    }
    return buffer;
}

// --- device, maps, layouts ---------------------------------------------------------------------
if (!navigator.gpu) throw new Error("this browser has no WebGPU (navigator.gpu is missing)");
const adapter = await navigator.gpu.requestAdapter();
if (!adapter) throw new Error("no WebGPU adapter (Chromium needs --enable-unsafe-webgpu on some systems)");
const missing = manifest.features.filter((f) => !adapter.features.has(f));
if (missing.length) {
    throw new Error(`this browser's WebGPU adapter lacks ${missing.join(", ")}, which the page's maps need (32-bit ` +
                    "float maps, filtered, as the exporting device made them): open the page in a browser " +
                    "whose adapter has it, or export it with RELIEF_WGPU_NO_FLOAT32_FILTER=1 (16-bit maps)");
}
// The adapter's own buffer limit: the default (256 MiB) is less than a 2048² displacement grid's vertices.
const device = await adapter.requestDevice({ requiredFeatures: manifest.features,
                                             requiredLimits: { maxBufferSize: adapter.limits.maxBufferSize } });
device.addEventListener("uncapturederror", (event) => fail(event.error.message));

// Python's snake_case descriptors (wgpu-py's) as WebGPU's camelCase ones.
const camelCase = (value) => Array.isArray(value) ? value.map(camelCase)
    : value && typeof value === "object" ? Object.fromEntries(Object.entries(value).map(([key, v]) => [
        key.replace(/_(.)/g, (_, c) => c.toUpperCase()), camelCase(v)]))
    : value;

const GPU_TEXTURE = GPUTextureUsage.TEXTURE_BINDING | GPUTextureUsage.COPY_DST;

async function upload(file, usage) {
    const data = await fetchBytes(file);
    const buffer = device.createBuffer({ size: data.byteLength, usage: usage | GPUBufferUsage.COPY_DST });
    device.queue.writeBuffer(buffer, 0, data);
    return buffer;
}

const meshBuffers = async (mesh) => ({ vertices: await upload(mesh.vertices, GPUBufferUsage.VERTEX),
                                        indices: await upload(mesh.indices, GPUBufferUsage.INDEX), count: mesh.indexCount });

// The texture dimension under a manifest entry's view dimension (a cube is six 2-D layers).
const textureDimension = (entry) => ({ "1d": "1d", "3d": "3d" })[entry.dimension] ?? "2d";

async function makeTexture(entry) {
    if (entry.placeholder) {
        const layers = entry.dimension === "cube" ? 6 : 1;
        const texture = device.createTexture({ size: [1, 1, layers], format: entry.format, usage: GPU_TEXTURE,
                                               dimension: textureDimension(entry) });
        return texture.createView({ dimension: entry.dimension });
    }
    const [width, height, depth] = entry.size;
    const volume = entry.dimension === "3d";
    const texture = device.createTexture({ size: [width, height, depth], format: entry.format, usage: GPU_TEXTURE,
                                           dimension: textureDimension(entry), mipLevelCount: entry.mipLevelCount });
    const data = await fetchBytes(entry.file);
    let offset = 0;
    for (let level = 0; level < entry.mipLevelCount; level++) {
        const w = Math.max(width >> level, 1), h = Math.max(height >> level, 1), d = volume ? depth : 1;
        for (let layer = 0; layer < (volume ? 1 : entry.layers); layer++) {
            const bytes = w * h * d * entry.bytesPerTexel;
            device.queue.writeTexture({ texture, mipLevel: level, origin: [0, 0, layer] },
                                      data.subarray(offset, offset + bytes),
                                      { bytesPerRow: w * entry.bytesPerTexel, rowsPerImage: h }, [w, h, d]);
            offset += bytes;
        }
    }
    return texture.createView({ dimension: entry.dimension });
}

const layouts = manifest.bindGroups.map((group) => device.createBindGroupLayout({
    label: group.name, entries: group.entries.map(camelCase) }));
const pipelineLayout = device.createPipelineLayout({ bindGroupLayouts: layouts });
// A deferred technique's second pass also reads the depth its first pass drew (group 3).
const depthLayout = device.createBindGroupLayout({ label: "prepassDepth", entries: manifest.depthGroup.map(camelCase) });
const deferredLayout = device.createPipelineLayout({ bindGroupLayouts: [...layouts, depthLayout] });
const uniform = (layout, label) => device.createBuffer({ label, size: blockSize(layout),
                                                           usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST });
const frameBuffer = uniform(manifest.blocks.Frame, "Frame");
const materialBuffer = uniform(manifest.blocks.Material, "Material");
const objectBuffer = uniform(manifest.blocks.Object, "Object");
device.queue.writeBuffer(objectBuffer, 0, pack(manifest.blocks.Object, manifest.object));

const mode = manifest.sampler.repeat ? "repeat" : "clamp-to-edge";
const sampler = device.createSampler({ addressModeU: mode, addressModeV: mode, addressModeW: "clamp-to-edge",
                                       magFilter: "linear", minFilter: "linear", mipmapFilter: "linear" });
const materialNames = manifest.bindGroups[1].names;
const views = {};
for (const name of materialNames.filter((n) => manifest.textures[n])) views[name] = await makeTexture(manifest.textures[name]);
const groups = [
    device.createBindGroup({ layout: layouts[0], entries: [{ binding: 0, resource: { buffer: frameBuffer } }] }),
    device.createBindGroup({ layout: layouts[1], entries: materialNames.map((name, binding) => ({ binding,
        resource: name === "material" ? { buffer: materialBuffer } : name === "materialSampler" ? sampler : views[name] })) }),
    device.createBindGroup({ layout: layouts[2], entries: [{ binding: 0, resource: { buffer: objectBuffer } }] }),
];

const meshes = {};
for (const [key, mesh] of Object.entries(manifest.meshes)) meshes[key] = await meshBuffers(mesh);

// --- pipelines, made on first use -----------------------------------------------------------------
const modules = {};
// Each file compiled once, even when two pipelines ask for it at once; a failed one is asked again.
function shaderModule(file) {
    modules[file] ??= (async () => {
        const code = await (await fetch(file)).text();
        // The module's own error is the one thrown below, not also an uncaptured one; the scope
        // is closed at once, so no other work lands in it while the compilation info is awaited.
        device.pushErrorScope("validation");
        const module = device.createShaderModule({ label: file, code });
        const scoped = device.popErrorScope();
        const info = await module.getCompilationInfo();
        const error = await scoped;
        const errors = info.messages.filter((m) => m.type === "error");
        if (errors.length) throw new Error(`${file}: ${errors.map((m) => `${m.lineNum}:${m.linePos} ${m.message}`).join("; ")}`);
        if (error) throw new Error(`${file}: ${error.message}`);
        return module;
    })().catch((error) => { delete modules[file]; throw error; });
    return modules[file];
}

// make() (a createRenderPipeline) in a validation scope of its own, popped at once so that no
// other work lands in it; its error thrown, named by `label`. Modules are made before, outside it.
async function validated(label, make) {
    device.pushErrorScope("validation");
    const made = make();
    const error = await device.popErrorScope();
    if (error) throw new Error(`${label}: ${error.message}`);
    return made;
}

const pipelines = {};
// kind: "mesh" (a technique's triangles), "sky" (the skybox), "depth" (a deferred technique's first
// pass: the vertex stage alone) or "deferred" (its second: a shader over the grid's box).
async function pipeline(key, vertexFile, fragmentFile, kind) {
    if (!pipelines[key]) {
        const sky = kind === "sky";
        const vertex = await shaderModule(vertexFile);
        const fragment = fragmentFile ? await shaderModule(fragmentFile) : null;
        pipelines[key] = await validated(`pipeline ${key}`, () => device.createRenderPipeline({
            label: key, layout: kind === "deferred" ? deferredLayout : pipelineLayout,
            vertex: { module: vertex, entryPoint: "main",
                      buffers: kind === "mesh" || kind === "depth" ? [camelCase(manifest.vertexLayout)] : [] },
            primitive: sky ? { topology: "triangle-list" } : camelCase(manifest.primitive),
            depthStencil: { format: manifest.depthFormat, depthWriteEnabled: !sky, depthCompare: sky ? "always" : "less" },
            fragment: fragment ? { module: fragment, entryPoint: "main", targets: [{ format: manifest.colorFormat }] }
                               : undefined,
        }));
    }
    return pipelines[key];
}

// --- a GLSL program run through the course dialect (relief-wgpu web --program) ------------------------
// One that the browser refuses (a shader naga took and the browser does not) is reported, and the
// page goes on with the techniques.
const program = manifest.program && await (async (entry) => {
    const layouts = entry.bindGroups.map((entries) => device.createBindGroupLayout({ entries: entries.map(camelCase) }));
    const sampler = device.createSampler({ addressModeU: entry.wrap, addressModeV: entry.wrap, addressModeW: entry.wrap,
                                           magFilter: "linear", minFilter: "linear", mipmapFilter: "linear" });
    const blocks = [];
    for (const [binding, file] of Object.entries(entry.blocks)) {
        blocks.push({ binding: Number(binding), resource: { buffer: await upload(file, GPUBufferUsage.UNIFORM) } });
    }
    const textures = [];
    for (const t of entry.textures) {
        textures.push({ binding: t.binding, resource: await makeTexture(t) }, { binding: t.binding + 1, resource: sampler });
    }
    const pipelineLayout = device.createPipelineLayout({ bindGroupLayouts: layouts });
    const [vertex, fragment] = [await shaderModule(entry.vertex), await shaderModule(entry.fragment)];
    const pipeline = await validated(entry.name, () => device.createRenderPipeline({
        label: entry.name, layout: pipelineLayout,
        vertex: { module: vertex, entryPoint: "main", buffers: entry.fullscreen ? [] : [camelCase(entry.vertexLayout)] },
        primitive: { topology: "triangle-list", cullMode: entry.cullMode, frontFace: "ccw" },
        depthStencil: { format: manifest.depthFormat, depthWriteEnabled: entry.depthTest,
                        depthCompare: entry.depthTest ? "less" : "always" },
        fragment: { module: fragment, entryPoint: "main", targets: [{ format: entry.colorFormat }] },
    }));
    const mesh = entry.fullscreen ? null : await meshBuffers(entry.mesh);
    return { ...entry, pipeline, mesh, groups: [device.createBindGroup({ layout: layouts[0], entries: blocks }),
                                               device.createBindGroup({ layout: layouts[1], entries: textures })] };
})(manifest.program).catch((error) => {
    fail(`${manifest.program.name} cannot run in this browser (the techniques still do): ${error?.message ?? error}`);
    return null;
});

// The program's frame: its uniforms are the ones Python packed at export (the export camera).
function encodeProgram(colorView) {
    const [encoder, pass] = beginFrame(colorView);
    pass.setPipeline(program.pipeline);
    program.groups.forEach((group, k) => pass.setBindGroup(k, group));
    if (program.fullscreen) pass.draw(3);
    else {
        pass.setVertexBuffer(0, program.mesh.vertices);
        pass.setIndexBuffer(program.mesh.indices, "uint32");
        pass.drawIndexed(program.mesh.count);
    }
    pass.end();
    return encoder;
}

// --- the scene ----------------------------------------------------------------------------------------
const techniques = Object.fromEntries(manifest.techniques.map((t) => [t.name, t]));
const camera = { ...manifest.camera, moved: false, yaw: 0, pitch: 0, radius: 1 };
{
    const offset = sub3(camera.eye, camera.target);
    camera.radius = Math.hypot(...offset);
    camera.yaw = Math.atan2(offset[0], offset[2]);
    camera.pitch = Math.asin(offset[1] / camera.radius);
}

function eye() {
    if (!camera.moved) return camera.eye;
    const c = Math.cos(camera.pitch);
    return [camera.target[0] + camera.radius * c * Math.sin(camera.yaw), camera.target[1] + camera.radius * Math.sin(camera.pitch),
            camera.target[2] + camera.radius * c * Math.cos(camera.yaw)];
}

function writeUniforms(technique) {
    const { width, height } = camera;
    const e = eye();
    const view = lookAt(e, camera.target, camera.up);
    const frame = { ...manifest.frame,
        viewMatrix: columnMajor(view),
        projectionMatrix: columnMajor(perspective(camera.fov, width / height, camera.near, camera.far)),
        eyeWorld: [...e, 1], viewport: [width, height, 1 / width, 1 / height] };
    device.queue.writeBuffer(frameBuffer, 0, pack(manifest.blocks.Frame, frame));
    device.queue.writeBuffer(materialBuffer, 0, pack(manifest.blocks.Material, technique.material));
    return { frame, view };
}

// The pipelines of technique `name` (and the skybox's), made on first use: its triangles', or
// its two deferred passes'.
async function prepare(name) {
    const technique = techniques[name];
    const sky = manifest.skybox && await pipeline("<skybox>", manifest.skybox.vertex, manifest.skybox.fragment, "sky");
    if (technique.deferred) {
        return { sky, depth: await pipeline(`${name} depth`, technique.vertex, null, "depth"),
                 deferred: await pipeline(`${name} deferred`, technique.deferred.vertex, technique.deferred.fragment,
                                          "deferred") };
    }
    return { sky, mesh: await pipeline(name, technique.vertex, technique.fragment, "mesh") };
}

// renderer.grid_eye_depths: how far in front of the eye each corner of the grid's box (x, z in
// [-0.5, 0.5], y in [-depthScale, 0], through the model matrix) lies.
function gridEyeDepths(view, depthScale) {
    const model = manifest.object.modelMatrix;   // column-major
    return [-0.5, 0.5].flatMap((x) => [0, -depthScale].flatMap((y) => [-0.5, 0.5].map((z) => {
        const world = [0, 1, 2].map((r) => model[r] * x + model[4 + r] * y + model[8 + r] * z + model[12 + r]);
        return -(dot(view[2].slice(0, 3), world) + view[2][3]);
    })));
}

const multiply = (a, b) => a.map((row) => [0, 1, 2, 3].map((c) => row.reduce((sum, x, k) => sum + x * b[k][c], 0)));

// The inverse of a 4x4 row-major matrix (Gauss-Jordan with partial pivoting, in double precision).
function invert(m) {
    const a = m.map((row, r) => [...row, ...[0, 1, 2, 3].map((c) => (c === r ? 1 : 0))]);
    for (let c = 0; c < 4; c++) {
        const p = [c, 1, 2, 3].filter((r) => r >= c).reduce((best, r) => (Math.abs(a[r][c]) > Math.abs(a[best][c]) ? r : best), c);
        [a[c], a[p]] = [a[p], a[c]];
        const pivot = a[c][c];
        a[c] = a[c].map((x) => x / pivot);
        for (let r = 0; r < 4; r++) {
            if (r !== c) { const f = a[r][c]; a[r] = a[r].map((x, k) => x - f * a[c][k]); }
        }
    }
    return a.map((row) => row.slice(4));
}

// renderer.prepass_camera: the depth pass projects with near and far fitted to the grid's box.
function prepassProjection(depths) {
    const near = Math.max(Math.min(...depths) * 0.999, camera.near);
    const far = Math.min(Math.max(...depths) * 1.001, camera.far);
    const [n, f] = far > near * 1.0001 ? [near, far] : [camera.near, camera.far];
    return perspective(camera.fov, camera.width / camera.height, n, f);
}

let depthTexture = null;
let prepass = null;   // a deferred technique's first-pass depth, and its bind group
// An encoder (`encoder`, else a new one) and its render pass into `colorView`, cleared to the
// background and the far plane.
function beginFrame(colorView, encoder = device.createCommandEncoder()) {
    if (!depthTexture) depthTexture = device.createTexture({ size: [camera.width, camera.height], format: manifest.depthFormat,
                                                             usage: GPUTextureUsage.RENDER_ATTACHMENT });
    const [r, g, b, a] = manifest.background;
    const pass = encoder.beginRenderPass({
        colorAttachments: [{ view: colorView, clearValue: { r, g, b, a }, loadOp: "clear", storeOp: "store" }],
        depthStencilAttachment: { view: depthTexture.createView(), depthClearValue: 1, depthLoadOp: "clear", depthStoreOp: "store" },
    });
    return [encoder, pass];
}

// One frame of technique `name` into `colorView`, as Renderer.encode records it. Synchronous: a
// canvas texture must be drawn before the task that got it ends.
function encode(name, drawn, colorView) {
    const technique = techniques[name];
    const { frame, view } = writeUniforms(technique);
    const mesh = meshes[technique.mesh];
    const drawMesh = (pass, pipeline, frameGroup = groups[0]) => {
        [frameGroup, ...groups.slice(1)].forEach((group, k) => pass.setBindGroup(k, group));
        pass.setPipeline(pipeline);
        pass.setVertexBuffer(0, mesh.vertices);
        pass.setIndexBuffer(mesh.indices, "uint32");
        pass.drawIndexed(mesh.count);
    };
    let encoder = null;
    let depths = null;
    if (drawn.deferred) {   // the grid's depth first, into a texture of its own
        if (!prepass) {
            const texture = device.createTexture({ size: [camera.width, camera.height], format: manifest.depthFormat,
                usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.TEXTURE_BINDING });
            prepass = { view: texture.createView(), frame: uniform(manifest.blocks.Frame, "Frame (depth pass)"),
                        clip: device.createBuffer({ size: 80, usage: GPUBufferUsage.UNIFORM | GPUBufferUsage.COPY_DST }) };
            prepass.frameGroup = device.createBindGroup({ layout: layouts[0], entries: [{ binding: 0, resource: { buffer: prepass.frame } }] });
            prepass.group = device.createBindGroup({ layout: depthLayout, entries: [
                { binding: 0, resource: prepass.view }, { binding: 1, resource: { buffer: prepass.clip } }] });
        }
        depths = gridEyeDepths(view, technique.material.depthScale[0]);
        const projection = prepassProjection(depths);
        device.queue.writeBuffer(prepass.frame, 0, pack(manifest.blocks.Frame, { ...frame, projectionMatrix: columnMajor(projection) }));
        // renderer.prepass_block: clip -> world, and the affine map from this depth to the camera's
        const cameraProjection = perspective(camera.fov, camera.width / camera.height, camera.near, camera.far);
        const scale = cameraProjection[2][3] / projection[2][3];
        device.queue.writeBuffer(prepass.clip, 0, new Float32Array([...columnMajor(invert(multiply(projection, view))),
            scale, scale * projection[2][2] - cameraProjection[2][2], 0, 0]));
        encoder = device.createCommandEncoder();
        const depthPass = encoder.beginRenderPass({ colorAttachments: [], depthStencilAttachment: {
            view: prepass.view, depthClearValue: 1, depthLoadOp: "clear", depthStoreOp: "store" } });
        drawMesh(depthPass, drawn.depth, prepass.frameGroup);
        depthPass.end();
    }
    const [frameEncoder, pass] = beginFrame(colorView, encoder ?? undefined);
    groups.forEach((group, k) => pass.setBindGroup(k, group));
    if (drawn.sky) { pass.setPipeline(drawn.sky); pass.draw(3); }
    if (drawn.deferred) {   // grid_screen.vert: the grid's box (36 vertices), or the full-screen triangle after it
        pass.setPipeline(drawn.deferred);
        pass.setBindGroup(3, prepass.group);
        if (depths.every((z) => z > camera.near)) pass.draw(36);
        else pass.draw(3, 1, 36);
    } else {
        drawMesh(pass, drawn.mesh);
    }
    pass.end();
    return frameEncoder;
}

const canvas = document.getElementById("canvas");
canvas.width = camera.width;
canvas.height = camera.height;
const context = canvas.getContext("webgpu");
context.configure({ device, format: "rgba8unorm", viewFormats: [manifest.colorFormat], alphaMode: "opaque" });

const isProgram = (name) => program && name === program.name;
const formatOf = (name) => isProgram(name) ? program.colorFormat : manifest.colorFormat;

// The frame of `name` (a technique, or the program) into a view of the colour format it draws in.
async function frame(name) {
    if (isProgram(name)) return (view) => encodeProgram(view);
    const pipelines = await prepare(name);
    return (view) => encode(name, pipelines, view);
}

async function draw() {
    const name = current;
    const record = await frame(name);
    device.queue.submit([record(context.getCurrentTexture().createView({ format: formatOf(name) })).finish()]);
}

// An offscreen frame read back as RGBA bytes (row 0 at the top), as `relief-wgpu render` writes it.
async function readPixels(name) {
    const { width, height } = camera;
    const target = device.createTexture({ size: [width, height], format: formatOf(name),
                                          usage: GPUTextureUsage.RENDER_ATTACHMENT | GPUTextureUsage.COPY_SRC });
    const encoder = (await frame(name))(target.createView());
    const stride = Math.ceil((width * 4) / 256) * 256;
    const buffer = device.createBuffer({ size: stride * height, usage: GPUBufferUsage.COPY_DST | GPUBufferUsage.MAP_READ });
    encoder.copyTextureToBuffer({ texture: target }, { buffer, bytesPerRow: stride }, [width, height]);
    device.queue.submit([encoder.finish()]);
    await buffer.mapAsync(GPUMapMode.READ);
    const padded = new Uint8Array(buffer.getMappedRange());
    const pixels = new Uint8Array(width * height * 4);
    for (let row = 0; row < height; row++) pixels.set(padded.subarray(row * stride, row * stride + width * 4), row * width * 4);
    buffer.unmap();
    let text = "";
    for (let k = 0; k < pixels.length; k += 0x8000) text += String.fromCharCode(...pixels.subarray(k, k + 0x8000));
    return btoa(text);
}

// Median milliseconds per frame of `frames` offscreen frames, each waited for.
async function time(name, frames = 11) {
    const target = device.createTexture({ size: [camera.width, camera.height], format: formatOf(name),
                                          usage: GPUTextureUsage.RENDER_ATTACHMENT });
    const times = [];
    const record = await frame(name);
    for (let k = 0; k < frames + 2; k++) {
        const start = performance.now();
        device.queue.submit([record(target.createView()).finish()]);
        await device.queue.onSubmittedWorkDone();
        if (k >= 2) times.push(performance.now() - start);
    }
    times.sort((a, b) => a - b);
    return times[Math.floor(times.length / 2)];
}

// --- controls --------------------------------------------------------------------------------------
let current = program ? program.name : manifest.techniques[0].name;
const select = document.getElementById("technique");
if (program) select.add(new Option(program.name, program.name));
for (const t of manifest.techniques) select.add(new Option(t.name, t.name));
select.addEventListener("change", () => show(select.value));

function show(name) {
    current = name;
    select.value = name;
    if (isProgram(name)) {
        document.getElementById("about").textContent = "your GLSL program, through the course dialect (relief-wgpu glsl); "
            + "its uniforms are those of the exported camera";
        document.getElementById("parameters").replaceChildren();
        requestAnimationFrame(draw);
        return;
    }
    const technique = techniques[name];
    document.getElementById("about").textContent = `${technique.description} (${technique.paper})`;
    const box = document.getElementById("parameters");
    box.replaceChildren();
    const sliders = {};
    const set = (name, value) => {
        const { input, text, field } = sliders[name];
        input.value = value;
        technique.material[field] = [Number(value)];
        text.textContent = `${name} = ${value}`;
    };
    for (const p of technique.parameters) {
        const label = document.createElement("label");
        const field = manifest.materialFields[p.name];
        if (!p.live) {
            label.className = "fixed";
            label.textContent = `${p.name} = ${p.value} (fixed at export: it shapes the precomputed maps)`;
        } else {
            const input = Object.assign(document.createElement("input"), { type: "range", min: p.low,
                max: Math.min(p.high, 256), step: p.integer ? 1 : "any", value: p.value });
            const text = document.createElement("span");
            text.textContent = `${p.name} = ${p.value}`;
            sliders[p.name] = { input, text, field };
            input.addEventListener("input", () => {
                set(p.name, input.value);
                // min_steps (normal incidence) is at most steps (grazing), as render refuses and the
                // viewer keeps it: the slider moved takes the other with it
                const [low, high] = [sliders.min_steps, sliders.steps];
                if (low && high && Number(low.input.value) > Number(high.input.value)) {
                    set(p.name === "steps" ? "min_steps" : "steps", input.value);
                }
                requestAnimationFrame(draw);
            });
            label.append(text, input);
        }
        box.append(label);
    }
    requestAnimationFrame(draw);
}

let dragging = null;
canvas.addEventListener("pointerdown", (e) => { dragging = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
canvas.addEventListener("pointerup", () => { dragging = null; });
canvas.addEventListener("pointermove", (e) => {
    if (!dragging) return;
    camera.moved = true;
    camera.yaw -= (e.clientX - dragging[0]) * 0.01;
    camera.pitch = Math.min(1.5, Math.max(0.05, camera.pitch + (e.clientY - dragging[1]) * 0.01));
    dragging = [e.clientX, e.clientY];
    requestAnimationFrame(draw);
});
canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    camera.moved = true;
    camera.radius = Math.min(10, Math.max(0.2, camera.radius * Math.exp(e.deltaY * 0.001)));
    requestAnimationFrame(draw);
}, { passive: false });

const info = adapter.info ?? {};
Object.assign(window.relief, { manifest, show, readPixels, time,
                               adapter: { vendor: info.vendor, architecture: info.architecture, device: info.device } });
show(current);
// what failed on the way (a program the browser refused) stays in the status, after the device line
say([`${manifest.techniques.length} techniques on ${info.vendor ?? "?"} ${info.architecture ?? ""}`,
     ...window.relief.errors].join("\n"));
window.relief.ready = true;
