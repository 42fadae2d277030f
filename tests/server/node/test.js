// An independent client of viabd: @grpc/grpc-js with the service definitions fetched from
// the server by reflection (no .proto file of ours), so the wire contract is checked by code
// that shares nothing with the C++ client. Usage: node test.js HOST:PORT KERNEL
'use strict';
const grpc = require('@grpc/grpc-js');
const { GrpcReflection } = require('grpc-js-reflection-client');

const host = process.argv[2];
const kernel = process.argv[3] || 'di';
const creds = grpc.credentials.createInsecure();
let failures = 0;

function check(cond, what) {
  console.log(`${cond ? 'ok  ' : 'FAIL'} ${what}`);
  if (!cond) failures++;
}

function call(client, method, request) {
  return new Promise((resolve) => {
    const deadline = new Date(Date.now() + 5000);
    client[method](request, { deadline }, (err, response) => resolve({ err, response }));
  });
}

async function serviceClient(reflection, symbol) {
  const descriptor = await reflection.getDescriptorBySymbol(symbol);
  const pkg = descriptor.getPackageObject({ keepCase: true, enums: String, longs: String,
                                            defaults: true });
  const Ctor = symbol.split('.').reduce((o, k) => o[k], pkg);
  return new Ctor(host, creds);
}

(async () => {
  const reflection = new GrpcReflection(host, creds);
  const services = await reflection.listServices();
  console.log(`services: ${services.join(', ')}`);
  for (const s of ['viab.v1.KernelService', 'viab.v1.SolveService', 'grpc.health.v1.Health']) {
    check(services.includes(s), `reflection lists ${s}`);
  }

  const health = await serviceClient(reflection, 'grpc.health.v1.Health');
  const h = await call(health, 'Check', { service: '' });
  check(!h.err && h.response.status === 'SERVING', `Health.Check: ${h.err ? h.err.message : h.response.status}`);

  const k = await serviceClient(reflection, 'viab.v1.KernelService');
  const v = await call(k, 'Value', { kernel, states: [{ x: [0, 0] }, { x: [0.99, 0.99] }] });
  check(!v.err && v.response.values.length === 2 && v.response.values[0] < 0 &&
        v.response.values[1] > 0,
        `Value inside and outside: ${v.err ? v.err.message : JSON.stringify(v.response.values)}`);

  const f = await call(k, 'Feedback', { kernel, queries: [{ state: { x: [0.5, 0.2] }, tau: 0.05 }] });
  check(!f.err && f.response.results.length === 1 && f.response.results[0].u.length === 1 &&
        Math.abs(f.response.results[0].u[0]) === 1,
        `Feedback u*: ${f.err ? f.err.message : JSON.stringify(f.response.results[0])}`);

  const cases = [
    ['Value, wrong state dimension', 'Value', { kernel, states: [{ x: [0] }] }, grpc.status.INVALID_ARGUMENT, 'states[0].x'],
    ['Value, NaN', 'Value', { kernel, states: [{ x: [0, NaN] }] }, grpc.status.INVALID_ARGUMENT, 'states[0].x[1]'],
    ['Value, unknown kernel', 'Value', { kernel: 'no-such-kernel', states: [{ x: [0, 0] }] }, grpc.status.NOT_FOUND, 'no-such-kernel'],
    ['Feedback, tau 0', 'Feedback', { kernel, queries: [{ state: { x: [0, 0] }, tau: 0 }] }, grpc.status.INVALID_ARGUMENT, 'queries[0].tau'],
    ['Feedback, unknown kernel', 'Feedback', { kernel: 'nope', queries: [{ state: { x: [0, 0] }, tau: 0.1 }] }, grpc.status.NOT_FOUND, 'nope'],
    ['GetKernel, unknown', 'GetKernel', { name: 'nope' }, grpc.status.NOT_FOUND, 'nope'],
  ];
  for (const [what, method, request, code, field] of cases) {
    const r = await call(k, method, request);
    check(r.err && r.err.code === code && r.err.details.includes(field),
          `${what}: ${r.err ? `${grpc.status[r.err.code]} "${r.err.details}"` : 'no error'}`);
  }
  const again = await call(k, 'Value', { kernel, states: [{ x: [0, 0] }] });
  check(!again.err, 'still serving after the bad calls');

  console.log(failures === 0 ? 'node client: all checks passed' : `node client: ${failures} failed`);
  process.exit(failures === 0 ? 0 : 1);
})().catch((e) => {
  console.error(`node client: ${e.stack || e}`);
  process.exit(1);
});
