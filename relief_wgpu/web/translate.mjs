// GLSL -> WGSL for `relief-wgpu web`, through naga's own GLSL front end and WGSL back end
// (naga-wasm: naga compiled to WebAssembly, the translator wgpu uses). Reads a JSON list of
// {name, stage, source} on stdin and writes a JSON list of {name, wgsl} or {name, error}.
// argv[2]: naga-wasm's Node entry (its dist/node.js), wherever the project installed it.
import { pathToFileURL } from "node:url";

const { translate } = await import(pathToFileURL(process.argv[2]).href);

let input = "";
process.stdin.setEncoding("utf8");
for await (const chunk of process.stdin) input += chunk;
const results = JSON.parse(input).map(({ name, stage, source }) => {
    try {
        return { name, wgsl: translate({ from: "glsl", source, parse: { stage }, to: "wgsl" }) };
    } catch (error) {
        return { name, error: error.formatted || String(error) };
    }
});
process.stdout.write(JSON.stringify(results));
