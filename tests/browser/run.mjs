// Browser tests of the playground: Debian's headless Chromium driven by playwright-core, on
// the WebGL2 path (SwiftShader through ANGLE) and on the WebGPU path (SwiftShader Vulkan).
// Serves dist/ (bash web/build.sh) on 127.0.0.1 and checks, per path: no console error or
// "ERROR" warning, a canvas that is not blank, the renderer really taken, a mouse drag on a
// waypoint that moves it and replans through it, the scenario in the address; once: a link
// reopening the scenario, a bad link, CSV download, scenario upload, a flight log opened
// through the file input (its path drawn, its drag identified) and one dropped on the page,
// a page without WebGL2 or
// WebGPU; every preset framed on load; a touch drag and a pinch; the layout at 800×600 and
// on an upright phone. Prints `test result: ok. N passed; M failed;` like cargo so tests/run.sh counts it,
// and one JSON line of measurements (first frame, replan times, wasm size).
//
// usage: node tests/browser/run.mjs [dist dir] [output dir for screenshots]

import { chromium } from 'playwright-core';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';

const dist = path.resolve(process.argv[2] ?? 'dist');
const outDir = path.resolve(process.argv[3] ?? 'target/browser');
fs.mkdirSync(outDir, { recursive: true });
const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';

const COMMON = ['--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync'];
const PATHS = {
  // WebGL2 is drawn by eframe's glow renderer (the scene by web/src/webgl_scene.rs).
  webgl: { args: [...COMMON, '--disable-gpu'], renderer: /^Gl \(glow, / },
  webgpu: {
    args: [...COMMON, '--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader',
      '--use-webgpu-adapter=swiftshader', '--use-angle=swiftshader'],
    renderer: /^BrowserWebGpu/,
  },
};

// ---- a static server for dist/ ---------------------------------------------------------
const MIME = {
  '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.css': 'text/css',
  '.svg': 'image/svg+xml', '.png': 'image/png', '.json': 'application/json', '.woff2': 'font/woff2',
  '.woff': 'font/woff', '.ttf': 'font/ttf',
};
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://x');
  let file = path.join(dist, decodeURIComponent(url.pathname));
  if (file.startsWith(dist) && fs.existsSync(file) && fs.statSync(file).isDirectory()) file = path.join(file, 'index.html');
  if (!file.startsWith(dist) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
    res.writeHead(404).end('not found');
    return;
  }
  res.writeHead(200, { 'content-type': MIME[path.extname(file)] ?? 'application/octet-stream' });
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const base = `http://127.0.0.1:${server.address().port}/`;

// ---- a tiny test runner ----------------------------------------------------------------
let passed = 0;
let failed = 0;
const measures = {};
// BROWSER_TEST_FILTER=regex runs only the tests whose name matches it (while debugging).
const only = new RegExp(process.env.BROWSER_TEST_FILTER ?? '');
async function test(name, body) {
  if (!only.test(name)) return;
  try {
    await body();
    passed += 1;
    console.log(`test browser::${name} ... ok`);
  } catch (e) {
    failed += 1;
    console.log(`test browser::${name} ... FAILED\n    ${String(e?.stack ?? e).split('\n').join('\n    ')}`);
  }
}
function check(cond, what) {
  if (!cond) throw new Error(what);
}

const state = (page) => page.evaluate(() => JSON.parse(window.quadflat?.handle?.state() ?? 'null'));

/** Waits until the app has drawn `n` more frames (software WebGPU draws only a few per
 * second: a gesture sent faster than that would reach egui as one event batch). */
async function frames(page, n = 1) {
  const f0 = (await state(page)).frames;
  await page.waitForFunction((f) => JSON.parse(window.quadflat.handle.state()).frames >= f, f0 + n,
    { timeout: 30_000 });
}

/** Polls the app's state until `cond(state)` holds; fails naming `what`, with the state. */
async function until(page, cond, what, timeoutMs = 20_000) {
  const end = Date.now() + timeoutMs;
  let s = null;
  while (Date.now() < end) {
    s = await state(page);
    if (s && cond(s)) return s;
    await page.waitForTimeout(100);
  }
  const { presets, screen, ...rest } = s ?? {};
  throw new Error(`waiting for ${what}: state ${JSON.stringify(rest)}`);
}

/** A mouse drag from `from` in `steps` moves of (dx, dy) CSS pixels, one app frame apart. */
async function drag(page, from, steps, dx, dy) {
  await page.mouse.move(from[0], from[1]);
  await frames(page);
  await page.mouse.down();
  await frames(page);
  for (let k = 1; k <= steps; k += 1) {
    await page.mouse.move(from[0] + dx * k, from[1] + dy * k);
    await frames(page);
  }
  await page.mouse.up();
}

/** Opens the page, collects console problems, waits for frames; returns first-frame ms. */
async function open(context, query, hash = '', size = { width: 1280, height: 800 }) {
  const page = await context.newPage();
  const problems = [];
  page.on('console', (m) => {
    if (m.type() === 'error' || m.text().includes('ERROR')) problems.push(`${m.type()}: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
  await page.setViewportSize(size);
  await page.goto(`${base}${query}${hash}`);
  const firstFrameMs = await page.waitForFunction(() => {
    const s = window.quadflat?.handle?.state();
    return s && JSON.parse(s)?.frames > 0 ? performance.now() : null;
  }, null, { timeout: 60_000, polling: 'raf' }).then((h) => h.jsonValue());
  // A few more frames so the layout has settled and the scene has been drawn.
  await page.waitForFunction(() => JSON.parse(window.quadflat.handle.state()).frames > 10, null,
    { timeout: 30_000 });
  return { page, problems, firstFrameMs };
}

/** Pixel statistics of a PNG inside a rectangle, decoded by the browser itself. */
async function pixelStats(page, png, rect) {
  return page.evaluate(async ({ b64, rect }) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = img.width;
    c.height = img.height;
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const [x, y, w, h] = rect.map(Math.round);
    const d = g.getImageData(x, y, w, h).data;
    const counts = new Map();
    let bluish = 0;
    let magenta = 0;
    for (let i = 0; i < d.length; i += 4) {
      const [r, gg, b] = [d[i], d[i + 1], d[i + 2]];
      counts.set((r << 16) | (gg << 8) | b, (counts.get((r << 16) | (gg << 8) | b) ?? 0) + 1);
      if (b > 150 && b > r + 60 && b > gg + 20) bluish += 1;
      if (r > 190 && b > 160 && gg < 130) magenta += 1;
    }
    const dominant = Math.max(...counts.values());
    const total = d.length / 4;
    return { total, distinct: counts.size, notBackground: (total - dominant) / total, bluish, magenta };
  }, { b64: png.toString('base64'), rect });
}

const browsers = {};
async function browserFor(kind) {
  browsers[kind] ??= await chromium.launch({ executablePath: chromiumPath, headless: true, args: PATHS[kind].args });
  return browsers[kind];
}

let movedHash = null;
for (const kind of ['webgl', 'webgpu']) {
  await test(`${kind}_draws_the_scene_and_a_drag_moves_a_waypoint`, async () => {
    const browser = await browserFor(kind);
    const context = await browser.newContext({ acceptDownloads: true });
    const { page, problems, firstFrameMs } = await open(context, `?backend=${kind}`);
    measures[`${kind}_first_frame_ms`] = Math.round(firstFrameMs);
    const s0 = await state(page);
    check(s0.gpu && PATHS[kind].renderer.test(s0.renderer), `renderer ${s0.renderer} is not the ${kind} path`);
    check(s0.status === 'completed', `status ${s0.status}`);

    // Not blank: the viewport holds grid, reference curve and vehicle, not one colour.
    const shot = await page.screenshot({ path: path.join(outDir, `${kind}.png`) });
    const st = await pixelStats(page, shot, s0.viewport);
    measures[`${kind}_viewport_pixels`] = st;
    check(st.distinct > 60 && st.notBackground > 0.02, `viewport looks blank: ${JSON.stringify(st)}`);
    check(st.bluish > 150, `no reference curve (blue) in the viewport: ${JSON.stringify(st)}`);

    // Drag waypoint 2 sideways with the mouse; the app replans through the new point.
    const canvas = await page.locator('canvas#quadflat-canvas').boundingBox();
    const i = 2;
    const [sx, sy] = s0.screen[i];
    const from = [canvas.x + sx, canvas.y + sy];
    await drag(page, from, 5, 16, 6);
    // A drag's step re-flies within the frame's budget: wait for the flight to land.
    const s1 = await until(page, (s) => s.revision > s0.revision && s.in_flight === null, 'the drag replanned and flown');
    const [a, b] = [s0.waypoints[i], s1.waypoints[i]];
    const moved = Math.hypot(b[0] - a[0], b[1] - a[1]);
    check(s1.selected === i, `waypoint ${i} not selected after the drag (selected ${s1.selected})`);
    check(moved > 0.05, `waypoint ${i} moved only ${moved} m`);
    check(Math.abs(b[2] - a[2]) < 1e-9 && b[3] === a[3], 'a horizontal drag changed z or t');
    const planAt = s1.plan_at_waypoints[i];
    check(Math.hypot(planAt[0] - b[0], planAt[1] - b[1], planAt[2] - b[2]) < 1e-6,
      `the new plan misses the moved waypoint: ${planAt} vs ${b}`);
    check(s1.status === 'completed' && s1.samples === s0.samples, 'the run was not redone');
    measures[`${kind}_drag_replan_ms`] = s1.last_replan_ms;
    // The scenario is in the address.
    const hash = await page.evaluate(() => location.hash);
    check(hash.startsWith('#scenario='), `address fragment ${hash.slice(0, 40)}`);
    const linked = JSON.parse(decodeURIComponent(hash.slice('#scenario='.length)));
    check(linked.trajectory.path.waypoints[i].p[0] === b[0], 'the fragment does not hold the moved waypoint');
    movedHash ??= { hash, waypoints: s1.waypoints };

    // Replan + rerun of the 10 s scenario at 1 kHz, in the browser.
    const t = Array.from(await page.evaluate(() => window.quadflat.handle.replan_timings_ms(21))).sort((x, y) => x - y);
    measures[`${kind}_replan_ms`] = { median: +t[10].toFixed(2), max: +t[20].toFixed(2) };
    if (kind === 'webgl') {
      // The same drag on the windy preset (wind drag, gusts and turbulence).
      await page.evaluate(() => window.quadflat.handle.load_preset('nguyen-waypoints-wind'));
      await until(page, (s) => s.scenario === 'nguyen-waypoints-wind' && s.in_flight === null, 'the windy preset');
      const w = Array.from(await page.evaluate(() => window.quadflat.handle.replan_timings_ms(21))).sort((x, y) => x - y);
      measures.webgl_wind_replan_ms = { median: +w[10].toFixed(2), max: +w[20].toFixed(2) };
    }

    await page.screenshot({ path: path.join(outDir, `${kind}-after-drag.png`) });
    check(problems.length === 0, `console problems:\n${problems.join('\n')}`);
    await context.close();
  });
}

await test('a_link_reopens_the_scenario_and_a_bad_link_says_why', async () => {
  check(movedHash, 'no link from the drag test');
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl', movedHash.hash);
  const s = await state(page);
  check(JSON.stringify(s.waypoints) === JSON.stringify(movedHash.waypoints), 'the link did not reproduce the waypoints');
  check(problems.length === 0, problems.join('\n'));
  const bad = await open(context, '?backend=webgl', '#preset=no-such-preset');
  const sb = await state(bad.page);
  check(sb.scenario === 'nguyen-waypoints' && /no-such-preset/.test(sb.file_report ?? ''),
    `bad link: ${sb.scenario}, ${sb.file_report}`);
  await context.close();
});

await test('export_downloads_the_run_csv_and_open_uploads_a_scenario', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext({ acceptDownloads: true });
  const { page, problems } = await open(context, '?backend=webgl');
  const s0 = await state(page);
  const [download] = await Promise.all([
    page.waitForEvent('download'),
    page.evaluate(() => window.quadflat.handle.request_export_csv()),
  ]);
  const csv = fs.readFileSync(await download.path(), 'utf8').trimEnd().split('\n');
  check(download.suggestedFilename() === 'nguyen-waypoints-run.csv', download.suggestedFilename());
  check(csv[0].startsWith('t,px,py,pz'), `CSV header ${csv[0].slice(0, 40)}`);
  check(csv.length - 1 === s0.samples, `${csv.length - 1} CSV rows for ${s0.samples} samples`);

  // "Save PNG" of the plot and of the 3D view: downloads whose pixels are the regions'.
  for (const [call, name, rect] of [
    ['request_plot_png', 'nguyen-waypoints-position.png', null],
    ['request_view_png', 'nguyen-waypoints-view.png', s0.viewport],
  ]) {
    const [png] = await Promise.all([
      page.waitForEvent('download', { timeout: 20_000 }),
      page.evaluate((c) => window.quadflat.handle[c](), call),
    ]);
    check(png.suggestedFilename() === name, png.suggestedFilename());
    const bytes = fs.readFileSync(await png.path());
    check(bytes.subarray(1, 4).toString() === 'PNG', `${name} is not a PNG`);
    const [w, h] = [bytes.readUInt32BE(16), bytes.readUInt32BE(20)];
    const dpr = await page.evaluate(() => window.devicePixelRatio);
    if (rect) check(Math.abs(w - rect[2] * dpr) <= 2 && Math.abs(h - rect[3] * dpr) <= 2, `${name} is ${w}×${h}`);
    check(w > 100 && h > 50, `${name} is ${w}×${h}`);
    measures[name] = [w, h];
  }

  // Free times, then the flight exports of the fitted plan as downloads.
  await page.evaluate(() => window.quadflat.handle.set('trajectory.path.times', '{"kind":"free","margin":0.8}'));
  const fitted = await until(page, (s) => s.time_fit, 'a free-time fit', 20_000);
  const flown = fitted.time_fit.flown;
  check(
    fitted.time_fit.duration <= 8.5 && fitted.time_fit.usage <= 1 && flown && flown.max_error_m <= flown.tolerance_m,
    `fit ${JSON.stringify(fitted.time_fit)}`,
  );
  measures.browser_fit_duration_s = +fitted.time_fit.duration.toFixed(3);
  for (const [format, name] of [
    ['crazyflie-poly', 'nguyen-waypoints-crazyflie-poly.csv'],
    ['crazyflie-compressed', 'nguyen-waypoints-crazyflie-compressed.bin'],
    ['setpoints-ned', 'nguyen-waypoints-setpoints.csv'],
  ]) {
    const [dl] = await Promise.all([
      page.waitForEvent('download', { timeout: 20_000 }),
      page.evaluate((f) => window.quadflat.handle.request_flight_export(f), format),
    ]);
    check(dl.suggestedFilename() === name, dl.suggestedFilename());
    const bytes = fs.readFileSync(await dl.path());
    if (format === 'crazyflie-poly') {
      const rows = bytes.toString('utf8').trimEnd().split('\n');
      check(rows[0].split(',').length === 33 && rows[0].startsWith('duration,x^0'), rows[0].slice(0, 40));
      const total = rows.slice(1).reduce((a, r) => a + Number(r.split(',')[0]), 0);
      check(Math.abs(total - fitted.time_fit.duration) < 1e-9, `pieces last ${total} s`);
    } else if (format === 'crazyflie-compressed') {
      // The start point: (0, 0, 5) m as int16 millimetres.
      check(bytes.readInt16LE(0) === 0 && bytes.readInt16LE(4) === 5000, `start ${[...bytes.subarray(0, 8)]}`);
    } else {
      check(bytes.toString('utf8').startsWith('timestamp_us,position[0]'), 'the NED setpoints header');
    }
  }
  await page.evaluate(() => window.quadflat.handle.set('trajectory.path.times', '{"kind":"fixed"}'));
  await until(page, (s) => !s.time_fit, 'fixed times again', 20_000);

  const hash = await page.evaluate(() => location.hash);
  const sc = JSON.parse(decodeURIComponent(hash.slice('#scenario='.length)));
  sc.name = 'uploaded';
  sc.trajectory.path.waypoints[1].p[2] += 0.5;
  const upload = async (name, text) => {
    const [chooser] = await Promise.all([
      page.waitForEvent('filechooser'),
      page.evaluate(() => window.quadflat.handle.request_open()),
    ]);
    await chooser.setFiles({ name, mimeType: 'application/json', buffer: Buffer.from(text) });
  };
  await upload('uploaded.json', JSON.stringify(sc));
  await page.waitForFunction(() => JSON.parse(window.quadflat.handle.state()).scenario === 'uploaded', null,
    { timeout: 10_000 });
  const s1 = await state(page);
  check(Math.abs(s1.waypoints[1][2] - (s0.waypoints[1][2] + 0.5)) < 1e-12, 'the uploaded waypoint is not used');
  await upload('broken.json', '{"name": ');
  await page.waitForFunction(() => /broken\.json/.test(JSON.parse(window.quadflat.handle.state()).file_report ?? ''),
    null, { timeout: 10_000 });
  const s2 = await state(page);
  check(s2.scenario === 'uploaded' && s2.revision === s1.revision, 'a broken upload replaced the scenario');
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('a_hopping_preset_draws_and_a_foothold_drag_replans_the_hops', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl', '#preset=leg-hopping-path');
  const s0 = await state(page);
  check(s0.scenario === 'leg-hopping-path' && s0.status === 'completed', `${s0.scenario} ${s0.status}`);
  check(s0.footholds.length === 8 && s0.screen.length === 8, 'footholds are not exposed');
  const shot = await page.screenshot({ path: path.join(outDir, 'leg-hopping-path.png') });
  const st = await pixelStats(page, shot, s0.viewport);
  check(st.distinct > 40 && st.notBackground > 0.01, `viewport looks blank: ${JSON.stringify(st)}`);
  const canvas = await page.locator('canvas#quadflat-canvas').boundingBox();
  const i = 4;
  const [sx, sy] = s0.screen[i];
  const from = [canvas.x + sx, canvas.y + sy];
  await drag(page, from, 4, 5, 3);
  const s1 = await until(page, (s) => s.revision > s0.revision && s.in_flight === null, 'the hops replanned and flown');
  const moved = Math.hypot(s1.footholds[i][0] - s0.footholds[i][0], s1.footholds[i][1] - s0.footholds[i][1]);
  check(moved > 0.005, `foothold ${i} moved only ${moved} m`);
  // The hops were redone: a foothold moved too far may make a stance unplannable or the
  // foot slip — the run then says so; it must not be the old run.
  check(s1.samples > 0 && s1.revision > s0.revision, 'the hops were not rerun');
  measures.leg_foothold_moved_m = +moved.toFixed(3);
  measures.leg_status_after_drag = s1.status;
  measures.leg_drag_replan_ms = s1.last_replan_ms;
  // The last foothold: the stances and flights before the touchdown that first reads it
  // stay, and the run re-flies from its checkpoint (well into the run), to its end.
  const last = s1.footholds.length - 1;
  const [lx, ly] = s1.screen[last];
  await drag(page, [canvas.x + lx, canvas.y + ly], 4, 4, 2);
  await page.waitForFunction((rev) => JSON.parse(window.quadflat.handle.state()).revision > rev, s1.revision,
    { timeout: 10_000 });
  const s2 = await until(page, (s) => s.in_flight === null, 'the re-flight after the last foothold landed');
  check(s2.last_restart_s > 4.0, `the last foothold's run restarted at ${s2.last_restart_s} s, not from its checkpoint`);
  check(s2.frame_times.edit_to_plan_ms > 0 && s2.frame_times.edit_to_flight_ms >= s2.frame_times.edit_to_plan_ms,
    `edit times: ${JSON.stringify(s2.frame_times)}`);
  // The same edit 21 times (±1 cm), each flown to its end: the median and the largest.
  const ft = Array.from(await page.evaluate((k) => window.quadflat.handle.foothold_replan_timings_ms(k, 21), last))
    .sort((x, y) => x - y);
  const s3 = await state(page);
  check(s3.last_restart_s > 4.0 && s3.in_flight === null, `after the timed drags: restart ${s3.last_restart_s} s`);
  measures.leg_last_foothold_replan_ms = { median: +ft[10].toFixed(2), max: +ft[20].toFixed(2) };
  measures.leg_last_foothold = { restart_s: s2.last_restart_s, replan_ms: s2.last_replan_ms, status: s2.status,
    edit_to_plan_ms: s2.frame_times.edit_to_plan_ms, edit_to_flight_ms: s2.frame_times.edit_to_flight_ms,
    frame_ms: s2.frame_times.frame_ms };
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('a_stance_preset_drags_its_liftoff_on_the_rest_length_sphere', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl', '#preset=leg-stance-3d');
  const s0 = await state(page);
  check(s0.scenario === 'leg-stance-3d' && s0.status === 'completed', `${s0.scenario} ${s0.status}`);
  check(s0.stance_ends && s0.stance_ends.length === 2 && s0.screen.length === 2, 'stance ends are not exposed');
  const canvas = await page.locator('canvas#quadflat-canvas').boundingBox();
  const [sx, sy] = s0.screen[1];
  // 8 px: past egui's 6-px click distance, so the press is a drag however long it lasts
  // (within 6 px it became one only after 0.8 s held, and the test depended on the frames').
  await drag(page, [canvas.x + sx, canvas.y + sy], 4, 2, 0);
  // Either the replanned stance was taken (the liftoff moved, on |r| = l0) or the planner
  // refused it and the panel says why; nothing else.
  await page.waitForFunction((rev) => {
    const s = JSON.parse(window.quadflat.handle.state());
    return s.revision > rev || s.message;
  }, s0.revision, { timeout: 10_000 });
  const s1 = await until(page, (s) => s.in_flight === null, 'the stance flown');
  if (s1.revision > s0.revision) {
    const [x, y, z] = s1.stance_ends[1];
    check(Math.abs(Math.hypot(x, y, z) - 0.3) < 1e-9, `liftoff off the sphere: ${s1.stance_ends[1]}`);
    const moved = Math.hypot(x - s0.stance_ends[1][0], y - s0.stance_ends[1][1], z - s0.stance_ends[1][2]);
    check(moved > 1e-4, `the liftoff moved only ${moved} m`);
    check(s1.status === 'completed', s1.status);
    measures.stance_liftoff_moved_m = +moved.toFixed(4);
  } else {
    check(/leg\.task/.test(s1.message), `refused without a reason: ${s1.message}`);
    measures.stance_drag_refused = s1.message;
  }
  measures.stance_drag_replan_ms = s1.last_replan_ms;
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('a_cylinder_dragged_across_the_forest_path_replans_around_it', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl', '#preset=nguyen-forest');
  const s0 = await state(page);
  check(s0.scenario === 'nguyen-forest' && s0.status === 'completed', `${s0.scenario} ${s0.status}`);
  check(s0.obstacles.length === 13 && s0.corridor_polytopes > 0, 'no obstacles or corridor in the state');
  const radius = s0.clearance.vehicle_radius_m;
  check(s0.clearance.plan_min_clearance_m >= radius, `the plan comes within ${s0.clearance.plan_min_clearance_m} m`);
  // Handles: the five waypoints, then every obstacle but the ground (obstacles[7] is `fir`,
  // east of the path); drag it most of the way to the middle of waypoints 3 and 4.
  const wp = s0.waypoints.length;
  const h = wp + 7 - 1;
  check(s0.screen.length === wp + 12, `${s0.screen.length} handles on screen`);
  const canvas = await page.locator('canvas#quadflat-canvas').boundingBox();
  const [fx, fy] = s0.screen[h];
  const mid = [(s0.screen[3][0] + s0.screen[4][0]) / 2, (s0.screen[3][1] + s0.screen[4][1]) / 2];
  const steps = 6;
  await drag(page, [canvas.x + fx, canvas.y + fy], steps, 0.6 * (mid[0] - fx) / steps, 0.6 * (mid[1] - fy) / steps);
  const s1 = await until(page, (s) => s.revision > s0.revision && s.status !== 'in_flight', 'the replan after the drag');
  const [a, b] = [s0.obstacles[7].center, s1.obstacles[7].center];
  const moved = Math.hypot(b[0] - a[0], b[1] - a[1]);
  check(s1.selected === h, `the tree's handle is not selected (selected ${s1.selected})`);
  check(moved > 0.2, `the tree moved only ${moved} m`);
  check(s1.message === null, `refused: ${s1.message}`);
  check(s1.plan_cost !== s0.plan_cost, 'the plan did not change');
  check(s1.clearance.plan_min_clearance_m >= radius, `the new plan comes within ${s1.clearance.plan_min_clearance_m} m`);
  // The flight is what it is (a tree moved close to the path in wind may be hit: that is
  // the collision check's work); the plan must clear it.
  measures.forest_status_after_drag = s1.status;
  measures.forest_tree_moved_m = +moved.toFixed(3);
  measures.forest_plan_min_clearance_m = +s1.clearance.plan_min_clearance_m.toFixed(4);
  // The page stays responsive: ten more frames come.
  await frames(page, 10);
  const t = Array.from(await page.evaluate(() => window.quadflat.handle.obstacle_replan_timings_ms(7, 21)))
    .sort((x, y) => x - y);
  measures.forest_obstacle_replan_ms = { median: +t[10].toFixed(2), max: +t[20].toFixed(2) };
  await page.screenshot({ path: path.join(outDir, 'nguyen-forest-after-drag.png') });
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

// From outside the page: the browser's own screencast (every frame the compositor
// produces, with its time) from the navigation on, until a frame shows the scene drawn. A
// drawn scene's picture (grid, path, vehicle, the panels' text) is many times the size of
// an empty or half-drawn canvas's: the first frame at least 80 % of the settled frames'
// size counts. Best of three loads.
await test('the_first_scene_is_drawn_soon_after_navigation', async () => {
  const browser = await browserFor('webgl');
  const times = [];
  for (let k = 0; k < 3; k += 1) {
    const context = await browser.newContext();
    const page = await context.newPage();
    await page.setViewportSize({ width: 1280, height: 800 });
    const cdp = await context.newCDPSession(page);
    const frames = [];
    cdp.on('Page.screencastFrame', (f) => {
      frames.push([f.metadata.timestamp * 1000, f.data.length]);
      cdp.send('Page.screencastFrameAck', { sessionId: f.sessionId }).catch(() => {});
    });
    await cdp.send('Page.startScreencast', { format: 'jpeg', quality: 60 });
    const t0 = Date.now();
    await page.goto(`${base}?backend=webgl`);
    await page.waitForFunction(() => JSON.parse(window.quadflat?.handle?.state() ?? 'null')?.frames > 20, null,
      { timeout: 60_000 });
    await page.waitForTimeout(500);
    await cdp.send('Page.stopScreencast');
    check(frames.length > 3, `only ${frames.length} screencast frames`);
    const settled = frames[frames.length - 1][1];
    const first = frames.find(([, n]) => n >= 0.8 * settled);
    check(first && first !== frames[0], `no frame before the scene: ${JSON.stringify(frames)}`);
    times.push(Math.round(first[0] - t0));
    if (process.env.SHOTS) console.log(JSON.stringify(frames.map(([t, n]) => [Math.round(t - t0), n])));
    await context.close();
  }
  measures.first_scene_ms = { best: Math.min(...times), all: times };
});

await test('every_preset_is_framed_on_load', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl');
  const names = (await state(page)).presets;
  check(names.length >= 10, `presets: ${names}`);
  const spans = {};
  const shares = {};
  for (const name of names) {
    await page.evaluate((n) => window.quadflat.handle.load_preset(n), name);
    await page.waitForFunction((n) => JSON.parse(window.quadflat.handle.state()).scenario === n, name,
      { timeout: 20_000 });
    await frames(page, 3);
    const s = await state(page);
    const f = s.framing;
    spans[name] = f.path.map((x) => +x.toFixed(2));
    check(Math.max(...f.path) >= 1 / 3, `${name}: the path spans only ${f.path} of the view`);
    // The vehicle drawn (enlarged to stay readable, or reduced) takes at most 0.6 of the
    // scene's extent, so the path, the leg and the foot stay in sight.
    const [scale, share] = s.vehicle_drawn;
    check(share > 0 && share <= 0.6 + 1e-4, `${name}: the vehicle drawn x${scale} spans ${share} of the scene`);
    shares[name] = [scale, +share.toFixed(3)];
    // Around obstacles the corridor's detours widen the path beyond the waypoints (as the
    // native framing test allows): a quarter then.
    const least = s.obstacles.length > 0 ? 0.25 : 1 / 3;
    if (f.handle_count > 2) check(Math.max(...f.handles) >= least, `${name}: the handles span only ${f.handles}`);
  }
  measures.framing_path_spans = spans;
  measures.vehicle_drawn = shares;
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('a_touch_drag_moves_a_waypoint_and_a_pinch_zooms', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext({ hasTouch: true });
  const { page, problems } = await open(context, '?backend=webgl');
  const cdp = await context.newCDPSession(page);
  const touch = async (type, points) => {
    await cdp.send('Input.dispatchTouchEvent', { type, touchPoints: points.map(([x, y], id) => ({ x, y, id })) });
    await frames(page);
  };
  await frames(page, 3);
  const s0 = await state(page);
  const canvas = await page.locator('canvas#quadflat-canvas').boundingBox();
  const i = 2;
  // One retry, counted in the measurements: under a loaded CI machine a first touch has
  // been seen to reach no waypoint (the state at the failure is printed).
  let s1 = null;
  for (let attempt = 0; attempt < 2 && !s1; attempt += 1) {
    const sNow = await state(page);
    const [sx, sy] = sNow.screen[i];
    const from = [canvas.x + sx, canvas.y + sy];
    await touch('touchStart', [from]);
    for (let k = 1; k <= 5; k += 1) await touch('touchMove', [[from[0] + 14 * k, from[1] + 5 * k]]);
    await touch('touchEnd', []);
    try {
      s1 = await until(page, (s) => s.revision > s0.revision && s.in_flight === null, 'a touch drag to replan', 15_000);
    } catch (e) {
      console.log(`touch drag attempt ${attempt + 1} reached no waypoint: ${e.message.slice(0, 300)}`);
      measures.touch_drag_retries = attempt + 1;
    }
  }
  // The viewport reads the touch events itself (egui's pointer emulation gave no drag from
  // a CDP touch in Debian's Chromium 156): a finger on a waypoint must move it.
  measures.touch_drag_reached = s1 !== null;
  check(s1 !== null, 'a one-finger touch drag reached no waypoint');
  if (s1) {
    const moved = Math.hypot(s1.waypoints[i][0] - s0.waypoints[i][0], s1.waypoints[i][1] - s0.waypoints[i][1]);
    check(moved > 0.05, `a touch drag moved waypoint ${i} only ${moved} m`);
    measures.touch_drag_moved_m = +moved.toFixed(3);
  } else {
    s1 = await state(page);
  }
  // Two fingers moving apart in an empty part of the view: the camera comes closer.
  const v = s1.viewport;
  const c = [canvas.x + v[0] + 0.5 * v[2], canvas.y + v[1] + 0.85 * v[3]];
  const d0 = s1.camera_distance;
  await touch('touchStart', [[c[0] - 30, c[1]], [c[0] + 30, c[1]]]);
  for (let k = 1; k <= 6; k += 1) await touch('touchMove', [[c[0] - 30 - 15 * k, c[1]], [c[0] + 30 + 15 * k, c[1]]]);
  await touch('touchEnd', []);
  await frames(page, 2);
  const d1 = (await state(page)).camera_distance;
  check(d1 < 0.8 * d0, `a pinch did not zoom: distance ${d0} -> ${d1}`);
  measures.pinch_distance_ratio = +(d1 / d0).toFixed(3);
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

for (const size of [{ width: 800, height: 600 }, { width: 390, height: 844 }]) {
  await test(`at_${size.width}x${size.height}_the_view_keeps_half_the_width`, async () => {
    const browser = await browserFor('webgl');
    const context = await browser.newContext({ hasTouch: size.width < 500 });
    const { page, problems } = await open(context, '?backend=webgl', '', size);
    await frames(page, 3);
    const s = await state(page);
    const width = await page.evaluate(() => window.innerWidth);
    check(s.viewport && s.viewport[2] >= 0.5 * width, `the 3D view is ${s.viewport?.[2]} of ${width} px wide`);
    check(s.viewport[3] >= 120, `the 3D view is only ${s.viewport[3]} px tall`);
    measures[`view_at_${size.width}x${size.height}`] = s.viewport.map((x) => Math.round(x));
    await page.screenshot({ path: path.join(outDir, `layout-${size.width}x${size.height}.png`) });
    check(problems.length === 0, problems.join('\n'));
    await context.close();
  });
}

await test('every_presets_digests_match_the_committed_ones_in_the_wasm_engine', async () => {
  const committed = JSON.parse(fs.readFileSync(new URL('../digests.json', import.meta.url), 'utf8'));
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl');
  const names = Object.keys(committed);
  check(names.length === (await state(page)).presets.length, 'tests/digests.json does not list every preset');
  const differ = [];
  for (const name of names) {
    const got = await page.evaluate((n) => ({
      run: window.quadflat.handle.run_digest(n),
      reference: window.quadflat.handle.reference_digest(n) ?? null,
    }), name);
    if (got.run !== committed[name].run) differ.push(`${name} run: ${got.run} vs ${committed[name].run}`);
    if (got.reference !== committed[name].reference) {
      differ.push(`${name} reference: ${got.reference} vs ${committed[name].reference}`);
    }
  }
  measures.digests_checked = names.length * 2;
  // A batch flown in lanes in the wasm engine gives each variant's own digest, the first
  // (the preset itself) the committed one: four variants of each model, one diverging.
  measures.lane_digests_checked = 0;
  for (const [preset, variants, name] of [
    ['faessler-circle', [[], ['controller.k_tilt=9'], ['sim.seed=5', 'vehicle.mass=0.7'], ['sim.limits.max_speed=0.5']], 'browser_lanes_ms'],
    ['nguyen-waypoints-wind', [[], ['controller.attitude_gains.kp=[16,16,9]'], ['vehicle.mass=0.6', 'sim.seed=5'], ['sim.limits.max_speed=0.3']], 'browser_euler_lanes_ms'],
  ]) {
    const timed = (l) => page.evaluate(([p, v, l]) => {
      const t0 = performance.now();
      const d = window.quadflat.handle.variant_digests(p, v, l);
      return { d, ms: performance.now() - t0 };
    }, [preset, JSON.stringify(variants), l]);
    // Each way three times, alternating (the first calls also warm the engine's code up).
    const runs = [];
    for (let k = 0; k < 3; k += 1) runs.push([await timed(true), await timed(false)]);
    const [lanes, alone] = [runs[0][0].d, runs[0][1].d];
    const best = (j) => Math.round(Math.min(...runs.map((r) => r[j].ms)));
    measures[name] = { lanes: best(0), one_by_one: best(1) };
    check(lanes.length === 4 && new Set(lanes).size === 4, `${preset} lane digests: ${lanes}`);
    check(JSON.stringify(lanes) === JSON.stringify(alone), `${preset}: lanes ${lanes} against single runs ${alone}`);
    check(lanes[0] === committed[preset].run, `${preset}: the first lane's ${lanes[0]} is not the committed digest`);
    measures.lane_digests_checked += lanes.length;
  }
  // The loops alone, as a sweep flies them (summaries, no CSV): eight 2 s variants of each
  // model in lanes and one after another, the same summaries either way.
  const eight = (key, values) => JSON.stringify(values.map((v) => ['sim.duration=2', `${key}=${v}`]));
  for (const [preset, v, name] of [
    ['faessler-circle', eight('controller.k_tilt', [8, 9, 10, 11, 12, 13, 14, 15]), 'browser_sweep_rigid_ms'],
    ['nguyen-waypoints-wind', eight('controller.attitude_gains.kp', [18, 19, 20, 21, 22, 23, 24, 25].map((k) => `[${k},${k},9]`)), 'browser_sweep_euler_ms'],
  ]) {
    const flown = (l) => page.evaluate(([p, v, l]) => {
      const t0 = performance.now();
      const s = window.quadflat.handle.variant_summaries(p, v, l);
      return { s, ms: performance.now() - t0 };
    }, [preset, v, l]);
    const pairs = [];
    for (let k = 0; k < 3; k += 1) pairs.push([await flown(true), await flown(false)]);
    check(pairs[0][0].s === pairs[0][1].s, `${preset}: summaries in lanes differ from one by one`);
    check(new Set(JSON.parse(pairs[0][0].s).map((x) => JSON.stringify(x))).size === 8, `${preset}: the variants fly alike`);
    const fastest = (j) => Math.round(Math.min(...pairs.map((r) => r[j].ms)));
    measures[name] = { lanes: fastest(0), one_by_one: fastest(1) };
  }
  check(differ.length === 0, `wasm digests differ from the native ones:\n${differ.join('\n')}`);
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('the_wasm_engine_identifies_drag_from_a_flight_log_as_the_cli_does', async () => {
  // A shipped NanoBench flight's bytes handed to the page's engine, against the native
  // command on the same file (QUADFLAT_BIN, set by tests/run.sh).
  const file = fileURLToPath(new URL('../data/nanobench/B2_circle_fast_rep2.csv.gz', import.meta.url));
  const bin = process.env.QUADFLAT_BIN;
  check(bin && fs.existsSync(bin), `QUADFLAT_BIN (${bin}) is not the built command`);
  const native = JSON.parse(execFileSync(bin, ['identify', '--log', file], { encoding: 'utf8', timeout: 60_000 }));
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl');
  const bytes = Array.from(fs.readFileSync(file));
  const got = await page.evaluate((b) => {
    const data = new Uint8Array(b);
    const times = [];
    let json = null;
    for (let i = 0; i < 3; i++) {
      const t0 = performance.now();
      json = window.quadflat.handle.identify_log('B2_circle_fast_rep2.csv.gz', data);
      times.push(performance.now() - t0);
    }
    return { json: JSON.parse(json), ms: Math.min(...times) };
  }, bytes);
  measures.browser_identify_log_ms = Math.round(got.ms * 10) / 10;
  check(JSON.stringify(got.json.drag) === JSON.stringify(native.drag),
    `wasm drag ${JSON.stringify(got.json.drag)} vs the CLI's ${JSON.stringify(native.drag)}`);
  check(got.json.samples_used === native.samples_used, `samples used ${got.json.samples_used} vs ${native.samples_used}`);
  check(JSON.stringify(got.json.prediction) === JSON.stringify(native.prediction), 'the prediction differs from the CLI');
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('a_flight_log_opened_through_the_file_input_draws_its_path_and_identifies_drag_as_the_cli_does', async () => {
  // Files › Open flight log… through the page's own file input (the chooser the button
  // opens), a shipped NanoBench flight; then "Identify drag from this log".
  const file = fileURLToPath(new URL('../data/nanobench/B2_circle_fast_rep2.csv.gz', import.meta.url));
  const native = JSON.parse(execFileSync(process.env.QUADFLAT_BIN, ['identify', '--log', file],
    { encoding: 'utf8', timeout: 60_000 }));
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl', '#preset=crazyflie-circle');
  const s0 = await state(page);
  check(s0.scenario === 'crazyflie-circle' && s0.log === null, `${s0.scenario}, log ${JSON.stringify(s0.log)}`);
  const rect = s0.viewport;
  const before = await pixelStats(page, await page.screenshot(), rect);
  const [chooser] = await Promise.all([
    page.waitForEvent('filechooser'),
    page.evaluate(() => window.quadflat.handle.request_open_log()),
  ]);
  await chooser.setFiles({ name: 'B2_circle_fast_rep2.csv.gz', mimeType: 'application/gzip',
    buffer: fs.readFileSync(file) });
  await until(page, (s) => s.log && s.log.name === 'B2_circle_fast_rep2.csv.gz', 'the log opened', 20_000);
  await frames(page, 3);
  const s1 = await state(page);
  check(s1.log.rows === 4225 && s1.log.path_points > 1000 && s1.log.setpoint_points > 1000,
    `log ${JSON.stringify(s1.log)}`);
  const shot = await page.screenshot({ path: path.join(outDir, 'flight-log.png') });
  const after = await pixelStats(page, shot, rect);
  check(after.magenta > before.magenta + 200, `the logged path is not drawn: ${before.magenta} → ${after.magenta}`);
  await page.evaluate(() => window.quadflat.handle.identify_flight_log());
  await until(page, (s) => s.log.fit && s.revision > s1.revision, 'the identified drag applied', 20_000);
  const s2 = await state(page);
  check(JSON.stringify(s2.log.fit.drag) === JSON.stringify(native.drag),
    `page ${JSON.stringify(s2.log.fit.drag)} vs the CLI's ${JSON.stringify(native.drag)}`);
  const hash = await page.evaluate(() => location.hash);
  const sc = JSON.parse(decodeURIComponent(hash.slice('#scenario='.length)));
  check(sc.vehicle.drag.dx === native.drag.dx.value && sc.vehicle.drag.dy === native.drag.dy.value,
    `the vehicle's D ${JSON.stringify(sc.vehicle.drag)} is not the CLI's`);
  check(s2.status === 'completed', `the run after the identified drag: ${s2.status}`);
  // A log dropped onto the page opens too (the canvas's drop event, as a file manager's
  // drag gives it).
  const fig8 = fileURLToPath(new URL('../data/nanobench/B3_figure8_fast_rep2.csv.gz', import.meta.url));
  await page.evaluate((b64) => {
    const bytes = Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const dt = new DataTransfer();
    dt.items.add(new File([bytes], 'B3_figure8_fast_rep2.csv.gz', { type: 'application/gzip' }));
    const canvas = document.querySelector('canvas');
    for (const type of ['dragover', 'drop']) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, fs.readFileSync(fig8).toString('base64'));
  await until(page, (s) => s.log && s.log.name === 'B3_figure8_fast_rep2.csv.gz', 'the dropped log opened', 20_000);
  const s3 = await state(page);
  check(s3.log.rows > 4000 && s3.log.fit === null, `dropped log ${JSON.stringify(s3.log)}`);
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('an_hour_long_run_flies_in_slices_and_the_page_stays_live', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const { page, problems } = await open(context, '?backend=webgl');
  await page.evaluate(() => window.quadflat.handle.load_preset('faessler-circle'));
  await page.waitForFunction(() => JSON.parse(window.quadflat.handle.state()).scenario === 'faessler-circle', null,
    { timeout: 20_000 });
  await frames(page, 2);
  const s0 = await state(page);
  check(s0.in_flight === null && s0.status === 'completed', `before: ${s0.status}`);
  await page.evaluate(() => window.quadflat.handle.set('sim.duration', '3600'));
  await until(page, (s) => s.in_flight !== null, 'the hour-long edit in flight');
  const s1 = await state(page);
  const t1 = performance.now();
  await page.waitForTimeout(3000);
  const s2 = await state(page);
  const seconds = (performance.now() - t1) / 1000;
  check(s2.in_flight !== null, 'an hour of flight landed within seconds in the browser?');
  check(s2.frames >= s1.frames + 4, `the page drew only ${s2.frames - s1.frames} frames in ${seconds} s while flying`);
  check(s2.in_flight.t_s > s1.in_flight.t_s, `no progress: ${s1.in_flight.t_s} -> ${s2.in_flight.t_s}`);
  check(s2.status === 'in_flight', s2.status);
  measures.long_run_frames_per_s = +((s2.frames - s1.frames) / seconds).toFixed(1);
  // The app's own frame probe over the last second: the interval and its parts.
  check(s2.frame_times.frames > 0 && s2.frame_times.frame_ms.median > 0, `frame probe: ${JSON.stringify(s2.frame_times)}`);
  measures.long_run_frame_ms = s2.frame_times.frame_ms;
  measures.long_run_frame_parts_ms = s2.frame_times.parts_ms;
  measures.long_run_sim_s_per_s = +((s2.in_flight.t_s - s1.in_flight.t_s) / seconds).toFixed(1);
  await page.evaluate(() => window.quadflat.handle.cancel_run());
  await until(page, (s) => s.in_flight === null, 'the cancel');
  const s3 = await state(page);
  check(s3.status === 'completed' && s3.samples === s0.samples, `after cancel: ${s3.status}, ${s3.samples} samples`);
  check(/cancelled/.test(s3.message ?? ''), `message: ${s3.message}`);
  check(problems.length === 0, problems.join('\n'));
  await context.close();
});

await test('a_page_without_webgl2_or_webgpu_says_so', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  await context.addInitScript(() => {
    Object.defineProperty(Navigator.prototype, 'gpu', { get: () => undefined });
    const get = HTMLCanvasElement.prototype.getContext;
    HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
      return kind === 'webgl2' || kind === 'webgpu' ? null : get.call(this, kind, ...rest);
    };
  });
  const page = await context.newPage();
  await page.goto(`${base}?backend=auto`);
  const text = await page.locator('#status').textContent();
  check(/neither WebGL2 nor WebGPU/.test(text), `status: ${text}`);
  check(await page.evaluate(() => window.quadflat === undefined), 'the app started anyway');
  await context.close();
});

// ---- the book (dist/docs/, mdBook) and its live demos -----------------------------------
const book = path.join(dist, 'docs');
const bookPages = fs.readdirSync(book, { recursive: true }).map(String)
  .filter((f) => f.endsWith('.html') && !['print.html', '404.html', 'toc.html'].includes(f));

await test('every_page_of_the_book_loads_and_every_link_in_it_resolves', async () => {
  check(bookPages.length >= 15, `the book has ${bookPages.length} pages`);
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  let links = 0;
  for (const rel of bookPages) {
    const page = await context.newPage();
    const problems = [];
    page.on('console', (m) => { if (m.type() === 'error') problems.push(`${m.type()}: ${m.text()}`); });
    page.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
    // Demos stay closed: this test is about the pages (the next one opens them).
    await page.addInitScript(() => { window.IntersectionObserver = class { observe() {} unobserve() {} }; });
    const res = await page.goto(`${base}docs/${rel}`);
    check(res.ok(), `${rel}: HTTP ${res.status()}`);
    check(await page.locator('main h1').count() >= 1, `${rel} has no title`);
    const targets = await page.evaluate(() => [...document.querySelectorAll('main a[href], main img[src]')]
      .map((e) => e.getAttribute('href') ?? e.getAttribute('src')));
    for (const t of targets) {
      if (/^(https?:|mailto:|#)/.test(t)) continue;
      const target = path.join(path.dirname(path.join(book, rel)), decodeURIComponent(t.split('#')[0]));
      check(fs.existsSync(target), `${rel}: the link ${t} leads nowhere`);
      links += 1;
    }
    check(problems.length === 0, `${rel}: ${problems.join('\n')}`);
    await page.close();
  }
  measures.book_pages = bookPages.length;
  measures.book_links_checked = links;
  await context.close();
});

await test('the_books_live_demos_start_in_view_and_show_their_preset', async () => {
  const browser = await browserFor('webgl');
  const context = await browser.newContext();
  const demoPages = bookPages.filter((rel) => fs.readFileSync(path.join(book, rel), 'utf8').includes('quadflat-demo'));
  check(demoPages.length >= 4, `demos on ${demoPages.length} pages: ${demoPages}`);
  const firstMs = [];
  let overrides = 0;
  let layouts = 0;
  for (const rel of demoPages) {
    const page = await context.newPage();
    const problems = [];
    page.on('console', (m) => {
      if (m.type() === 'error' || m.text().includes('ERROR')) problems.push(`${m.type()}: ${m.text()}`);
    });
    page.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
    await page.setViewportSize({ width: 1280, height: 800 });
    await page.goto(`${base}docs/${rel}`);
    const demos = await page.locator('.quadflat-demo').all();
    for (const demo of demos) {
      const preset = await demo.getAttribute('data-preset');
      const t0 = Date.now();
      await demo.scrollIntoViewIfNeeded();
      const frame = await (await demo.locator('iframe').elementHandle({ timeout: 10_000 })).contentFrame();
      const s = await frame.waitForFunction(() => {
        const st = window.quadflat?.handle?.state();
        // `state()` is the string "null" until the app has started.
        return st && JSON.parse(st)?.frames > 2 ? st : null;
      }, null, { timeout: 60_000 }).then((h) => h.jsonValue()).then(JSON.parse);
      firstMs.push(Date.now() - t0);
      check(s.scenario === preset, `${rel}: the demo shows ${s.scenario}, not ${preset}`);
      // Its overrides (data-set) are the scenario's values, read back from the app.
      for (const a of ((await demo.getAttribute('data-set')) ?? '').split(';').filter((x) => x.trim())) {
        const [p, v] = [a.slice(0, a.indexOf('=')).trim(), a.slice(a.indexOf('=') + 1).trim()];
        const got = await frame.evaluate((p) => window.quadflat.handle.get(p), p);
        check(JSON.stringify(JSON.parse(got)) === JSON.stringify(JSON.parse(v)), `${rel}: ${p} = ${got}, the link says ${v}`);
        overrides += 1;
      }
      check(s.gpu && s.status === 'completed', `${rel}: ${preset}: ${s.status}, gpu ${s.gpu}`);
      // What it shows (data-tab, data-open, data-inspector): the link's layout.
      const tab = await demo.getAttribute('data-tab');
      if (tab) { check(s.plot_tab === tab, `${rel}: ${preset} shows the ${s.plot_tab} tab, not ${tab}`); layouts += 1; }
      if (await demo.getAttribute('data-open')) {
        check(s.drawer_open === true, `${rel}: ${preset}: the side panel is closed`); layouts += 1;
      }
      const inspector = await demo.getAttribute('data-inspector');
      if (inspector) {
        check(s.inspector_open === (inspector === 'on'), `${rel}: ${preset}: inspector ${s.inspector_open}, asked ${inspector}`);
        layouts += 1;
      }
    }
    check(problems.length === 0, `${rel}: ${problems.join('\n')}`);
    await page.close();
  }
  measures.book_demo_first_frame_ms = firstMs;
  check(overrides >= 3, `only ${overrides} demo overrides checked`);
  check(layouts >= 6, `only ${layouts} demo layouts (tab, open, inspector) checked`);
  // Lazy: a page whose demo is below the fold has no playground until it is scrolled to.
  // (The window is made shorter than the first demo's top, measured on a first visit.)
  const below = demoPages.find((rel) => rel.includes('spring-leg')) ?? demoPages[0];
  const measure = await context.newPage();
  await measure.setViewportSize({ width: 1280, height: 800 });
  await measure.goto(`${base}docs/${below}`);
  const top = await measure.locator('.quadflat-demo').first().evaluate((d) => d.getBoundingClientRect().top);
  await measure.close();
  check(top > 150, `${below}: its first demo is ${top} px from the top`);
  const page = await context.newPage();
  await page.setViewportSize({ width: 1280, height: Math.floor(top - 60) });
  await page.goto(`${base}docs/${below}`);
  await page.waitForTimeout(1000);
  check(await page.locator('.quadflat-demo iframe').count() === 0, `${below}: a demo out of view started`);
  await page.locator('.quadflat-demo').first().scrollIntoViewIfNeeded();
  await page.locator('.quadflat-demo iframe').first().waitFor({ timeout: 10_000 });
  await page.close();
  // A demo that leaves the view pauses its playback, and plays again when it comes back.
  const nguyen = await context.newPage();
  await nguyen.setViewportSize({ width: 1280, height: 800 });
  await nguyen.goto(`${base}docs/papers/nguyen.html`);
  const first = nguyen.locator('.quadflat-demo').first();
  await first.scrollIntoViewIfNeeded();
  const frame = await (await first.locator('iframe').elementHandle({ timeout: 10_000 })).contentFrame();
  const playing = () => frame.evaluate(() => JSON.parse(window.quadflat?.handle?.state() ?? 'null')?.playing ?? null);
  await frame.waitForFunction(() => JSON.parse(window.quadflat?.handle?.state() ?? 'null')?.frames > 2, null, { timeout: 60_000 });
  check(await playing() === true, 'the first demo is not playing in view');
  await nguyen.evaluate(() => window.scrollTo(0, document.body.scrollHeight));
  await nguyen.waitForTimeout(1500);
  check(await playing() === false, 'the first demo still plays out of view');
  await first.scrollIntoViewIfNeeded();
  await nguyen.waitForTimeout(1500);
  check(await playing() === true, 'the first demo does not play again in view');
  await nguyen.close();
  // A page with three demos opens as fast as a page with one: only what is in view starts.
  const opened = {};
  for (const [name, rel] of [['one', 'papers/spring-leg.html'], ['three', 'papers/nguyen.html']]) {
    const p = await context.newPage();
    await p.setViewportSize({ width: 1280, height: 800 });
    await p.goto(`${base}docs/${rel}`, { waitUntil: 'load' });
    const nav = await p.evaluate(() => performance.getEntriesByType('navigation')[0].toJSON());
    const demos = await p.locator('.quadflat-demo').count();
    await p.waitForTimeout(500);
    const started = await p.locator('.quadflat-demo iframe').count();
    opened[name] = { demos, started_at_open: started, load_ms: Math.round(nav.loadEventEnd) };
    check(started <= 1, `${rel}: ${started} of its ${demos} demos started at open`);
    await p.close();
  }
  check(opened.three.demos >= 3, `nguyen.html has ${opened.three.demos} demos`);
  measures.book_page_open = opened;
  await context.close();
});

for (const b of Object.values(browsers)) await b.close();
server.close();

const wasm = fs.readFileSync(path.join(dist, 'quadflat_web_bg.wasm'));
measures.wasm_raw_bytes = wasm.length;
measures.wasm_gzip_bytes = zlib.gzipSync(wasm, { level: 9 }).length;
console.log(`browser measurements: ${JSON.stringify(measures)}`);
console.log(`\ntest result: ${failed ? 'FAILED' : 'ok'}. ${passed} passed; ${failed} failed;`);
process.exit(failed ? 1 : 0);
