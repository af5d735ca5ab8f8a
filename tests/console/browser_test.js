// The console page in headless Chromium (puppeteer-core), against a running pace-console, pace-server and two
// simulated robots (browser_test.sh starts them). Each check prints "ok - ..." or throws; what reached the
// robots is checked with pace-supervisor, i.e. through the Fleet API, not through the page.
// Usage: node browser_test.js --url URL --token T --server HOST:PORT --supervisor PACE_SUPERVISOR --work DIR
'use strict';

const fs = require('fs');
const path = require('path');
const {execFileSync} = require('child_process');
const puppeteer = require('puppeteer-core');

function option(name) {
  const i = process.argv.indexOf('--' + name);
  if (i < 0 || i + 1 >= process.argv.length) throw new Error(`missing --${name}`);
  return process.argv[i + 1];
}
const url = option('url');
const token = option('token');
const server = option('server');
const supervisor = option('supervisor');
const work = option('work');

function ok(cond, what) {
  if (!cond) throw new Error('FAIL: ' + what);
  console.log('ok - ' + what);
}

async function waitFor(page, fn, what, arg, timeout = 30000) {
  try {
    await page.waitForFunction(fn, {timeout, polling: 100}, arg);
  } catch (e) {
    const message = await page.$eval('#message', (m) => m.textContent).catch(() => '');
    throw new Error(`FAIL: timed out waiting for ${what} (page message: "${message}")`);
  }
  console.log('ok - ' + what);
}

// The robot's line of `pace-supervisor list`: what the Fleet service says about it.
function fleetLine(robotId) {
  const out = execFileSync(supervisor, ['--server', server, '--token', token, 'list'], {encoding: 'utf8'});
  return out.split('\n').find((l) => l.startsWith(robotId + ' ')) || '';
}

