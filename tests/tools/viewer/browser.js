// What the viewer's browser tests share: Debian's Chromium started headless by puppeteer-core
// (never a browser puppeteer downloads), a page that records every console error, page error and
// failed request, spinner-view started and stopped by its pid, and a screenshot's pixel spread.
//
//   launch()                        Chromium with the flags this machine needs (no background
//                                   networking: the network is closed) and a fresh profile
//   openPage(browser)               a page and its `problems` list
//   startSpinnerView(bin, args)     the child and the URL it printed (bounded wait)
//   screenshotSpread(page)          the standard deviation of the screenshot's luminance, 0-255,
//                                   decoded by the browser from the PNG puppeteer captured
//   check(cond, what)               throws Error(what) unless cond

'use strict';
const {spawn} = require('child_process');
const fs = require('fs');
const os = require('os');
const path = require('path');
const puppeteer = require('puppeteer-core');

const kChromium = process.env.SPINNER_CHROMIUM || '/usr/bin/chromium';

async function launch() {
  if (!fs.existsSync(kChromium)) throw new Error(`${kChromium} is not there (scripts/run installs chromium)`);
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'spinner-viewer-chromium-'));
  const browser = await puppeteer.launch({
    executablePath: kChromium, headless: true, userDataDir: profile,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           // WebGL on the CPU (SwiftShader): there is no GPU.
           '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  const close = browser.close.bind(browser);
  browser.close = async () => {
    await close();
    fs.rmSync(profile, {recursive: true, force: true});
  };
  return browser;
}

async function openPage(browser, {width = 1200, height = 760} = {}) {
  const page = await browser.newPage();
  await page.setViewport({width, height});
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url().slice(0, 120)} ${r.failure()?.errorText}`));
  page.on('response', (r) => { if (r.status() >= 400) problems.push(`HTTP ${r.status()} for ${r.url()}`); });
  return {page, problems};
}

// Waits for the viewer's test API to be ready (or to have shown an error).
async function waitForViewer(page, timeout_ms = 30000) {
  await page.waitForFunction('window.spinnerViewer && (window.spinnerViewer.ready || window.spinnerViewer.error)',
                             {timeout: timeout_ms});
  return page.evaluate(() => window.spinnerViewer.error);
}

function startSpinnerView(bin, args, timeout_ms = 20000) {
  const child = spawn(bin, args, {stdio: ['ignore', 'pipe', 'pipe']});
  let out = '', err = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => {
      child.kill('SIGTERM');
      reject(new Error(`spinner-view ${args.join(' ')} printed no URL in ${timeout_ms} ms: ${out}${err}`));
    }, timeout_ms);
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/(http:\/\/127\.0\.0\.1:\d+\/\S*)/);
      if (m) { clearTimeout(timer); resolve({child, url: m[1]}); }
    });
    child.stderr.on('data', (d) => { err += d; });
    child.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`spinner-view ${args.join(' ')} exited with ${code}: ${out}${err}`));
    });
  });
}

function stopChild(child) {
  if (child.exitCode === null && child.signalCode === null) process.kill(child.pid, 'SIGTERM');
}

async function screenshotSpread(page) {
  const png = await page.screenshot({encoding: 'base64', type: 'png'});
  return page.evaluate(async (b64) => {
    const img = await createImageBitmap(await (await fetch(`data:image/png;base64,${b64}`)).blob());
    const canvas = new OffscreenCanvas(img.width, img.height);
    const g = canvas.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, img.width, img.height).data;
    let sum = 0, sum2 = 0;
    const n = d.length / 4;
    for (let i = 0; i < d.length; i += 4) {
      const y = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
      sum += y;
      sum2 += y * y;
    }
    return Math.sqrt(Math.max(0, sum2 / n - (sum / n) ** 2));
  }, png);
}

function check(cond, what) {
  if (!cond) throw new Error(what);
}

module.exports = {launch, openPage, waitForViewer, startSpinnerView, stopChild, screenshotSpread, check};
