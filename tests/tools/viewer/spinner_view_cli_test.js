#!/usr/bin/env node
// spinner-view's command line, no browser:
//
//   node spinner_view_cli_test.js --spinner-view BIN --study DIR --work TMP
//
//   - a folder without replay/manifest.json, a bad --port, a port already taken and a bad --live
//     URL exit with status 2 and a message naming what is wrong
//   - served, it prints a loopback URL under which the page, three.js and every file of
//     DIR/replay come back byte for byte, and nothing outside the replay folder
//   - --html writes one file that names no http(s) address (it opens with no network), holds
//     every layer's file (base64) and maps every module of the importmap to a data: URL

'use strict';
const fs = require('fs');
const http = require('http');
const net = require('net');
const path = require('path');
const {spawn, spawnSync} = require('child_process');

function args() {
  const a = {};
  for (let i = 2; i < process.argv.length; i += 2) a[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
  for (const k of ['spinner-view', 'study', 'work']) if (!a[k]) throw new Error(`spinner_view_cli_test: give --${k}`);
  return a;
}

function check(cond, what) { if (!cond) throw new Error(what); }

function refused(bin, argv, pattern) {
  const r = spawnSync(bin, argv, {encoding: 'utf8', timeout: 20000});
  check(r.status === 2, `spinner-view ${argv.join(' ')}: exit status ${r.status}, expected 2 (${r.stderr})`);
  check(pattern.test(r.stderr), `spinner-view ${argv.join(' ')}: says "${r.stderr.trim()}", expected ${pattern}`);
}

function get(url) {
  return new Promise((resolve, reject) => {
    http.get(url, (res) => {
      const chunks = [];
      res.on('data', (c) => chunks.push(c));
      res.on('end', () => resolve({status: res.statusCode, body: Buffer.concat(chunks)}));
    }).on('error', reject);
  });
}

async function main() {
  const a = args();
  const bin = a['spinner-view'];
  fs.mkdirSync(a.work, {recursive: true});
  const empty = path.join(a.work, 'empty');
  fs.mkdirSync(empty, {recursive: true});
  refused(bin, [empty], /empty has no replay\/manifest\.json/);
  refused(bin, [path.join(a.work, 'missing')], /missing is not a folder/);
  refused(bin, [replay(a)], /it is a replay folder itself: give the folder that holds it/);
  refused(bin, [a.study, '--port', 'eighty'], /--port: "eighty" is not a port/);
  refused(bin, [a.study, '--port', '70000'], /--port: "70000" is not a port/);
  refused(bin, ['--live', 'http://127.0.0.1:1/live'], /--live: "http:\/\/127\.0\.0\.1:1\/live" is not a WebSocket URL/);
  refused(bin, [], /give a study folder/);
  const taken = net.createServer();
  await new Promise((resolve) => taken.listen(0, '127.0.0.1', resolve));
  refused(bin, [a.study, '--port', String(taken.address().port)], new RegExp(`cannot listen on 127\\.0\\.0\\.1:${taken.address().port}`));
  taken.close();

  // Served: the page and the replay, byte for byte.
  const child = spawn(bin, [a.study], {stdio: ['ignore', 'pipe', 'pipe']});
  try {
    const url = await new Promise((resolve, reject) => {
      let out = '';
      const timer = setTimeout(() => reject(new Error(`no URL printed: ${out}`)), 20000);
      child.stdout.on('data', (d) => {
        out += d;
        const m = out.match(/(http:\/\/127\.0\.0\.1:\d+\/)/);
        if (m) { clearTimeout(timer); resolve(m[1]); }
      });
      child.on('exit', (code) => reject(new Error(`spinner-view exited with ${code}`)));
    });
    const index = await get(url);
    check(index.status === 200 && /<script type="importmap">/.test(index.body), `${url}: no page (${index.status})`);
    const three = await get(`${url}vendor/three.module.js`);
    check(three.status === 200 && three.body.length > 100000, `${url}vendor/three.module.js: ${three.status}`);
    for (const name of fs.readdirSync(replay(a))) {
      const r = await get(`${url}replay/${name}`);
      check(r.status === 200 && r.body.equals(fs.readFileSync(path.join(replay(a), name))), `${url}replay/${name} differs from the file`);
    }
    const outside = await get(`${url}replay/%2e%2e/%2e%2e/replay/manifest.json`);
    check(outside.status === 200, 'a path with .. words is read inside the replay folder');
    const escape = await get(`${url}replay/..%2f..%2fetc%2fpasswd`);
    check(escape.status === 404, `a path out of the replay folder: HTTP ${escape.status}`);
  } finally {
    if (child.exitCode === null) process.kill(child.pid, 'SIGTERM');
  }

  // Self-contained.
  const file = path.join(a.work, 'replay.html');
  const r = spawnSync(bin, [a.study, '--html', file], {encoding: 'utf8', timeout: 60000});
  check(r.status === 0, `--html: exit status ${r.status}: ${r.stderr}`);
  const html = fs.readFileSync(file, 'utf8');
  check(!/(src|href)="https?:/.test(html) && !/"https?:\/\//.test(html.replace(/data:[^"]*/g, '')),
        '--html: the file refers to a network address');
  const manifest = JSON.parse(fs.readFileSync(path.join(replay(a), 'manifest.json'), 'utf8'));
  for (const name in manifest.layers) {
    const f = manifest.layers[name].file;
    const m = html.match(new RegExp(`<script type="application/octet-stream" id="replay:${f}">([^<]*)</script>`));
    check(m && Buffer.from(m[1], 'base64').equals(fs.readFileSync(path.join(replay(a), f))), `--html: ${f} is not inlined as it is`);
  }
  const imports = JSON.parse(html.match(/<script type="importmap">(.*?)<\/script>/s)[1]).imports;
  for (const k of ['three', 'three/core', 'three/addons/controls/OrbitControls.js', 'spinner/main.js']) {
    check(imports[k] && imports[k].startsWith('data:text/javascript;base64,'), `--html: the importmap's "${k}" is not inlined`);
  }
  console.log(`spinner_view_cli_test: passed (--html: ${html.length} bytes)`);
}

function replay(a) { return path.join(a.study, 'replay'); }

main().catch((e) => {
  console.error(`spinner_view_cli_test: FAILED: ${e.message}`);
  process.exit(1);
});
