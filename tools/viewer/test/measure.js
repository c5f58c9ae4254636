#!/usr/bin/env node
// Measures the viewer on a replay of docs/replay.md's default size (a measurement, not a test):
//
//   NODE_PATH=build/tests/tools/viewer/npm/node_modules \
//     node tools/viewer/test/measure.js --spinner-view build/bin/spinner-view --study DIR
//          [--make-seconds 100] [--runs 3] [--play-seconds 5]
//
// With --make-seconds, DIR is first written by make_replay.js at the defaults (100 Hz poses,
// 10 Hz frames of 2000 points, 20 Hz horizons, a map growing 2200 points a second).
//   size      the replay folder's bytes
//   load      the page's stats().loadMs (navigation start to the replay shown) in headless
//             Chromium, each run in a fresh page; the phases: modules evaluated, replay fetched
//             and decoded, scene built, first frame drawn
//   playback  animation frames a second (the page's count over its last second) while playing at
//             1x near the end, where the map and the frame show the most points, with the camera
//             still (orbit) and moving with the vehicle (follow)
// Chromium is started as the tests start it (tests/tools/viewer/browser.js).

'use strict';
const fs = require('fs');
const path = require('path');
const {execFileSync} = require('child_process');
const {launch, openPage, waitForViewer, startSpinnerView, stopChild} = require('../../../tests/tools/viewer/browser.js');

function args() {
  const a = {runs: '3', 'play-seconds': '5'};
  for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
  for (const k of ['spinner-view', 'study']) if (!a[k]) throw new Error(`measure: give --${k}`);
  return a;
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function main() {
  const a = args();
  if (a['make-seconds']) {
    execFileSync(process.execPath, [path.join(__dirname, 'make_replay.js'), a.study, '--seconds', a['make-seconds'],
                                    '--map-points-per-s', '2200'], {stdio: 'inherit'});
  }
  const dir = path.join(a.study, 'replay');
  let bytes = 0;
  for (const f of fs.readdirSync(dir)) bytes += fs.statSync(path.join(dir, f)).size;
  console.log(`size: ${(bytes / 1e6).toFixed(1)} MB in ${dir}; load average ${require('os').loadavg().map((x) => x.toFixed(1)).join(' ')}`);
  const served = await startSpinnerView(a['spinner-view'], [a.study]);
  const browser = await launch();
  try {
    for (let run = 0; run < Number(a.runs); ++run) {
      const {page, problems} = await openPage(browser);
      await page.goto(served.url);
      const error = await waitForViewer(page, 120000);
      if (error) throw new Error(error);
      const s = await page.evaluate(() => spinnerViewer.stats());
      const p = s.phases;
      console.log(`load run ${run + 1}: ${s.loadMs.toFixed(0)} ms (modules ${p.modules.toFixed(0)}, ` +
                  `fetched and decoded ${p.loaded.toFixed(0)}, built ${p.built.toFixed(0)}, shown ${p.shown.toFixed(0)})` +
                  (problems.length ? ` problems: ${problems.join('; ')}` : ''));
      if (run === Number(a.runs) - 1) {
        const [, t1] = await page.evaluate(() => spinnerViewer.span());
        const from = t1 - Number(a['play-seconds']) - 1.5;
        // orbit: a still camera, the layer cache redraws when the map grows (1 Hz); follow: the
        // camera moves every frame, so the cache redraws every frame.
        for (const mode of ['orbit', 'follow']) {
          await page.evaluate((t, m) => {
            spinnerViewer.setCamera(m);
            spinnerViewer.setTime(t);
            spinnerViewer.setSpeed(1);
            spinnerViewer.play();
          }, from, mode);
          await sleep(1500);
          const fps = [];
          let st = null;
          for (let k = 0; k < Number(a['play-seconds']); ++k) {
            await sleep(1000);
            st = await page.evaluate(() => spinnerViewer.stats());
            fps.push(st.fps);
          }
          const sh = st.shown;
          console.log(`playback at 1x, camera ${mode}, over [${from.toFixed(1)}, ${t1.toFixed(1)}] s: ` +
                      `${fps.map((f) => f.toFixed(1)).join(', ')} frames/s (page code ${st.tickMs.toFixed(1)} ms a frame), ` +
                      `${sh.points} points shown (map ${sh.map_points}, frame ${sh.frame_points}), ${sh.voxels} voxels`);
        }
      }
      await page.close();
    }
  } finally {
    stopChild(served.child);
    await browser.close();
  }
}

main().catch((e) => {
  console.error(`measure: ${e.message}`);
  process.exit(1);
});
