#!/usr/bin/env node
// The viewer page in headless Chromium on a replay folder, served by spinner-view and as the
// self-contained HTML file it writes, opened from file://:
//
//   node viewer_page_test.js --spinner-view BIN --study DIR --work TMP
//
// DIR is a study's output folder holding replay/ (a generated one in ctest; any study's will
// do). For both ways of opening it:
//   - no console error, page error or failed request
//   - the scene holds the objects the replay calls for (the vehicle's parts, the paths, the
//     layers the manifest lists), and every layer's record count is the file's
//   - setTime(t), a click on the timeline's slider and a click on a plot put the vehicle at the
//     pose the file records for that time (the tests' own reader, replay_reader.js); play moves
//     the time on and pause stops it; the speed menu sets the speed; the follow camera aims at
//     the vehicle and the top camera looks down on it
//   - the map and the occupancy show as many points and voxels as the records up to t add
//   - the de-skew checkbox and setDeskew switch the frame's points between the recorded raw and
//     de-skewed positions, which differ
//   - a screenshot of the 3D view alone (the panels hidden) is not blank
// and a manifest of an unknown version and a layer file that ends inside a record are refused
// with a visible message naming them.

'use strict';
const fs = require('fs');
const path = require('path');
const {execFileSync} = require('child_process');
const {launch, openPage, waitForViewer, startSpinnerView, stopChild, screenshotSpread, check} = require('./browser.js');
const {readReplay, lastAt, expectedPose, expectedMapPoints, expectedVoxels} = require('./replay_reader.js');

function args() {
  const a = {};
  for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
  for (const k of ['spinner-view', 'study', 'work']) if (!a[k]) throw new Error(`viewer_page_test: give --${k}`);
  return a;
}

const maxAbs = (a, b) => Math.max(...a.map((x, i) => Math.abs(x - b[i])));

function checkPose(got, want, what) {
  check(got.t === want.t, `${what}: the vehicle shows the pose of t=${got.t}, the file's at that time is t=${want.t}`);
  check(maxAbs(got.p, want.p) < 1e-5, `${what}: vehicle at ${got.p}, recorded ${want.p}`);
  const n = Math.hypot(...want.q), q = want.q.map((x) => x / n);
  const dq = Math.min(maxAbs(got.q, q), maxAbs(got.q, q.map((x) => -x)));
  check(dq < 1e-5, `${what}: vehicle attitude ${got.q}, recorded ${q}`);
}

function expectedObjects(replay) {
  const names = ['vehicle', 'hub', 'mid360', 'path_truth', 'path_estimate', 'path_reference', 'frame', 'plan', 'horizon'];
  replay.manifest.vehicle.rotor_angles_rad.forEach((_, k) => names.push(`arm${k}`, `rotor${k}`, `propeller${k}`));
  if (replay.manifest.layers.lio_map) names.push('lio_map');
  if (replay.occupancy.some((r) => r.added.length > 0)) names.push('occupancy');
  return names;
}

