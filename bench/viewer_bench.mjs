// The viewer's benchmark (docs/viewer.md):
//  1. the page's frame rate in headless chromium with the default run playing at 1x, from
//     Chromium's own frame timing (the requestAnimationFrame timestamps), at two window sizes;
//  2. what `--web` costs the live pipeline: the default run's blobs (blobs.bin) replayed (as fast as
//     they go, and at their 262 fps) without --web, with --web and no page, and with a page
//     connected; sets per second and the pipeline's p99 (live_metrics.json), medians of
//     REPEATS runs each, all in this one session.
// Run: node bench/viewer_bench.mjs [WORK_DIR] [REPEATS]   (WORK_DIR keeps the run and recording)
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import { bin, launchBrowser, mocap, openPage, root } from '../view/browser_tests/browser.mjs';

const work = process.argv[2] || '/tmp/viewer_bench';
const repeats = Number(process.argv[3] || 3);
mkdirSync(work, { recursive: true });
const quiet = { stdio: ['ignore', 'ignore', 'inherit'] };
const median = (v) => { const s = [...v].sort((a, b) => a - b); return s[Math.floor((s.length - 1) / 2)]; };

if (!existsSync(`${work}/run/markers.csv`)) {
  try {
    execFileSync(`${bin}/mocap`, ['run', `${root}/scenarios/default.yaml`, '--out', `${work}/run`, '--calibration', 'truth'], quiet);
  } catch (e) { if (e.status !== 3) throw e; }
}
const browser = await launchBrowser();
console.log('| window | frames timed | median frame interval (ms) | p95 (ms) | page fps |');
console.log('|---|---|---|---|---|');
const viewer = mocap(['view', `${work}/run`, '--port', '0']);
const url = await viewer.url;
for (const viewport of [{ width: 1280, height: 720 }, { width: 1920, height: 1080 }]) {
  const { page } = await openPage(browser, url, viewport);
  const times = await page.evaluate(() => new Promise((resolve) => {
    window.mocap.seek(0);
    window.mocap.play();
    const stamps = [];
    const tick = (t) => { stamps.push(t); if (window.mocap.playing) requestAnimationFrame(tick); else resolve(stamps); };
    requestAnimationFrame(tick);
  }));
  const gaps = times.slice(1).map((t, i) => t - times[i]);
  const sorted = [...gaps].sort((a, b) => a - b);
  console.log(`| ${viewport.width} x ${viewport.height} | ${gaps.length} | ${median(gaps).toFixed(2)} | ` +
    `${sorted[Math.floor(0.95 * (sorted.length - 1))].toFixed(2)} | ${(1000 / median(gaps)).toFixed(1)} |`);
  await page.close();
}
viewer.proc.kill('SIGINT');
await viewer.exited;

async function replay(mode, realtime) {
  const out = `${work}/live_${mode}`;
  const args = ['live', '--replay', `${work}/run/blobs.bin`, '--calib', `${work}/run/calibration.yaml`, '--out', out,
    '--osc', 'off', '--control-port', '0', ...(realtime ? ['--realtime'] : [])];
  if (mode !== 'off') args.push('--web', '0', ...(mode === 'page' ? ['--web-wait', '60'] : []));
  const live = mocap(args);
  let page = null;
  if (mode === 'page') page = (await openPage(browser, await live.url, { width: 1280, height: 720 })).page;
  const code = await live.exited;
  if (code !== 0) throw new Error(`mocap live exited ${code}: ${live.output()}`);
  if (page) await page.close();
  const m = JSON.parse(readFileSync(`${out}/live_metrics.json`, 'utf8'));
  return { fps: m.fps, p99: m.stages.pipeline.p99_ms, median: m.stages.pipeline.median_ms, sent: m.web ? m.web.updates_sent : 0 };
}

console.log('\n| replay | --web | sets per second | pipeline median (ms) | pipeline p99 (ms) | updates sent |');
console.log('|---|---|---|---|---|---|');
for (const realtime of [false, true]) {
  for (const mode of ['off', 'no page', 'page']) {
    const runs = [];
    for (let r = 0; r < repeats; ++r) runs.push(await replay(mode, realtime));
    console.log(`| ${realtime ? '262 fps' : 'as fast as it goes'} | ${mode === 'off' ? 'off' : mode === 'page' ? 'on, a page connected' : 'on, no page'} | ` +
      `${median(runs.map((r) => r.fps)).toFixed(1)} | ${median(runs.map((r) => r.median)).toFixed(3)} | ` +
      `${median(runs.map((r) => r.p99)).toFixed(3)} | ${median(runs.map((r) => r.sent))} |`);
  }
}
await browser.close();
