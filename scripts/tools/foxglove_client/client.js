#!/usr/bin/env node
// A test client of the live view: the Foxglove WebSocket protocol client Foxglove's app uses
// (@foxglove/ws-protocol), its ROS 2 schema parser (@foxglove/rosmsg) and CDR decoder
// (@foxglove/rosmsg2-serialization). One JSON object per line on stdout:
//   {"kind":"channel", topic, schemaName, encoding, schemaEncoding, parsed, error}   per advertised channel
//   {"kind":"subscribed", topics}                                                     once subscribed
//   {"kind":"message", topic, logTime, msg}                                           per decoded message
//   {"kind":"parameters", id, parameters}                                             per parameter reply
//   {"kind":"status", level, message}                                                 per server status
//   {"kind":"end", received}                                                          at the end
// Usage: node client.js URL [--topics T1,T2 | --all] [--seconds S] [--slow] [--params] [--set NAME=JSON ...]
// --slow subscribes and then stops reading from the socket: a client that cannot keep up.
// --params asks for every parameter once subscribed (reply id "all"), every 0.1 s until the reply
// names every parameter of the --set options; each --set then sets one parameter (JSON value: 2.5,
// true, "text"; reply id "set:NAME"), one after the other; then all are asked for again ("after").
'use strict';
const { FoxgloveClient } = require('@foxglove/ws-protocol');
const { parse } = require('@foxglove/rosmsg');
const { MessageReader } = require('@foxglove/rosmsg2-serialization');
const WebSocket = require('ws');

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const wanted = opt('--topics', '').split(',').filter(Boolean);
const all = args.includes('--all');
const slow = args.includes('--slow');
const seconds = parseFloat(opt('--seconds', '60'));
const params = args.includes('--params');
const sets = args.flatMap((a, i) => (a === '--set' ? [args[i + 1]] : []));

const plain = (k, v) => (typeof v === 'bigint' ? v.toString() : ArrayBuffer.isView(v) ? Array.from(v) : v);
const out = (obj) => process.stdout.write(JSON.stringify(obj, plain) + '\n');
// The Foxglove SDK's server speaks the same protocol as "foxglove.sdk.v1" (the app offers both names).
const ws = new WebSocket(url, ['foxglove.sdk.v1', FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const readers = new Map();     // subscription id -> {topic, reader}
let received = 0;
let subscribed = false;

client.on('advertise', (channels) => {
  for (const ch of channels) {
    let reader = null, error = '';
    try {
      reader = new MessageReader(parse(ch.schema, { ros2: true }));
    } catch (e) {
      error = String(e);
    }
    out({ kind: 'channel', topic: ch.topic, schemaName: ch.schemaName, encoding: ch.encoding,
          schemaEncoding: ch.schemaEncoding, parsed: reader !== null, error });
    if (reader && (all || wanted.includes(ch.topic))) {
      readers.set(client.subscribe(ch.id), { topic: ch.topic, reader });
    }
  }
  const topics = [...readers.values()].map((r) => r.topic);
  if (!subscribed && (all ? topics.length > 0 : wanted.every((t) => topics.includes(t)))) {
    subscribed = true;
    out({ kind: 'subscribed', topics });
    if (params) askAll();
    if (slow) {
      // Stop reading: the server's send queue for this client fills; the server must drop, not block.
      setTimeout(() => ws._socket.pause(), 100);
    }
  }
});
client.on('message', ({ subscriptionId, timestamp, data }) => {
  const r = readers.get(subscriptionId);
  if (!r) return;
  received += 1;
  out({ kind: 'message', topic: r.topic, logTime: timestamp, msg: r.reader.readMessage(data) });
});
const pending = sets.map((spec) => [spec.slice(0, spec.indexOf('=')), JSON.parse(spec.slice(spec.indexOf('=') + 1))]);
const askAll = () => client.getParameters([], 'all');
const setNext = () => {
  if (!pending.length) { client.getParameters([], 'after'); return; }
  const [name, value] = pending.shift();
  client.setParameters([{ name, value }], `set:${name}`);
};
client.on('parameterValues', ({ parameters, id }) => {
  out({ kind: 'parameters', id, parameters });
  if (id !== 'all') { if (id.startsWith('set:')) setNext(); return; }
  const names = new Set(parameters.map((p) => p.name));
  if (pending.every(([name]) => names.has(name) || name.startsWith('/nowhere'))) setNext();
  else setTimeout(askAll, 100);
});
client.on('status', ({ level, message }) => { out({ kind: 'status', level, message }); });
client.on('error', (e) => { out({ kind: 'error', error: String(e) }); });
const finish = () => { out({ kind: 'end', received }); process.exit(0); };
client.on('close', finish);
setTimeout(finish, seconds * 1000);