async function checkViewer(page, problems, replay, what) {
  const error = await waitForViewer(page);
  check(error === null, `${what}: the page shows an error: ${error}`);
  const names = await page.evaluate(() => spinnerViewer.objectNames());
  for (const n of expectedObjects(replay)) check(names.includes(n), `${what}: no object "${n}" in the scene (${names})`);
  const stats = await page.evaluate(() => spinnerViewer.stats());
  for (const layer of ['poses', 'horizon', 'frames', 'lio_map', 'occupancy', 'plans']) {
    check(stats.records[layer] === replay[layer].length,
          `${what}: ${layer}: the page has ${stats.records[layer]} records, the file ${replay[layer].length}`);
  }
  const [t0, t1] = await page.evaluate(() => spinnerViewer.span());
  // setTime at times between records, on records and past the end.
  for (const u of [0, 0.137, 0.5, 0.731, 1]) {
    const t = t0 + u * (t1 - t0);
    const shown = await page.evaluate((x) => spinnerViewer.setTime(x), t);
    check(Math.abs(shown - t) < 1e-9, `${what}: setTime(${t}) shows ${shown}`);
    checkPose(await page.evaluate(() => spinnerViewer.vehiclePose()), expectedPose(replay, t), `${what}: setTime(${t})`);
    const s = (await page.evaluate(() => spinnerViewer.stats())).shown;
    check(s.map_points === expectedMapPoints(replay, t),
          `${what}: t=${t}: ${s.map_points} map points shown, the records up to t add ${expectedMapPoints(replay, t)}`);
    check(s.voxels === expectedVoxels(replay, t),
          `${what}: t=${t}: ${s.voxels} voxels shown, the records up to t leave ${expectedVoxels(replay, t)}`);
  }
  // The real slider: a click at 30 % of its width seeks there; the pose follows.
  const box = await (await page.$('#slider')).boundingBox();
  await page.mouse.click(box.x + 0.3 * box.width, box.y + box.height / 2);
  const tSlider = await page.evaluate(() => spinnerViewer.time());
  check(Math.abs(tSlider - (t0 + 0.3 * (t1 - t0))) < 0.05 * (t1 - t0),
        `${what}: a click at 30 % of the slider seeks to ${tSlider} of [${t0}, ${t1}]`);
  checkPose(await page.evaluate(() => spinnerViewer.vehiclePose()), expectedPose(replay, tSlider), `${what}: the slider at ${tSlider}`);
  // A click on a plot at 50 % of its width seeks to the middle of the span.
  const plot = await (await page.$('canvas.plot')).boundingBox();
  await page.mouse.click(plot.x + 0.5 * plot.width, plot.y + plot.height / 2);
  const tPlot = await page.evaluate(() => spinnerViewer.time());
  check(Math.abs(tPlot - (t0 + 0.5 * (t1 - t0))) < 0.02 * (t1 - t0),
        `${what}: a click at 50 % of a plot seeks to ${tPlot} of [${t0}, ${t1}]`);
  checkPose(await page.evaluate(() => spinnerViewer.vehiclePose()), expectedPose(replay, tPlot), `${what}: the plot click at ${tPlot}`);
  // Playing moves the time on, pausing stops it; the speed menu sets the speed.
  await page.select('#speed', '4');
  check(await page.evaluate(() => spinnerViewer.speed()) === 4, `${what}: the speed menu's 4x is not the speed`);
  await page.select('#speed', '0.25');  // slow enough not to reach the end before the pause
  check(await page.evaluate(() => spinnerViewer.speed()) === 0.25, `${what}: the speed menu's 0.25x is not the speed`);
  await page.evaluate((x) => spinnerViewer.setTime(x), t0);
  await page.click('#play');
  await page.waitForFunction((x) => spinnerViewer.time() > x, {timeout: 20000, polling: 50}, t0);
  await page.click('#play');
  check(!(await page.evaluate(() => spinnerViewer.playing())), `${what}: the play button did not pause`);
  const paused = await page.evaluate(() => spinnerViewer.time());
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  check(await page.evaluate(() => spinnerViewer.time()) === paused, `${what}: the time moves while paused`);
  checkPose(await page.evaluate(() => spinnerViewer.vehiclePose()), expectedPose(replay, paused), `${what}: paused at ${paused}`);
  // Camera modes: follow aims at the vehicle, top looks down on it.
  const tc = t0 + 0.4 * (t1 - t0);
  for (const mode of ['follow', 'top']) {
    await page.select('#camera', mode);
    await page.evaluate((x) => spinnerViewer.setTime(x), tc);
    const cam = await page.evaluate(() => spinnerViewer.cameraPose());
    const p = expectedPose(replay, tc).p;
    check(cam.mode === mode && maxAbs(cam.target, p) < 1e-5, `${what}: camera ${mode} aims at ${cam.target}, the vehicle is at ${p}`);
    if (mode === 'top') {
      check(Math.hypot(cam.position[0] - p[0], cam.position[1] - p[1]) < 0.01 && cam.position[2] > p[2] + 1,
            `${what}: camera top at ${cam.position}, not above the vehicle at ${p}`);
    }
  }
  await page.select('#camera', 'orbit');
  // De-skew: the frame shown at 60 % through the flight, both ways.
  const tf = t0 + 0.6 * (t1 - t0);
  await page.evaluate((x) => spinnerViewer.setTime(x), tf);
  const k = lastAt(replay.frames, tf);
  check(k >= 0, `${what}: no frame at t=${tf} to toggle`);
  const frame = replay.frames[k];
  const want = {raw: frame.raw.flat(), deskewed: frame.deskewed.flat()};
  const spread = maxAbs(want.raw, want.deskewed);
  check(spread > 0.01, `${what}: frame ${frame.frame_index}: raw and de-skewed differ by ${spread} m only`);
  for (const [how, on] of [['checkbox', false], ['checkbox', true], ['setDeskew', false], ['setDeskew', true]]) {
    if (how === 'checkbox') {
      const checked = await page.$eval('#deskew', (e) => e.checked);
      if (checked !== on) await page.click('#deskew');
    } else {
      await page.evaluate((x) => spinnerViewer.setDeskew(x), on);
    }
    const got = await page.evaluate(() => spinnerViewer.framePositions());
    check(got.frame_index === frame.frame_index, `${what}: frame ${got.frame_index} shown, the file's at t=${tf} is ${frame.frame_index}`);
    const w = on ? want.deskewed : want.raw;
    check(got.positions.length === w.length, `${what}: ${got.positions.length / 3} points shown, frame has ${w.length / 3}`);
    const err = maxAbs(got.positions, w);
    check(err < 1e-4, `${what}: ${how} ${on ? 'de-skewed' : 'raw'}: points ${err} m from the recorded ones`);
  }
  // Not blank: the 3D view alone.
  await page.evaluate((x) => {
    spinnerViewer.setTime(x);
    for (const id of ['bar', 'plots', 'legend']) document.getElementById(id).style.visibility = 'hidden';
  }, t0 + 0.45 * (t1 - t0));
  const sd = await screenshotSpread(page);
  check(sd > 8, `${what}: the 3D view's screenshot is blank (luminance spread ${sd.toFixed(2)} of 255)`);
  await page.evaluate(() => { for (const id of ['bar', 'plots', 'legend']) document.getElementById(id).style.visibility = ''; });
  check(problems.length === 0, `${what}: ${problems.join('\n')}`);
  console.log(`${what}: ok (load ${stats.loadMs.toFixed(0)} ms, screenshot spread ${sd.toFixed(1)})`);
}

