// SPDX-License-Identifier: MIT
// Browser test of `wandrec studio`: Debian's chromium, headless, driven by
// puppeteer-core, against a running studio serving a 5-minute 120 Hz take.
// Checks the page's own state against report.json and `wandrec process`
// run with the same parameters, and the cube against reproduced.csv.
//
// Environment: WANDREC (the CLI), CHROMIUM, NODE_TOOLS (prefix holding
// node_modules/puppeteer-core), ARTIFACTS (directory for the screenshot).
import { spawn, execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const require = createRequire(path.join(process.env.NODE_TOOLS, 'node_modules', 'x.js'));
const puppeteer = require('puppeteer-core');
const WANDREC = process.env.WANDREC;
const ARTIFACTS = process.env.ARTIFACTS;

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

// --- the take: 5 minutes at 120 Hz of hand-like motion -------------------------
function makeTake(dir) {
  let seed = 12345;
  const rand = () => {
    seed = (seed * 1103515245 + 12345) % 2147483648;
    return seed / 2147483648;
  };
  const gauss = () => Math.sqrt(-2 * Math.log(rand() + 1e-12)) * Math.cos(2 * Math.PI * rand());
  const rows = ['t,x,y,z,qw,qx,qy,qz'];
  const n = 5 * 60 * 120;
  for (let i = 0; i < n; i += 1) {
    const t = i / 120;
    const x = 150 * Math.sin(0.7 * t) + 40 * Math.sin(2.3 * t) + 0.5 * gauss();
    const y = 100 * Math.cos(0.5 * t) + 30 * Math.sin(1.7 * t + 1) + 0.5 * gauss();
    const z = 600 + 60 * Math.sin(0.9 * t + 0.3) + 0.5 * gauss();
    const a = 0.4 * Math.sin(0.3 * t);
    rows.push(`${t.toFixed(6)},${x.toFixed(4)},${y.toFixed(4)},${z.toFixed(4)},${Math.cos(a / 2)},0,0,${Math.sin(a / 2)}`);
  }
  fs.mkdirSync(dir, { recursive: true });
  fs.writeFileSync(path.join(dir, 'samples.csv'), `${rows.join('\n')}\n`);
}

// `wandrec process` with report.json-style parameters; returns the report.
function processWith(input, out, p) {
  const args = ['process', '--in', input, '--out', out, '--rd', String(p.rd), '--rk', String(p.rk),
    '--section-degree', String(p.section_degree), '--tolerance', String(p.tolerance),
    '--inflection-tolerance', String(p.inflection_tolerance), '--joint-continuity', String(p.joint_continuity),
    '--angle-tolerance', String(p.angle_tolerance_deg),
    '--section-length', String(p.section_length), '--inflection', p.inflection];
  for (const s of p.sections) args.push('--section', `${s.start}:${s.end}:${s.degree}`);
  if (p.world) args.push('--world');
  if (!p.smooth_orientation) args.push('--no-orientation-smoothing');
  execFileSync(WANDREC, args, { stdio: ['ignore', 'ignore', 'inherit'] });
  return JSON.parse(fs.readFileSync(path.join(out, 'report.json'), 'utf8'));
}

function readCsv(file) {
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n').filter((l) => !l.startsWith('#'));
  const head = lines[0].split(',');
  return lines.slice(1).map((l) => Object.fromEntries(l.split(',').map((v, i) => [head[i], Number(v)])));
}

function startStudio(dir) {
  return new Promise((resolve, reject) => {
    const child = spawn(WANDREC, ['studio', dir, '--listen', '127.0.0.1:0'], { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/\S+)/);
      if (m) resolve({ child, url: m[1] });
    });
    child.on('exit', (code) => reject(new Error(`wandrec studio exited (${code}): ${out}`)));
  });
}

const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];

async function waitRedraw(page, before) {
  await page.waitForFunction((n) => window.studio.redraws > n && window.studio.pending === 0, { timeout: 600000 }, before);
  return page.evaluate(() => ({
    rk: window.studio.params.rk,
    params: window.studio.params,
    keyframes: window.studio.result.metrics.keyframes,
    redraw: window.studio.lastRedraw,
    message: window.studio.messages.at(-1),
  }));
}

