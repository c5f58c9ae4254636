#!/usr/bin/env node
// The README's two viewer figures, made in headless Chromium as the tests drive it:
//
//   NODE_PATH=build/tests/tools/viewer/npm/node_modules \
//     node tools/viewer/screenshot.js --spinner-view build/bin/spinner-view --study DIR [--t T]
//          [--out docs/figures]
//
//   viewer_replay.png   the whole page at time T (default: 40 % through the flight), the camera
//                       behind and above the vehicle, the occupancy hidden: the vehicle,
//                       the paths, the map, the frame, the plan, the horizon, the plots
//   viewer_deskew.png   one LiDAR frame at T from above, raw (left) and de-skewed (right),
//                       the map and the occupancy hidden; the two halves joined by the browser's canvas
'use strict';
const fs = require('fs');
const path = require('path');
const {launch, openPage, waitForViewer, startSpinnerView, stopChild} = require('../../tests/tools/viewer/browser.js');

function args() {
  const a = {out: 'docs/figures'};
  for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
  for (const k of ['spinner-view', 'study']) if (!a[k]) throw new Error(`screenshot: give --${k}`);
  return a;
}

async function main() {
  const a = args();
  fs.mkdirSync(a.out, {recursive: true});
  const served = await startSpinnerView(a['spinner-view'], [a.study]);
  const browser = await launch();
  try {
    const {page, problems} = await openPage(browser, {width: 1280, height: 760});
    await page.goto(served.url);
    const error = await waitForViewer(page, 120000);
    if (error) throw new Error(error);
    const [t0, t1] = await page.evaluate(() => spinnerViewer.span());
    const t = a.t !== undefined ? Number(a.t) : t0 + 0.4 * (t1 - t0);
    // The camera about the vehicle where it is at t (behind it, above, looking down at it).
    const p = await page.evaluate((x) => {
      spinnerViewer.setTime(x);
      return spinnerViewer.vehiclePose().p;
    }, t);
    // The occupancy voxels (the ground's among them) would hide the rest: the map's points show
    // the same surfaces.
    await page.evaluate((q) => {
      spinnerViewer.setVisible('occupancy', false);
      spinnerViewer.lookAt([q[0] - 5, q[1] - 7, q[2] + 5], [q[0] + 1, q[1] + 1.5, q[2] - 0.5]);
    }, p);
    const overview = path.join(a.out, 'viewer_replay.png');
    await page.screenshot({path: overview});
    // From above, the LiDAR frame alone (the map and the occupancy hidden): the walls it hits.
    await page.evaluate(() => {
      for (const n of ['occupancy', 'lio_map']) spinnerViewer.setVisible(n, false);
      for (const id of ['plots']) document.getElementById(id).style.visibility = 'hidden';
    });
    await page.evaluate((q) => spinnerViewer.lookAt([q[0], q[1] - 0.01, q[2] + 15], [q[0], q[1], q[2]]), p);
    const halves = [];
    for (const on of [false, true]) {
      await page.evaluate((x) => spinnerViewer.setDeskew(x), on);
      halves.push(await page.screenshot({encoding: 'base64', clip: {x: 280, y: 40, width: 720, height: 680}}));
    }
    const joined = await page.evaluate(async (pngs) => {
      const imgs = await Promise.all(pngs.map(async (b) => createImageBitmap(await (await fetch(`data:image/png;base64,${b}`)).blob())));
      const c = new OffscreenCanvas(imgs[0].width * 2 + 8, imgs[0].height);
      const g = c.getContext('2d');
      g.fillStyle = '#ffffff';
      g.fillRect(0, 0, c.width, c.height);
      imgs.forEach((im, k) => g.drawImage(im, k * (im.width + 8), 0));
      g.font = 'bold 22px sans-serif';
      g.fillStyle = '#222';
      g.fillText('raw (the pose at the frame\'s end)', 16, 64);
      g.fillText('de-skewed (each point its own pose)', imgs[0].width + 24, 64);
      const blob = await c.convertToBlob({type: 'image/png'});
      const bytes = new Uint8Array(await blob.arrayBuffer());
      let s = '';
      for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
      return btoa(s);
    }, halves);
    const deskew = path.join(a.out, 'viewer_deskew.png');
    fs.writeFileSync(deskew, Buffer.from(joined, 'base64'));
    if (problems.length) throw new Error(problems.join('\n'));
    console.log(`screenshot: wrote ${overview} and ${deskew} at t=${t.toFixed(2)} s`);
  } finally {
    stopChild(served.child);
    await browser.close();
  }
}

main().catch((e) => {
  console.error(`screenshot: ${e.message}`);
  process.exit(1);
});