async function main() {
  const a = args();
  const replayDir = path.join(a.study, 'replay');
  const replay = readReplay(replayDir);
  fs.mkdirSync(a.work, {recursive: true});
  const browser = await launch();
  const children = [];
  try {
    // Served.
    const served = await startSpinnerView(a['spinner-view'], [a.study]);
    children.push(served.child);
    let {page, problems} = await openPage(browser);
    await page.goto(served.url);
    await checkViewer(page, problems, replay, 'served');
    await page.close();
    // Self-contained, from disk.
    const html = path.join(a.work, 'replay.html');
    execFileSync(a['spinner-view'], [a.study, '--html', html]);
    ({page, problems} = await openPage(browser));
    await page.goto(`file://${html}`);
    await checkViewer(page, problems, replay, 'self-contained');
    await page.close();
    // An unknown version is refused, by name, on the page.
    const future = path.join(a.work, 'future');
    fs.mkdirSync(path.join(future, 'replay'), {recursive: true});
    fs.writeFileSync(path.join(future, 'replay', 'manifest.json'), JSON.stringify({...replay.manifest, version: 99}));
    const refused = await startSpinnerView(a['spinner-view'], [future]);
    children.push(refused.child);
    ({page, problems} = await openPage(browser));
    await page.goto(refused.url);
    const error = await waitForViewer(page);
    check(error && error.includes('version 99'), `version 99: the page says "${error}"`);
    const visible = await page.$eval('#message', (e) => !e.hidden && e.textContent);
    check(visible && visible.includes('version 99'), `version 99: the message box shows "${visible}"`);
    check(problems.length === 0, `version 99: ${problems.join('\n')}`);
    console.log('unknown version: refused on the page');
    // A layer's file that ends inside a record is refused, naming the file.
    const cut = path.join(a.work, 'truncated');
    fs.mkdirSync(path.join(cut, 'replay'), {recursive: true});
    for (const f of fs.readdirSync(replayDir)) fs.copyFileSync(path.join(replayDir, f), path.join(cut, 'replay', f));
    const frames = path.join(cut, 'replay', replay.manifest.layers.frames.file);
    fs.truncateSync(frames, fs.statSync(frames).size - 10);
    const truncated = await startSpinnerView(a['spinner-view'], [cut]);
    children.push(truncated.child);
    ({page, problems} = await openPage(browser));
    await page.goto(truncated.url);
    const cutError = await waitForViewer(page);
    check(cutError && cutError.includes(replay.manifest.layers.frames.file) && /needs \d+ bytes/.test(cutError),
          `a truncated frames file: the page says "${cutError}"`);
    check(problems.length === 0, `truncated: ${problems.join('\n')}`);
    console.log(`truncated file: refused on the page ("${cutError}")`);
  } finally {
    for (const c of children) stopChild(c);
    await browser.close();
  }
}

main().then(() => console.log('viewer_page_test: passed'), (e) => {
  console.error(`viewer_page_test: FAILED: ${e.message}`);
  process.exit(1);
});
