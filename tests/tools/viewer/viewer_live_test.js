#!/usr/bin/env node
// The viewer's live mode (docs/replay.md "Live") in headless Chromium:
//
//   node viewer_live_test.js --spinner-view BIN --study DIR
//
// A WebSocket server (the ws package) on 127.0.0.1 sends each client the replay's manifest
// (with "live": true and record counts of 0), then the records of DIR/replay as binary messages
// (u8 layer code, 3 zero bytes, the payload), all layers merged in time order, in two halves.
// The page, served by `spinner-view --live ws://127.0.0.1:PORT/live`, must after each half hold
// exactly the records sent, follow the latest time, and show the vehicle at the last pose sent
// and the last frame sent (de-skewed), as the tests' own reader reads them from the files; a
// seek back stops following and playing to the end resumes it; with no console error, page
// error or failed request.

'use strict';
const path = require('path');
const {WebSocketServer} = require('ws');
const {launch, openPage, waitForViewer, startSpinnerView, stopChild, check} = require('./browser.js');
const {readReplay} = require('./replay_reader.js');

const kCodes = {poses: 1, horizon: 2, frames: 3, lio_map: 4, occupancy: 5, plans: 6};

function args() {
  const a = {};
  for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
  for (const k of ['spinner-view', 'study']) if (!a[k]) throw new Error(`viewer_live_test: give --${k}`);
  return a;
}

// Every record as {name, t, index, message}, in time order (a layer's own order kept).
function liveMessages(replay) {
  const all = [];
  for (const name in kCodes) {
    replay.payloads[name].forEach((payload, index) => {
      const message = Buffer.alloc(4 + payload.length);
      message.writeUInt8(kCodes[name], 0);
      payload.copy(message, 4);
      all.push({name, t: replay[name][index].t, index, message});
    });
  }
  return all.sort((a, b) => a.t - b.t || a.index - b.index);
}

async function main() {
  const a = args();
  const replay = readReplay(path.join(a.study, 'replay'));
  const messages = liveMessages(replay);
  const halves = [messages.slice(0, Math.floor(messages.length / 2)), messages.slice(Math.floor(messages.length / 2))];
  const server = new WebSocketServer({host: '127.0.0.1', port: 0, path: '/live'});
  await new Promise((resolve) => server.on('listening', resolve));
  const liveUrl = `ws://127.0.0.1:${server.address().port}/live`;
  const clients = [];
  server.on('connection', (socket) => {
    const manifest = {...replay.manifest, live: true, layers: {}};
    for (const name in replay.manifest.layers) manifest.layers[name] = {...replay.manifest.layers[name], records: 0, bytes: 0};
    socket.send(JSON.stringify(manifest));
    clients.push(socket);
  });
  const send = (batch) => Promise.all(clients.map((s) => new Promise((resolve, reject) => {
    for (const m of batch) s.send(m.message, {binary: true});
    s.ping(undefined, undefined, (e) => (e ? reject(e) : resolve()));  // written after the batch
  })));
  const browser = await launch();
  let viewer = null;
  try {
    viewer = await startSpinnerView(a['spinner-view'], ['--live', liveUrl]);
    const {page, problems} = await openPage(browser);
    await page.goto(viewer.url);
    const error = await waitForViewer(page);
    check(error === null, `the live page shows an error: ${error}`);
    check(clients.length === 1, `${clients.length} clients connected, expected the page alone`);
    let sent = [];
    for (const half of halves) {
      await send(half);
      sent = sent.concat(half);
      const count = {};
      for (const name in kCodes) count[name] = sent.filter((m) => m.name === name).length;
      await page.waitForFunction((want) => {
        const r = spinnerViewer.stats().records;
        return Object.keys(want).every((k) => r[k] === want[k]);
      }, {timeout: 20000, polling: 50}, count).catch(async () => {
        const r = await page.evaluate(() => spinnerViewer.stats().records);
        throw new Error(`the page holds ${JSON.stringify(r)} after ${JSON.stringify(count)} were sent`);
      });
      const latest = sent[sent.length - 1].t;
      // Following: within an animation frame the view moves to the latest time.
      await page.waitForFunction((t) => spinnerViewer.time() === t, {timeout: 5000, polling: 50}, latest).catch(async () => {
        throw new Error(`live: the page shows t=${await page.evaluate(() => spinnerViewer.time())}, the latest record is t=${latest}`);
      });
      const lastPose = replay.poses[count.poses - 1];
      const pose = await page.evaluate(() => spinnerViewer.vehiclePose());
      const want = lastPose.true_p.every(Number.isFinite) ? lastPose.true_p : lastPose.est_p;
      check(pose.t === lastPose.t && pose.p.every((x, i) => Math.abs(x - want[i]) < 1e-5),
            `live: vehicle at t=${pose.t} ${pose.p}, the last pose sent is t=${lastPose.t} ${want}`);
      if (count.frames > 0) {
        const frame = replay.frames[count.frames - 1];
        const got = await page.evaluate(() => spinnerViewer.framePositions());
        const w = frame.deskewed.flat();
        check(got.frame_index === frame.frame_index, `live: frame ${got.frame_index} shown, the last sent is ${frame.frame_index}`);
        check(got.positions.every((x, i) => Math.abs(x - w[i]) < 1e-4), 'live: the frame\'s points are not the recorded ones');
      }
      console.log(`live: ${sent.length} of ${messages.length} records shown, following t=${latest}`);
    }
    // Scrubbing back stops following; playing up to the latest record follows again.
    const latest = sent[sent.length - 1].t;
    await page.evaluate((t) => spinnerViewer.setTime(t), latest - 0.5);
    check(!(await page.evaluate(() => spinnerViewer.stats().following)), 'live: still following after a seek back');
    await page.evaluate(() => { spinnerViewer.setSpeed(4); spinnerViewer.play(); });
    await page.waitForFunction((t) => spinnerViewer.stats().following && spinnerViewer.time() === t,
                               {timeout: 20000, polling: 50}, latest);
    console.log('live: a seek back stops following, playing to the end follows again');
    check(problems.length === 0, problems.join('\n'));
  } finally {
    if (viewer) stopChild(viewer.child);
    await browser.close();
    for (const s of clients) s.terminate();
    server.close();
  }
}

main().then(() => console.log('viewer_live_test: passed'), (e) => {
  console.error(`viewer_live_test: FAILED: ${e.message}`);
  process.exit(1);
});
