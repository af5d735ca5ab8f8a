// Measures the console page under a fleet (measure_console.sh starts it): the page's draw time and whether it
// keeps up with the selected robot's observations and the fleet refresh, and the round trip of a note from
// the page through pace-console to pace-server's answer. Prints one JSON line. Not a pass/fail test.
// Usage: node measure.js --url URL --token T --robots N --seconds S --hz H --work DIR
'use strict';

const path = require('path');
const puppeteer = require('puppeteer-core');

function option(name) {
  const i = process.argv.indexOf('--' + name);
  if (i < 0 || i + 1 >= process.argv.length) throw new Error(`missing --${name}`);
  return process.argv[i + 1];
}

async function main() {
  const url = option('url'), token = option('token'), work = option('work');
  const robots = Number(option('robots')), seconds = Number(option('seconds')), hz = option('hz');
  const browser = await puppeteer.launch({
    executablePath: process.env.PACE_CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--no-first-run',
           `--user-data-dir=${path.join(work, 'profile')}`],
  });
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1400, height: 900});
    await page.goto(url, {waitUntil: 'load'});
    await page.select('#rate', hz);
    await page.type('#token', token);
    await page.click('#connect');
    await page.waitForFunction((n) => document.querySelectorAll('#fleet-rows tr').length === n,
                               {timeout: 30000}, robots);
    await page.click('#fleet-rows tr .c-robot');
    await page.waitForFunction(() => window.paceConsole.stats().views >= 3, {timeout: 30000});
    const before = await page.evaluate(() => window.paceConsole.stats());
    const t0 = Date.now();
    await new Promise((r) => setTimeout(r, seconds * 1000));
    const after = await page.evaluate(() => window.paceConsole.stats());
    const elapsed = (Date.now() - t0) / 1000;
    // Notes: one after another, spread over the robots (each keeps at most 8 pending), the page's own fetch.
    const ids = await page.$$eval('#fleet-rows tr', (rows) => rows.map((r) => r.dataset.robot));
    const notes = await page.evaluate(async (ids, token) => {
      const out = [];
      for (let i = 0; i < 6 * ids.length; ++i) {
        const t = performance.now();
        const r = await fetch('/api/robots/' + encodeURIComponent(ids[i % ids.length]) + '/notes', {
          method: 'POST',
          headers: {Authorization: 'Bearer ' + token, 'Content-Type': 'application/json'},
          body: JSON.stringify({text: 'easy left in 30 m', ttl_s: 5}),
        });
        await r.json();
        if (r.ok) out.push(performance.now() - t);
      }
      return out.sort((a, b) => a - b);
    }, ids, token);
    const q = (a, p) => a[Math.min(a.length - 1, Math.ceil(p * a.length) - 1)];
    console.log(JSON.stringify({
      seconds: Number(elapsed.toFixed(1)),
      views_per_s: Number(((after.views - before.views) / elapsed).toFixed(2)),
      observations_per_s: Number(((after.sequence - before.sequence) / elapsed).toFixed(2)),
      fleet_events_per_s: Number(((after.fleets - before.fleets) / elapsed).toFixed(2)),
      draw_p50_ms: Number(after.p50_ms.toFixed(2)),
      draw_p95_ms: Number(after.p95_ms.toFixed(2)),
      notes: notes.length,
      note_p50_ms: Number(q(notes, 0.5).toFixed(1)),
      note_p99_ms: Number(q(notes, 0.99).toFixed(1)),
      note_max_ms: Number(notes[notes.length - 1].toFixed(1)),
    }));
  } finally {
    await browser.close();
  }
}

main().catch((e) => { console.error(e.message); process.exit(1); });