// From a Chrome trace: per redraw `seq`, the time from the page's mark
// "studio redraw seq start" (the control released) to the end of the
// display compositor's swap of the first frame drawn from the layer tree
// that the page committed after its mark "studio redraw seq frame" (the
// animation frame after the result was drawn), in ms; and which compositor
// swapped. The swap is the software compositor's (chromium's choice on a
// machine without a GPU) or, where the page is composited on a GPU, the
// GPU process's.
const SWAPS = { 'SoftwareRenderer::SwapBuffers': 'software', 'SkiaOutputSurfaceImplOnGpu::SwapBuffers': 'GPU' };
function presentedMs(trace, seqs) {
  const events = trace.traceEvents ?? trace;
  const mark = (name) => events.find((e) => e.name === name && e.cat.includes('blink.user_timing'));
  const times = (name) => events.filter((e) => e.name === name && e.ph === 'X').map((e) => e.ts).sort((a, b) => a - b);
  const commits = times('ProxyMain::BeginMainFrame::commit');
  const activations = times('LayerTreeHostImpl::ActivateSyncTree');
  const draws = times('ProxyImpl::ScheduledActionDraw');
  const swaps = events.filter((e) => e.name in SWAPS && e.ph === 'X').sort((a, b) => a.ts - b.ts);
  const after = (list, ts) => (ts === undefined ? undefined : list.find((t) => t > ts));
  const ms = seqs.map((seq) => {
    const start = mark(`studio redraw ${seq} start`);
    const frame = mark(`studio redraw ${seq} frame`);
    if (!start || !frame) return NaN;
    const draw = after(draws, after(activations, after(commits, frame.ts)));
    const swap = draw === undefined ? undefined : swaps.find((e) => e.ts >= draw);
    return swap ? (swap.ts + swap.dur - start.ts) / 1000 : NaN;
  });
  return { ms, compositor: [...new Set(swaps.map((e) => SWAPS[e.name]))].join(' and ') || 'none' };
}

