// `mocap view` on a run (the default scenario's): the page loads with no console error; it
// holds the run's frames; after seek(k) for random k it shows markers.csv's frame k (labels,
// states, positions to 0.1 mm); its cameras are calibration.yaml's; the 3D view is drawn; play
// advances the timeline; the camera panel draws the frame's detections. Then bad input: a
// folder that is not a run, a port in use.
import { execFileSync } from 'node:child_process';
import { mkdirSync, writeFileSync } from 'node:fs';
import { calibrationCentres, check, compareMarkers, draws, mocap, openPage, readMarkersCsv,
  screenshotContent } from './browser.mjs';

export async function checkRunPage(browser, run, work) {
  const csv = readMarkersCsv(`${run}/markers.csv`);
  const ids = [...csv.keys()];
  const server = mocap(['view', run, '--port', '0']);
  const url = await server.url;
  const { page, errors } = await openPage(browser, url);
  const frameCount = await page.evaluate(() => window.mocap.frameCount);
  check(frameCount === ids.length, `frameCount ${frameCount} = markers.csv's ${ids.length} frames`);

  const seed = Number(process.env.MOCAP_SEED || Date.now() % 100000);
  const draw = draws(seed);
  const picks = [0, ids.length - 1, ...Array.from({ length: 6 }, () => draw(ids.length))];
  for (const k of picks) {
    const shown = await page.evaluate((k) => { window.mocap.seek(k); return window.mocap.markers(); }, k);
    const { same, worst } = compareMarkers(shown, csv.get(ids[k]));
    check(same && worst <= 1e-4, `seek(${k}) (seed ${seed}): markers() = markers.csv frame ${ids[k]}` +
      ` (labels and states ${same ? 'agree' : 'differ'}, worst ${(worst * 1000).toFixed(4)} mm)`);
  }

  const cameras = await page.evaluate(() => window.mocap.cameras());
  const expected = calibrationCentres(`${run}/calibration.yaml`);
  let worst = cameras.length === expected.length ? 0 : Infinity;
  for (let c = 0; c < Math.min(cameras.length, expected.length); ++c) {
    if (cameras[c].name !== expected[c].name) worst = Infinity;
    worst = Math.max(worst, Math.hypot(...[0, 1, 2].map((i) => cameras[c].centre[i] - expected[c].centre[i])));
  }
  check(worst < 1e-6, `cameras() = calibration.yaml's ${expected.length} centres (worst ${worst} m)`);

  await page.evaluate(() => window.mocap.seek(Math.floor(window.mocap.frameCount / 2)));
  await page.waitForTimeout(300);
  const scene = await screenshotContent(page, await page.locator('#scene').screenshot());
  check(scene.share > 0.02 && scene.colours > 50,
    `the 3D view is drawn (${(scene.share * 100).toFixed(1)} % of it off the background, ${scene.colours} colours)`);
  await page.locator('body').screenshot({ path: `${work}/viewer.png` });

  await page.evaluate(() => window.mocap.seek(0));
  await page.waitForTimeout(200);
  const before = await page.locator('#timeline').screenshot();
  await page.evaluate(() => window.mocap.play());
  await page.waitForTimeout(1000);
  const after = await page.locator('#timeline').screenshot();
  const state = await page.evaluate(() => ({ frame: window.mocap.frame, scrub: Number(document.getElementById('scrub').value) }));
  check(state.frame > 0 && state.scrub === state.frame, `play advanced the timeline to frame ${state.frame} (scrub at ${state.scrub})`);
  check(!before.equals(after), 'the timeline\'s screenshot after play differs from the one before');
  // The panel's pictures, and the camera view of the frame shown: its detections (the run's
  // blobs.bin) and the markers reprojected.
  await page.click('button[data-tab=pictures]');
  await page.evaluate(() => window.mocap.pause());
  await page.click('button[data-tab=camera]');
  await page.waitForFunction(() => /reprojected/.test(document.getElementById('camera-note').textContent), null, { timeout: 10000 });
  const note = await page.textContent('#camera-note');
  const detections = Number((note.match(/(\d+) detections/) || [0, 0])[1]);
  check(detections > 0 && /\d+ markers reprojected/.test(note), `the camera panel drew the frame shown: "${note}"`);
  if (process.env.MOCAP_VIEWER_PICTURE) {
    await page.evaluate(() => window.mocap.seek(Math.floor(window.mocap.frameCount / 2)));
    await page.waitForTimeout(500);
    await page.screenshot({ path: process.env.MOCAP_VIEWER_PICTURE });
  }
  check(errors.length === 0, `no console error (${errors.length}: ${errors.slice(0, 3).join(' | ')})`);
  await page.close();

  // Bad input: a folder that is not a run; the port the viewer above holds.
  const empty = `${work}/not_a_run`;
  mkdirSync(empty);
  writeFileSync(`${empty}/notes.txt`, 'hello');
  const refused = mocap(['view', empty, '--port', '0']);
  const code = await refused.exited;
  check(code === 2 && /not a run, a live recording or a solve folder/.test(refused.output()),
    `a folder that is not a run: exit ${code}, "${refused.output().trim()}"`);
  const port = new URL(url).port;
  const second = mocap(['view', run, '--port', port]);
  const code2 = await second.exited;
  check(code2 === 2 && new RegExp(`--port ${port}: cannot listen`).test(second.output()),
    `a port in use: exit ${code2}, "${second.output().trim()}"`);
  server.proc.kill('SIGINT');
  check((await server.exited) === 0, 'the viewer stops on Ctrl-C with exit 0');
}
