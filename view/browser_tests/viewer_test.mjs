// The viewer in a real browser (headless chromium through playwright-core), on one run of the
// default scenario: the run's page (run_page.mjs), then the same page fed live from a replay of
// the run's blobs (live_page.mjs). MOCAP_SEED repeats a draw; MOCAP_VIEWER_PICTURE saves the
// page's picture (the README's).
import { execFileSync } from 'node:child_process';
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { bin, check, finish, launchBrowser, root } from './browser.mjs';
import { checkLivePage } from './live_page.mjs';
import { checkRunPage } from './run_page.mjs';

const work = mkdtempSync(`${tmpdir()}/viewer_test_`);
const run = `${work}/default`;
// The default scenario, whole; the tracker on the true calibration (the wand session would add
// 20 s and change nothing the page shows).
try {
  execFileSync(`${bin}/mocap`, ['run', `${root}/scenarios/default.yaml`, '--out', run, '--calibration', 'truth'],
    { stdio: ['ignore', 'ignore', 'inherit'] });
} catch (e) {
  check(e.status === 3, `mocap run wrote the run (exit ${e.status})`);
}
const browser = await launchBrowser();
try {
  await checkRunPage(browser, run, work);
  await checkLivePage(browser, run, work);
} finally {
  await browser.close();
}
finish();
