// `mocap live --replay BLOBS --realtime --web 0` (a run's blobs, 262 fps): the page takes in at
// least 50 updates a second, and every frame it takes in holds the markers the session's
// markers.csv gives for the frame it names. Meanwhile a second socket sends malformed messages:
// each is refused, nothing crashes, the pipeline keeps its rate; the page's record button starts
// the blob recording. Then the recording is viewed as a live folder.
import { existsSync, readFileSync } from 'node:fs';
import { check, compareMarkers, mocap, openPage, readMarkersCsv } from './browser.mjs';

const HOSTILE = ['{{{', '[1,2,3]', '{"type": "explode"}', '{"type": "record", "on": "yes"}', 'x'.repeat(70000),
  '{"type": "record"}', 'null', '"record"', '{"type": null}', '\u0000\u0001'];

export async function checkLivePage(browser, run, work) {
  const out = `${work}/live`;
  const live = mocap(['live', '--replay', `${run}/blobs.bin`, '--realtime', '--calib', `${run}/calibration.yaml`, '--out', out,
    '--web', '0', '--web-wait', '60', '--osc', 'off', '--control-port', '0']);
  const { page, errors } = await openPage(browser, await live.url, { width: 900, height: 560 });
  // Every frame the page takes in, as it shows it, and when.
  await page.evaluate(() => {
    window.shown = [];
    window.mocap.onFrame = (s) => window.shown.push({ ...s, at: performance.now() });
  });
  await page.click('button[data-tab=live]');
  await page.click('#record-start');
  // Malformed messages from a second socket of the page, while frames stream.
  const replies = await page.evaluate((hostile) => new Promise((resolve) => {
    const s = new WebSocket(`ws://${location.host}/ws`);
    const got = [];
    s.onmessage = (e) => {
      const m = JSON.parse(e.data);
      if (m.type === 'error') got.push(m.message);
      if (got.length === hostile.length) resolve(got);
    };
    s.onopen = () => { for (const h of hostile) s.send(h); };
    setTimeout(() => resolve(got), 2000);
  }), HOSTILE);
  check(replies.length === HOSTILE.length, `each of ${HOSTILE.length} malformed messages refused with a reason ("${replies[0]}" ...)`);
  const code = await live.exited;
  check(code === 0, `mocap live exited ${code}`);
  const shown = await page.evaluate(() => window.shown);
  // The rate over the stream's steady part (its first and last 0.2 s left out).
  const inner = shown.filter((s) => s.at > shown[0].at + 200 && s.at < shown[shown.length - 1].at - 200);
  const span = inner.length > 1 ? (inner[inner.length - 1].at - inner[0].at) / 1000 : 0;
  const rate = span > 0 ? (inner.length - 1) / span : 0;
  check(rate >= 50, `the page took in ${rate.toFixed(1)} updates per second from the 262 fps replay over ${span.toFixed(2)} s (>= 50)`);
  const csv = readMarkersCsv(`${out}/markers.csv`);
  let agree = 0, worst = 0;
  for (const s of shown) {
    const { same, worst: w } = compareMarkers(s.markers, csv.get(s.frameId) || []);
    if (same) ++agree;
    worst = Math.max(worst, w);
  }
  check(shown.length > 50 && agree === shown.length && worst <= 1e-4,
    `${agree} of ${shown.length} frames taken in hold markers.csv's markers of the frame they name (worst ${(worst * 1000).toFixed(4)} mm)`);
  const status = await page.textContent('#live-status');
  check(/latency \(ms\)/.test(status) && /frame sets lost/.test(status), 'the Live tab shows the stages\' latency and the frame sets lost');
  check(errors.length === 0, `no console error (${errors.length}: ${errors.slice(0, 3).join(' | ')})`);
  await page.close();
  const metrics = JSON.parse(readFileSync(`${out}/live_metrics.json`, 'utf8'));
  check(metrics.web.messages_refused === HOSTILE.length, `live_metrics.json: web.messages_refused ${metrics.web.messages_refused}`);
  check(metrics.fps > 0.95 * 262, `the pipeline kept the recording's rate: ${metrics.fps.toFixed(1)} sets per second (262)`);
  check(existsSync(`${out}/blobs.bin`), 'the page\'s record button started the blob recording (blobs.bin written)');

  // The recording, viewed afterwards: a live folder (its calibration written beside it).
  const viewer = mocap(['view', out, '--port', '0', '--seconds', '1']);
  await viewer.url.catch(() => {});
  check(/\(live, \d+ frames, 27 markers, 6 cameras\)/.test(viewer.output()), `mocap view reads the live recording: ${viewer.output().trim()}`);
  check((await viewer.exited) === 0, 'and stops after --seconds');
}
