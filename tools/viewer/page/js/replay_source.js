// Where a replay comes from: a folder on the server (manifest.json and the layers' .bin files
// fetched from `base`; index.html starts those fetches before the modules load), the same files inlined into a self-contained page (spinner-view --html:
// <script type="application/octet-stream" id="replay:NAME"> elements holding base64), or a live
// WebSocket (docs/replay.md "Live": a text manifest, then binary messages
// u8 layer code, 3 zero bytes, one payload).

import {checkManifest, kLayerNames, splitRecords} from 'spinner/replay_format.js';
import {ReplayStore} from 'spinner/replay_store.js';

function inlineElement(name) {
  return document.getElementById(`replay:${name}`);
}

export function hasInlineReplay() { return inlineElement('manifest.json') !== null; }

function base64Bytes(text) {
  const s = text.replace(/\s+/g, '');
  if (Uint8Array.fromBase64) return Uint8Array.fromBase64(s);
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
  return out;
}

async function fetchFile(base, name, kind) {
  const inline = inlineElement(name);
  if (inline) {
    return kind === 'text' ? inline.textContent : base64Bytes(inline.textContent).buffer;
  }
  const url = new URL(name, new URL(base, document.baseURI)).href;
  const early = window.spinnerPrefetch && window.spinnerPrefetch[url];
  if (early) {
    delete window.spinnerPrefetch[url];
    try {
      return await early;
    } catch (e) {
      // fetched again below, to report what is wrong
    }
  }
  let response;
  try {
    response = await fetch(url);
  } catch (e) {
    throw new Error(`cannot fetch ${url}: ${e.message}`);
  }
  if (!response.ok) throw new Error(`cannot fetch ${url}: HTTP ${response.status}`);
  return kind === 'text' ? response.text() : response.arrayBuffer();
}

// The replay of the folder at `base` (a URL ending in '/'), every layer loaded.
export async function loadReplay(base) {
  const text = await fetchFile(base, 'manifest.json', 'text');
  let manifest;
  try {
    manifest = JSON.parse(text);
  } catch (e) {
    throw new Error(`manifest.json is not JSON: ${e.message}`);
  }
  checkManifest(manifest);
  const store = new ReplayStore(manifest);
  const names = Object.keys(manifest.layers).filter((n) => Object.values(kLayerNames).includes(n));
  const buffers = await Promise.all(names.map((n) => fetchFile(base, manifest.layers[n].file, 'bytes')));
  names.forEach((name, k) => {
    const file = manifest.layers[name].file;
    const views = splitRecords(buffers[k], file);
    const want = manifest.layers[name].records;
    if (Number.isInteger(want) && want !== views.length) {
      throw new Error(`${file}: ${views.length} records, manifest.json says ${want}`);
    }
    for (const v of views) store.append(name, v);
  });
  return store;
}

// Connects to a live stream. onStore(store) once the manifest arrived; onRecord() after each
// record; onError(message) on a bad message or a closed connection.
export function connectLive(url, {onStore, onRecord, onError}) {
  const socket = new WebSocket(url);
  socket.binaryType = 'arraybuffer';
  let store = null;
  socket.onmessage = (event) => {
    try {
      if (typeof event.data === 'string') {
        const manifest = JSON.parse(event.data);
        checkManifest(manifest);
        store = new ReplayStore(manifest);
        onStore(store);
        return;
      }
      if (!store) throw new Error('live: a binary record came before the manifest');
      const buffer = event.data;
      if (buffer.byteLength < 12 || (buffer.byteLength - 4) % 4 !== 0) {
        throw new Error(`live: a message of ${buffer.byteLength} bytes ` +
                        '(needs the 4-byte header and a payload of a multiple of 4, at least 8)');
      }
      const code = new Uint8Array(buffer, 0, 1)[0];
      const name = kLayerNames[code];
      if (!name) throw new Error(`live: unknown layer code ${code}`);
      store.append(name, new DataView(buffer, 4));
      onRecord(store, name);
    } catch (e) {
      onError(e.message);
    }
  };
  socket.onerror = () => onError(`live: cannot connect to ${url}`);
  socket.onclose = () => { if (!store) onError(`live: ${url} closed before sending a manifest`); };
  return socket;
}
