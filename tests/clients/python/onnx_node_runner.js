// Runs an ONNX model with onnxruntime-node (a real ONNX runtime, from npm): reads
// {"model": path, "inputs": {name: {"type", "dims", "data"}}} as JSON on stdin and writes
// {name: {"type", "dims", "data"}} of every output as JSON on stdout.
const ort = require("onnxruntime-node");

const ARRAYS = { float32: Float32Array, float64: Float64Array, int64: BigInt64Array };

async function main() {
  const chunks = [];
  for await (const chunk of process.stdin) chunks.push(chunk);
  const request = JSON.parse(Buffer.concat(chunks).toString());
  const session = await ort.InferenceSession.create(request.model);
  const feeds = {};
  for (const [name, t] of Object.entries(request.inputs)) {
    const data = t.type === "int64" ? BigInt64Array.from(t.data, BigInt) : ARRAYS[t.type].from(t.data);
    feeds[name] = new ort.Tensor(t.type, data, t.dims);
  }
  const results = await session.run(feeds);
  const out = {};
  for (const name of session.outputNames) {
    const t = results[name];
    out[name] = { type: t.type, dims: t.dims, data: Array.from(t.data, Number) };
  }
  process.stdout.write(JSON.stringify(out));
}

main().catch((e) => {
  process.stderr.write(String(e && e.stack ? e.stack : e) + "\n");
  process.exit(1);
});