async function main() {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'wandrec-browser-'));
  const take = path.join(tmp, 'take');
  makeTake(take);
  // The take as the daemon leaves it: samples.csv plus the outputs of its parameters.
  const base = processWith(path.join(take, 'samples.csv'), take, {
    rd: 1500, rk: 90, section_degree: 5, tolerance: 1, inflection_tolerance: 0.001, joint_continuity: 2,
    section_length: 2, inflection: 'turn', sections: [], world: false, smooth_orientation: true, angle_tolerance_deg: 0,
  });
  const { child, url } = await startStudio(take);
  const origin = new URL(url).origin;
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM,
    headless: 'new',
    // WebGL through SwiftShader (the machine has no GPU); the page is
    // composited as chromium chooses for such a machine, on the CPU.
    args: ['--no-sandbox', '--enable-unsafe-swiftshader'],
  });
  try {
    const page = await browser.newPage();
    await page.setViewport({ width: 1400, height: 1050 });
    const outside = [];
    const consoleErrors = [];
    page.on('request', (r) => {
      if (!r.url().startsWith(`${origin}/`) && !r.url().startsWith('data:')) outside.push(r.url());
    });
    page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
    page.on('pageerror', (e) => consoleErrors.push(String(e)));

    await page.goto(url, { waitUntil: 'load' });
    await page.waitForFunction(() => window.studio && window.studio.ready, { timeout: 600000 });

    // 1. The five layers, counted in the three.js scene, against report.json.
    //    The dense layers are drawn decimated: the page's state gives the
    //    samples each stands for, the scene the points drawn; the drawn
    //    reproduced curve spans what reproduced.csv spans.
    const layers = await page.evaluate(() => {
      const obj = (name) => window.studio.view.layers.getObjectByName(name);
      const count = (name) => obj(name)?.geometry.drawRange.count;
      const box = (name) => {
        const o = obj(name);
        const a = o.geometry.attributes.position.array;
        const lo = [Infinity, Infinity, Infinity];
        const hi = [-Infinity, -Infinity, -Infinity];
        for (let i = 0; i < o.geometry.drawRange.count; i += 1) {
          for (let c = 0; c < 3; c += 1) {
            lo[c] = Math.min(lo[c], a[3 * i + c] + o.position.getComponent(c));
            hi[c] = Math.max(hi[c], a[3 * i + c] + o.position.getComponent(c));
          }
        }
        return { lo, hi };
      };
      return {
        input: count('input'), starts: count('section-starts'), ends: count('section-ends'),
        optimized: count('optimized'), keyframes: count('keyframes'), reproduced: count('reproduced'),
        tangents: count('tangents'), state: window.studio.layers, reproducedBox: box('reproduced'),
        sentOptimized: window.studio.result.optimized.t.length, sentReproduced: window.studio.result.reproduced.t.length,
      };
    });
    const reproducedCsv = readCsv(path.join(take, 'reproduced.csv'));
    const reproducedRows = reproducedCsv.length;
    check(layers.input === base.input_points && layers.state.input === base.input_points,
      `input points ${layers.input} = report input_points ${base.input_points}`);
    check(layers.starts === base.sections_fitted.length && layers.ends === base.sections_fitted.length,
      `section marks ${layers.starts}+${layers.ends} = 2 x ${base.sections_fitted.length} sections`);
    check(layers.state.optimized === base.kept_points, `optimised layer of ${layers.state.optimized} samples = report kept_points ${base.kept_points}`);
    check(layers.optimized === layers.sentOptimized && layers.optimized < base.kept_points / 4,
      `optimised points drawn decimated: ${layers.optimized} of ${base.kept_points}`);
    check(layers.keyframes === base.keyframes, `keyframes ${layers.keyframes} = report keyframes ${base.keyframes}`);
    check(layers.tangents === 4 * base.keyframes, `tangent handles drawn for every keyframe (${layers.tangents / 4})`);
    check(layers.state.reproduced === reproducedRows, `reproduced layer of ${layers.state.reproduced} samples = reproduced.csv ${reproducedRows} rows`);
    check(layers.reproduced === layers.sentReproduced && layers.reproduced < reproducedRows / 4,
      `reproduced curve drawn decimated: ${layers.reproduced} points of ${reproducedRows}`);
    const span = ['x', 'y', 'z'].map((c, a) => {
      const v = reproducedCsv.map((r) => r[c]);
      return Math.max(Math.abs(Math.min(...v) - layers.reproducedBox.lo[a]), Math.abs(Math.max(...v) - layers.reproducedBox.hi[a]));
    });
    check(Math.max(...span) < 1e-3, `the drawn curve keeps the extremes of reproduced.csv (within ${Math.max(...span).toExponential(1)} mm)`);
    check(layers.state.keyframes === base.keyframes, 'window.studio.layers agrees');

    // 2. Move the R_K bar (mouse on the slider): the keyframe count equals
    //    `wandrec process` with the same parameters; time slider-to-redraw.
    // The three moves are traced (Chrome's compositor and GPU events) to
    // find when the frame that paints each result was swapped on screen.
    const timings = [];
    await page.tracing.start({ categories: ['blink.user_timing', 'cc', 'viz'] });
    for (const frac of [0.2, 0.35, 0.6]) {
      const box = await (await page.$('#p-rk')).boundingBox();
      const before = await page.evaluate(() => window.studio.redraws);
      await page.mouse.click(box.x + frac * box.width, box.y + box.height / 2);
      const r = await waitRedraw(page, before);
      const want = processWith(path.join(take, 'samples.csv'), path.join(tmp, `rk-${frac}`), r.params);
      check(r.keyframes === want.keyframes, `R_K ${r.rk}: page ${r.keyframes} keyframes = wandrec process ${want.keyframes}`);
      const ghost = await page.evaluate(() => {
        const g = window.studio.view.ghost;
        return g.visible && g.children.every((o) => o.geometry.drawRange.count > 0);
      });
      check(ghost, 'the previous result is shown as a ghost');
      timings.push(r.redraw);
    }
    await new Promise((resolve) => setTimeout(resolve, 1000));  // the last swap
    const { ms: presented, compositor } = presentedMs(JSON.parse(Buffer.from(await page.tracing.stop()).toString()),
      timings.map((t) => t.seq));
    check(presented.every(Number.isFinite) && presented.every((p, i) => p >= timings[i].answer_ms + timings[i].draw_ms),
      `the frames of the three results found in the trace (${presented.map((p) => p.toFixed(0)).join(', ')} ms)`);
    timings.forEach((t, i) => { t.presented_ms = presented[i]; });
    const figures = await page.evaluate(() => document.querySelector('#fig-keyframes').textContent);
    check(/→/.test(figures), `before/after keyframe counts shown ("${figures}")`);

    // 3. Drag the end of section 3 to the left on the timeline.
    const sec = await page.evaluate(() => window.studio.result.sections[3]);
    const grip = await (await page.$('#track .section[data-index="3"] .grip.end')).boundingBox();
    const before = await page.evaluate(() => window.studio.redraws);
    await page.mouse.move(grip.x + grip.width / 2, grip.y + grip.height / 2);
    await page.mouse.down();
    for (let dx = 1; dx <= 5; dx += 1) await page.mouse.move(grip.x + grip.width / 2 - dx, grip.y + grip.height / 2);
    await page.mouse.up();
    const dragged = await waitRedraw(page, before);
    const used = await page.evaluate(() => window.studio.result.sections[3]);
    const explicit = dragged.params.sections;
    check(explicit.length === base.sections_fitted.length, `the automatic sections became ${explicit.length} explicit ones`);
    check(explicit[3].end < sec.end - 0.1, `section 3 end moved from ${sec.end.toFixed(3)} to ${explicit[3].end.toFixed(3)} s`);
    check(Math.abs(used.end - explicit[3].end) < 1e-9, `the pipeline used the new end (${used.end.toFixed(3)} s)`);
    check(used.joint_continuity_to_next === -1, 'section 3 is no longer joined to section 4');
    const afterDrag = processWith(path.join(take, 'samples.csv'), path.join(tmp, 'dragged'), dragged.params);
    check(afterDrag.keyframes === dragged.keyframes, `after the drag: page ${dragged.keyframes} keyframes = wandrec process ${afterDrag.keyframes}`);

    // 4. Play, pause at t: the cube is where reproduced.csv says.
    const rows = readCsv(path.join(tmp, 'dragged', 'reproduced.csv'));
    const row = rows[Math.floor(rows.length * 0.4)];
    await page.evaluate((t) => window.studio.seek(t - 0.75), row.t);
    await page.select('#speed', '2');
    await page.evaluate((t) => window.studio.pauseAt(t), row.t);
    const framesBefore = await page.evaluate(() => window.studio.playedFrames);
    await page.click('#play');
    await page.waitForFunction((t) => !window.studio.playing && window.studio.t === t, { timeout: 120000 }, row.t);
    const cube = await page.evaluate(() => ({ t: window.studio.t, p: window.studio.cubePosition, frames: window.studio.playedFrames }));
    check(cube.frames - framesBefore >= 2, `the cube played ${cube.frames - framesBefore} frames`);
    const d = Math.hypot(cube.p[0] - row.x, cube.p[1] - row.y, cube.p[2] - row.z);
    check(cube.t === row.t, `paused at t = ${cube.t} s`);
    check(d < 0.01, `cube at t = ${row.t} s is ${d.toExponential(2)} mm from reproduced.csv`);

    // 5. Export through the page: the chosen formats land in the take.
    await page.click('#export');
    await page.waitForFunction(() => window.studio.exported, { timeout: 600000 });
    check(fs.existsSync(path.join(take, 'studio', 'motion.mrs')) && fs.existsSync(path.join(take, 'studio', 'motion.gltf')),
      'export wrote motion.mrs and motion.gltf into the take');

    await page.evaluate((t) => window.studio.seek(t), row.t);
    fs.mkdirSync(ARTIFACTS, { recursive: true });
    await page.screenshot({ path: path.join(ARTIFACTS, 'studio.png'), clip: { x: 0, y: 0, width: 1400, height: 1050, scale: 0.7 } });
    check(outside.length === 0, `no request outside the server (${outside.join(', ') || 'none'})`);
    check(consoleErrors.length === 0, `no console error (${consoleErrors.join(' | ') || 'none'})`);
    const list = (key) => timings.map((t) => t[key].toFixed(0)).join(', ');
    console.log(`slider-to-redraw: ${list('ms')} ms (median ${median(timings.map((t) => t.ms)).toFixed(0)} ms); ` +
      `pipeline ${list('pipeline_ms')} ms; answer (pipeline, encoding, transfer, parse) ${list('answer_ms')} ms, ` +
      `of which encoding ${list('encode_ms')} ms, parse ${list('parse_ms')} ms; drawing ${list('draw_ms')} ms; two frames ${list('frames_ms')} ms; ` +
      `presented (trace, ${compositor} compositor) ${list('presented_ms')} ms (median ${median(timings.map((t) => t.presented_ms)).toFixed(0)} ms); ` +
      `${base.input_points} samples; load average ${os.loadavg().map((l) => l.toFixed(2)).join(' ')}`);
    console.log(`screenshot: ${path.join(ARTIFACTS, 'studio.png')}`);
  } finally {
    await browser.close();
    child.kill('SIGTERM');
    fs.rmSync(tmp, { recursive: true, force: true });
  }
  if (failures.length) {
    console.log(`${failures.length} check(s) failed`);
    process.exit(1);
  }
}

main().catch((e) => {
  console.error(e);
  process.exit(1);
});
