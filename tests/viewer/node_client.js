// An independent live-stream client: Node's own WebSocket (the WHATWG API, Node 20 with
// --experimental-websocket). Connects to URL, keeps the first text message (the manifest) and
// the next N binary messages (hex), then closes with 1000 and prints one JSON line:
//   {"manifest": "...", "records": ["0100...", ...], "code": 1000, "wasClean": true}
// Exits 1 (printing what it has) if the stream does not deliver within 20 s.
'use strict';
const [url, countText] = process.argv.slice(2);
const count = Number(countText);
let manifest = null;
let extraText = 0;
const records = [];
// Exits once the line is written: process.exit() right after a large write to a pipe cuts it.
const finish = (status, extra) => {
  process.stdout.write(JSON.stringify({ manifest, records, extraText, ...extra }) + '\n', () => process.exit(status));
};
const timer = setTimeout(() => finish(1, { error: 'timeout' }), 20000);
const ws = new WebSocket(url);
ws.binaryType = 'arraybuffer';
ws.onmessage = (event) => {
  if (typeof event.data === 'string') {
    if (manifest === null) manifest = event.data; else ++extraText;
    return;
  }
  records.push(Buffer.from(event.data).toString('hex'));
  if (records.length === count) ws.close(1000, 'done');
};
ws.onerror = (event) => finish(1, { error: String(event.message || event.type) });
ws.onclose = (event) => {
  clearTimeout(timer);
  finish(0, { code: event.code, wasClean: event.wasClean });
};
