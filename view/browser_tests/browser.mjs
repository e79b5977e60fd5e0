// What the viewer's browser tests share: Debian's chromium through playwright-core, mocap's
// commands as child processes, and independent readers of the files the page must agree with.
import { spawn } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { chromium } from '../../tools/web/node_modules/playwright-core/index.mjs';

export const root = process.env.MOCAP_ROOT || new URL('../..', import.meta.url).pathname;
export const bin = process.env.MOCAP_BIN || `${root}/build/bin`;

let failures = 0;
export function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) ++failures;
}
export function finish() {
  console.log(failures ? `${failures} check(s) failed` : 'all checks passed');
  process.exit(failures ? 1 : 0);
}

// Headless chromium; WebGL on the CPU (SwiftShader), as on a machine with no GPU.
export async function launchBrowser() {
  return chromium.launch({
    executablePath: process.env.MOCAP_CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
  });
}

// A page that records every console error and uncaught exception.
export async function openPage(browser, url, viewport = { width: 1400, height: 820 }) {
  const page = await browser.newPage({ viewport });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(e.message));
  await page.goto(url);
  await page.waitForFunction(() => window.mocap && window.mocap.ready, null, { timeout: 60000 });
  return { page, errors };
}

// `mocap ARGS...`: its output, its exit, and the URL it prints once it serves.
export function mocap(args) {
  const proc = spawn(`${bin}/mocap`, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let output = '';
  const seen = [];
  const collect = (d) => {
    output += d;
    for (const w of seen) w();
  };
  proc.stdout.on('data', collect);
  proc.stderr.on('data', collect);
  const exited = new Promise((resolve) => proc.on('exit', (code) => resolve(code)));
  const url = new Promise((resolve, reject) => {
    const look = () => {
      const m = output.match(/(http:\/\/[^\s]+\/)/);
      if (m) resolve(m[1]);
    };
    seen.push(look);
    exited.then((code) => reject(new Error(`mocap ${args.join(' ')} exited ${code} before serving:\n${output}`)));
  });
  url.catch(() => {});  // a command meant to fail never serves; awaiting url still throws
  return { proc, url, exited, output: () => output };
}

// markers.csv, read on its own: frame id -> [{label, state, position|null}] in file order.
export function readMarkersCsv(path) {
  const lines = readFileSync(path, 'utf8').trim().split('\n');
  const header = lines[0].split(',');
  const col = (name) => header.indexOf(name);
  const frames = new Map();
  for (const line of lines.slice(1)) {
    const f = line.split(',');
    const id = Number(f[col('frame')]);
    if (!frames.has(id)) frames.set(id, []);
    const x = f[col('x_m')];
    frames.get(id).push({
      label: f[col('marker')],
      state: f[col('state')],
      position: x === '' ? null : [Number(x), Number(f[col('y_m')]), Number(f[col('z_m')])],
    });
  }
  return frames;
}

// calibration.yaml's camera centres, read on its own: C = -R^T t from each cam_from_world.
export function calibrationCentres(path) {
  const text = readFileSync(path, 'utf8');
  const names = [...text.matchAll(/- name: (\S+)/g)].map((m) => m[1]);
  const rotations = [...text.matchAll(/rotation_wxyz: \[([^\]]+)\]/g)].map((m) => m[1].split(',').map(Number));
  const translations = [...text.matchAll(/translation_m: \[([^\]]+)\]/g)].map((m) => m[1].split(',').map(Number));
  return names.map((name, i) => {
    const [w, x, y, z] = rotations[i];
    const t = translations[i];
    const R = [
      [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ];
    const centre = [0, 1, 2].map((c) => -(R[0][c] * t[0] + R[1][c] * t[1] + R[2][c] * t[2]));
    return { name, centre };
  });
}

// Largest distance between two markers lists' positions (metres), and whether labels and
// states agree.
export function compareMarkers(shown, expected) {
  let worst = 0, same = shown.length === expected.length;
  for (let k = 0; same && k < expected.length; ++k) {
    const a = shown[k], b = expected[k];
    same = a.label === b.label && a.state === b.state && (a.position === null) === (b.position === null);
    if (same && b.position) worst = Math.max(worst, Math.hypot(...[0, 1, 2].map((i) => a.position[i] - b.position[i])));
  }
  return { same, worst };
}

// How much of a screenshot differs from the page's background colour: the share of pixels and
// the number of distinct colours (decoded by the browser itself).
export async function screenshotContent(page, png, background = [0x14, 0x16, 0x1a]) {
  return page.evaluate(async ({ data, background }) => {
    const img = new Image();
    img.src = `data:image/png;base64,${data}`;
    await img.decode();
    const c = new OffscreenCanvas(img.width, img.height);
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const px = g.getImageData(0, 0, img.width, img.height).data;
    let differ = 0;
    const colours = new Set();
    for (let i = 0; i < px.length; i += 4) {
      const d = Math.abs(px[i] - background[0]) + Math.abs(px[i + 1] - background[1]) + Math.abs(px[i + 2] - background[2]);
      if (d > 24) ++differ;
      if (colours.size < 5000) colours.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]);
    }
    return { share: differ / (px.length / 4), colours: colours.size };
  }, { data: png.toString('base64'), background });
}

// A seeded draw (xorshift), so that a failing case can be run again.
export function draws(seed) {
  let s = seed >>> 0 || 1;
  return (n) => {
    s ^= s << 13; s >>>= 0; s ^= s >>> 17; s ^= s << 5; s >>>= 0;
    return s % n;
  };
}