async function pollFleet(robotId, pred, what, timeoutMs = 20000) {
  const start = Date.now();
  let line = '';
  while (Date.now() - start < timeoutMs) {
    line = fleetLine(robotId);
    if (pred(line)) {
      console.log(`ok - ${what} (${Date.now() - start} ms to see it in pace-supervisor list)`);
      return line;
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`FAIL: ${what}: pace-supervisor list shows "${line}"`);
}

async function confirmDialog(page) {
  await page.waitForSelector('#confirm[open]', {timeout: 5000});
  await page.click('#confirm-yes');
  await page.waitForSelector('#confirm:not([open])', {timeout: 5000});
}

async function main() {
  const browser = await puppeteer.launch({
    executablePath: process.env.PACE_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--no-first-run',
           `--user-data-dir=${path.join(work, 'profile')}`],
  });
  const errors = [];
  try {
    const page = await browser.newPage();
    page.on('pageerror', (e) => errors.push(e.message));
    // Script errors only: the refusals this test provokes (401, 400) are logged as failed loads, by design.
    page.on('console', (m) => {
      if (m.type() === 'error' && !m.text().startsWith('Failed to load resource')) errors.push(m.text());
    });
    page.on('response', (r) => {
      if (r.status() === 404) errors.push('404 for ' + r.url());  // the page asks for nothing that is not there
    });
    await page.setViewport({width: 1400, height: 900});
    await page.goto(url, {waitUntil: 'load'});
    ok((await page.title()) === 'PaceForecaster console', 'the page loads');

    // A wrong token: refused with a message that says so, and nothing listed.
    await page.type('#token', 'not-the-token');
    await page.click('#connect');
    await waitFor(page, () => document.querySelector('#message').textContent.includes('refused the supervisor token'),
                  'a wrong token is refused with a clear message');
    ok((await page.$eval('#link-state', (b) => b.textContent)) === 'token refused', 'the link badge says so');
    ok((await page.$$('#fleet-rows tr')).length === 0, 'no robot is listed with a wrong token');

    // The right token: both robots, connected.
    await page.$eval('#token', (i) => { i.value = ''; });
    await page.type('#token', token);
    await page.click('#connect');
    await waitFor(page, () => {
      const rows = [...document.querySelectorAll('#fleet-rows tr')];
      return rows.length === 2 && rows.every((r) => r.querySelector('.c-link').textContent === 'connected');
    }, 'the fleet list shows both robots connected');
    ok((await page.$eval('#message', (m) => m.textContent)) === '', 'the refusal message is cleared');

    // The live map of robot-1: Level-1 pixels where the map is, then a forecast.
    await page.click('#fleet-rows tr[data-robot="robot-1"] .c-robot');
    await waitFor(page, () => window.paceConsole.stats().views >= 3, 'the map of robot-1 is drawn and refreshed');
    await waitFor(page, () => document.querySelector('#view-info').textContent.includes('forecast for observation'),
                  'the latest forecast is shown');
    const pixels = await page.$eval('#map', (c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      const count = {l1free: 0, l1occ: 0, l2: 0, near: 0};
      for (let i = 0; i < d.length; i += 4) {
        const [r, g, b] = [d[i], d[i + 1], d[i + 2]];
        const px = (i / 4) % c.width, py = Math.floor(i / 4 / c.width);
        const background = r === 58 && g === 63 && b === 71;
        if (r === 230 && g === 230 && b === 230) count.l1free++;
        if (r === 255 && g === 159 && b === 28) count.l1occ++;
        if ((r === 127 && g === 179 && b === 255) || (r === 193 && g === 60 && b === 255)) count.l2++;
        if (!background && Math.abs(px - c.width / 2) < 60 && Math.abs(py - c.height / 2) < 60) count.near++;
      }
      return count;
    });
    console.log('  canvas pixels: ' + JSON.stringify(pixels));
    // The robot stands in a 2 m corridor: at 2 px per 0.1 m cell its free Level-1 around it is thousands of
    // pixels, its walls hundreds.
    ok(pixels.l1free > 2000, `Level-1 free cells are drawn (${pixels.l1free} px)`);
    ok(pixels.l1occ > 200, `Level-1 walls are drawn (${pixels.l1occ} px)`);
    // The 120 x 120 px square round the robot: where the robot is least surrounded, at its start 1 m from
    // the corridor's closed end, it holds the 2 m corridor from 1 m behind to 3 m ahead: 80 x 40 px free
    // plus the walls, about 3400 px; further along, 120 x 40 px and more. Blank (no map drawn) is 0.
    ok(pixels.near > 3000, `the area around the robot is not blank (${pixels.near} of 14400 px)`);

    // A note: a nonsense text shows the parser's error and cannot be sent; a real one is parsed, then sent.
    await page.type('#note', 'flibber wobble');
    await waitFor(page, () => document.querySelector('#parse').textContent.includes('Not understood'),
                  "the parser's error is shown before sending");
    ok(await page.$eval('#send-note', (b) => b.disabled), 'a note that does not parse cannot be sent');
    await page.$eval('#note', (i) => { i.value = ''; });
    await page.type('#note', 'square left in 8 m');
    await waitFor(page, () => document.querySelector('#parse').textContent.startsWith('Understood as: left 3'),
                  'the parse is shown before sending');
    await waitFor(page, () => !document.querySelector('#send-note').disabled, 'a parsed note can be sent');
    await page.click('#send-note');
    await waitFor(page, () => document.querySelector('#note-result').textContent.startsWith('Sent to robot-1'),
                  'the page reports the note sent');
    const id = await page.$eval('#note-result', (d) => d.dataset.instructionId);
    await pollFleet('robot-1', (l) => l.includes(id + ':') && /DELIVERED|ACKNOWLEDGED/.test(l),
                    `note ${id} reached robot-1 (Fleet API)`);
    ok(!fleetLine('robot-2').includes(id), 'and not robot-2');

    // Emergency stop of robot-1, with confirmation; the state is visible, then released.
    await page.click('#stop-robot');
    await confirmDialog(page);
    await pollFleet('robot-1', (l) => / ON /.test(l), 'the emergency stop of robot-1 is engaged (Fleet API)');
    await waitFor(page, () => document.querySelector('#estop-state').textContent === 'E-STOP ENGAGED',
                  'the page shows it engaged');
    await waitFor(page, () => document.querySelector('#fleet-rows tr[data-robot="robot-1"] .c-state').textContent ===
                                  'E-STOP ENGAGED', 'the fleet list shows it engaged');
    ok(!/ ON /.test(fleetLine('robot-2')), 'robot-2 is not stopped');
    await page.click('#release-robot');
    await confirmDialog(page);
    await pollFleet('robot-1', (l) => l.length > 0 && !/ ON /.test(l), 'robot-1 released (Fleet API)');
    await waitFor(page, () => document.querySelector('#estop-state').textContent === 'released',
                  'the page shows it released');

    // Stop all: cancelling the confirmation changes nothing; confirming stops every robot; then release all.
    await page.click('#stop-all');
    await page.waitForSelector('#confirm[open]', {timeout: 5000});
    await page.click('#confirm-no');
    await new Promise((r) => setTimeout(r, 300));
    ok(!/ ON /.test(fleetLine('robot-1')) && !/ ON /.test(fleetLine('robot-2')), 'a cancelled STOP ALL stops nothing');
    await page.click('#stop-all');
    await confirmDialog(page);
    await pollFleet('robot-2', (l) => / ON /.test(l), 'STOP ALL engages robot-2 (Fleet API)');
    ok(/ ON /.test(fleetLine('robot-1')), 'and robot-1');
    await page.click('#release-all');
    await confirmDialog(page);
    await pollFleet('robot-2', (l) => l.length > 0 && !/ ON /.test(l), 'release all releases robot-2 (Fleet API)');

    // The screenshot: the fleet, the map with a forecast, the note just sent.
    await page.$eval('#message', (m) => { m.textContent = ''; m.className = ''; });
    await waitFor(page, () => window.paceConsole.stats().views >= 10, 'the map keeps refreshing');
    const shot = path.join(work, 'console.png');
    await page.screenshot({path: shot});
    ok(fs.statSync(shot).size > 10000, `screenshot saved: ${shot}`);
    const stats = await page.evaluate(() => window.paceConsole.stats());
    console.log(`  page draw time: p50 ${stats.p50_ms.toFixed(2)} ms, p95 ${stats.p95_ms.toFixed(2)} ms over ${stats.views} views`);
    ok(errors.length === 0, 'no script errors on the page' + (errors.length ? ': ' + errors.join('; ') : ''));
  } finally {
    await browser.close();
  }
}

main().then(() => console.log('ok'), (e) => {
  console.error(e.message);
  process.exit(1);
});
