// SPDX-License-Identifier: MIT
// The studio page: loads a take, runs the C++ pipeline on the server on
// every change (seek bars, sections), keeps the previous result as a ghost,
// shows before/after figures, plays the motion on the wand cube, exports
// and pushes. Its whole state is window.studio (read by the browser test).
import { api } from './api.js';
import { evaluate } from './curve.js';
import { View3D } from './view3d.js';
import { Plots } from './plots.js';
import { Timeline } from './timeline.js';

const $ = (sel) => document.querySelector(sel);

// Seek bars: parameter key (report.json / TOML names), slider <-> value.
const BARS = [
  { key: 'rd', label: 'R_D [mm/s]', min: 0, max: 5, step: 0.01, toBar: Math.log10, fromBar: (v) => 10 ** v, digits: 0 },
  { key: 'rk', label: 'R_K [deg]', min: 1, max: 180, step: 0.5 },
  { key: 'section_degree', label: 'degree', min: 1, max: 20, step: 1 },
  { key: 'section_length', label: 'section length [s]', min: 0, max: 10, step: 0.1 },
  { key: 'tolerance', label: 'position tolerance [mm]', min: 0, max: 20, step: 0.1 },
  { key: 'angle_tolerance_deg', label: 'angle tolerance [deg]', min: 0, max: 20, step: 0.1 },
];

const studio = {
  takes: [],
  take: null,
  samples: null,
  report: null,
  params: null,
  result: null,
  previous: null,
  t: 0,
  playing: false,
  speed: 1,
  scale: 1,
  pauseAtT: null,
  redraws: 0,
  playedFrames: 0,
  lastRedraw: null,
  pending: 0,
  layers: {},
  drawn: {},
  messages: [],
};
window.studio = studio;

let view;
let plots;
let timeline;
let seq = 0;

function message(text, isError = false) {
  studio.messages.push({ text, isError });
  const el = $('#message');
  el.textContent = text;
  el.classList.toggle('error', isError);
}

const fmt = (v, d = 2) => (Number.isFinite(v) ? v.toFixed(d) : '–');
const nextFrame = () => new Promise((r) => requestAnimationFrame(() => r()));

// The reproduced layer always holds its last sample, decimated or not.
function duration() {
  const t = studio.result?.reproduced.t;
  return t && t.length ? t[t.length - 1] : 0;
}

function showFigures() {
  const m = studio.result.metrics;
  const p = studio.previous?.metrics;
  const pair = (now, before, d) => (before === undefined ? fmt(now, d) : `${fmt(before, d)} → ${fmt(now, d)}`);
  $('#fig-keyframes').textContent = pair(m.keyframes, p?.keyframes, 0);
  $('#fig-rms').textContent = pair(m.error_vs_optimized_mm.rms, p?.error_vs_optimized_mm.rms);
  $('#fig-max').textContent = pair(m.error_vs_optimized_mm.max, p?.error_vs_optimized_mm.max);
  $('#fig-input').textContent = pair(m.error_vs_input_mm.rms, p?.error_vs_input_mm.rms);
  $('#fig-angle').textContent = pair(
    m.orientation_error_vs_optimized_deg.rms,
    p?.orientation_error_vs_optimized_deg.rms,
  );
  $('#fig-points').textContent = `${m.input_points} in, ${m.outliers_removed} outliers, ${m.kept_points} kept`;
  $('#fig-time').textContent = `pipeline ${fmt(studio.result.pipeline_ms, 0)} ms` +
    (studio.lastRedraw ? `, redraw ${fmt(studio.lastRedraw.ms, 0)} ms` : '');
  const w = studio.result.warnings;
  if (w.length) message(`warning: ${w.join('; ')}`);
}

function showBars() {
  for (const b of BARS) {
    const input = $(`#p-${b.key}`);
    const v = studio.params[b.key];
    input.value = b.toBar ? b.toBar(Math.max(v, 1)) : v;
    $(`#v-${b.key}`).textContent = fmt(v, b.digits ?? (b.step < 0.1 ? 2 : b.step < 1 ? 1 : 0));
  }
}

function showSections() {
  const explicit = studio.params.sections;
  const auto = explicit.length === 0 && studio.result.sections.length > 0;
  const shown = auto ? studio.result.sections : explicit;
  timeline.set(duration(), shown, auto, studio.result.keyframes.t);
}

function placeCube(t) {
  studio.t = t;
  const k = studio.result.keyframes;
  const { p, q } = evaluate(k, t);
  view.setCube(p, q);
  studio.cubePosition = [view.cube.position.x, view.cube.position.y, view.cube.position.z];
  studio.cubeQuaternion = [view.cube.quaternion.w, view.cube.quaternion.x, view.cube.quaternion.y, view.cube.quaternion.z];
  $('#seek').value = t;
  $('#time').textContent = `${fmt(t, 3)} / ${fmt(duration(), 3)} s`;
  timeline.setPlayhead(t);
  plots.setPlayhead(t);
}

// Buckets of the decimated dense layers: one per two pixel columns of the
// plots (docs/studio.md).
// The plots' width comes from their resize observer (reading it here would
// lay the page out again when a control is released).
let plotsWidth = 0;
const buckets = () => Math.min(1000, Math.max(250, Math.round((plotsWidth || $('#plots').clientWidth) / 2)));

// Runs the pipeline with studio.params and redraws; the result it replaces
// becomes the ghost (not on the first run of a take). lastRedraw splits the
// time: the answer (pipeline_ms and encode_ms of it on the server, the rest
// transfer and parse), drawing the layers, plots and timeline, and the two
// animation frames that put it on screen.
async function run(reason) {
  const mine = ++seq;
  const t0 = performance.now();
  performance.mark(`studio redraw ${mine} start`);
  studio.pending += 1;
  $('#busy').hidden = false;
  try {
    const result = await api.process(studio.take, studio.params, buckets());
    if (mine !== seq) return;
    const t1 = performance.now();
    studio.previous = reason === 'load' ? null : studio.result;
    studio.result = result;
    view.show(result, studio.previous);
    plots.show(result, studio.previous);
    showSections();
    showBars();
    placeCube(Math.min(studio.t, duration()));
    studio.layers = { ...view.counts };
    studio.drawn = { ...view.drawn };
    const t2 = performance.now();
    await nextFrame();
    performance.mark(`studio redraw ${mine} frame`);  // the frame that paints the result
    await nextFrame();
    const t3 = performance.now();
    studio.lastRedraw = {
      seq: mine,
      reason,
      ms: t3 - t0,
      pipeline_ms: result.pipeline_ms,
      answer_ms: t1 - t0,
      encode_ms: api.lastServerTiming.encode ?? NaN,
      parse_ms: api.lastParseMs,
      draw_ms: t2 - t1,
      frames_ms: t3 - t2,
    };
    studio.redraws += 1;
    showFigures();
    message(`${reason}: ${result.metrics.keyframes} keyframes`);
  } catch (e) {
    if (mine === seq) message(e.message, true);
  } finally {
    studio.pending -= 1;
    $('#busy').hidden = studio.pending === 0;
  }
}

function setParam(key, value) {
  studio.params = { ...studio.params, [key]: value };
  if (key === 'section_degree') {
    studio.params.sections = studio.params.sections.map((s) => ({ ...s, degree: value }));
  }
  if (key === 'section_length' && value > 0) studio.params.sections = [];
  return run(`${key} = ${value}`);
}

function buildBars() {
  const box = $('#bars');
  for (const b of BARS) {
    const row = document.createElement('label');
    row.className = 'bar';
    row.innerHTML = `<span>${b.label}</span><input type="range" id="p-${b.key}" min="${b.min}" max="${b.max}" step="${b.step}"><output id="v-${b.key}"></output>`;
    box.appendChild(row);
    const input = row.querySelector('input');
    const value = () => {
      const v = b.fromBar ? b.fromBar(Number(input.value)) : Number(input.value);
      return b.digits === 0 ? Math.round(v) : v;
    };
    input.addEventListener('input', () => {
      row.querySelector('output').textContent = fmt(value(), b.digits ?? (b.step < 0.1 ? 2 : b.step < 1 ? 1 : 0));
    });
    input.addEventListener('change', () => setParam(b.key, value()));
  }
}

// --- playback --------------------------------------------------------------
function tick() {
  if (!studio.playing) return;
  const now = performance.now();
  let t = studio.playFrom + ((now - studio.playStart) / 1000) * studio.speed * studio.scale;
  if (studio.pauseAtT !== null && t >= studio.pauseAtT) {
    t = studio.pauseAtT;
    studio.pauseAtT = null;
    studio.playing = false;
  } else if (t >= duration()) {
    t = duration();
    studio.playing = false;
  }
  placeCube(t);
  studio.playedFrames += 1;
  $('#play').textContent = studio.playing ? 'pause' : 'play';
  if (studio.playing) requestAnimationFrame(tick);
}

studio.play = () => {
  if (studio.playing || !studio.result) return;
  if (studio.t >= duration()) studio.t = 0;
  studio.playing = true;
  studio.playFrom = studio.t;
  studio.playStart = performance.now();
  $('#play').textContent = 'pause';
  requestAnimationFrame(tick);
};
studio.pause = () => {
  studio.playing = false;
  $('#play').textContent = 'play';
};
// Stops the playback exactly when it reaches time t (s).
studio.pauseAt = (t) => {
  studio.pauseAtT = t;
};
studio.seek = (t) => {
  studio.pause();
  placeCube(Math.min(Math.max(t, 0), duration()));
};

// --- export and push -------------------------------------------------------
async function doExport() {
  const formats = [...document.querySelectorAll('#formats input:checked')].map((c) => c.value);
  if (formats.length === 0) {
    message('choose at least one format', true);
    return;
  }
  try {
    const r = await api.emit(studio.take, studio.params, formats.join(','), $('#name').value, studio.scale);
    studio.exported = r;
    message(`exported into ${r.dir}: ${r.emitted.map((f) => f.split('/').pop()).join(', ')}`);
  } catch (e) {
    message(e.message, true);
  }
}

async function doPush() {
  try {
    const r = await api.push(studio.take);
    studio.pushed = r;
    message(r.ok ? `pushed ${r.acked.join(', ')} to ${r.server}` : `push to ${r.server}: ${r.error} ${r.rejected.join('; ')}`, !r.ok);
  } catch (e) {
    message(e.message, true);
  }
}

// --- start -----------------------------------------------------------------
async function loadTake(id) {
  const data = await api.take(id);
  studio.take = id;
  studio.samples = data.samples;
  view.setInput(data.samples);
  studio.report = data.report ?? null;
  studio.params = data.parameters;
  studio.result = null;
  studio.previous = null;
  studio.t = 0;
  view.framed = false;
  $('#take').value = id;
  await run('load');
}
studio.loadTake = loadTake;

async function main() {
  view = new View3D($('#view'));
  studio.view = view;
  studio.cube = view.cube;
  plots = new Plots($('#plots'), (t) => studio.seek(t));
  studio.plots = plots;
  timeline = new Timeline($('#timeline'), {
    onSeek: (t) => studio.seek(t),
    onSections: (sections) => {
      studio.params = { ...studio.params, sections };
      run('sections');
    },
  });
  studio.timeline = timeline;
  buildBars();
  $('#play').addEventListener('click', () => (studio.playing ? studio.pause() : studio.play()));
  $('#seek').addEventListener('input', (e) => studio.seek(Number(e.target.value)));
  $('#speed').addEventListener('change', (e) => {
    studio.speed = Number(e.target.value);
    if (studio.playing) { studio.pause(); studio.play(); }
  });
  $('#scale').addEventListener('change', (e) => {
    const v = Number(e.target.value);
    if (v > 0) studio.scale = v;
    if (studio.playing) { studio.pause(); studio.play(); }
  });
  $('#export').addEventListener('click', doExport);
  $('#push').addEventListener('click', doPush);
  $('#take').addEventListener('change', (e) => loadTake(e.target.value));
  new ResizeObserver(() => {
    plotsWidth = $('#plots').clientWidth;  // laid out already when the observer runs
    plots.resize(plotsWidth);
  }).observe($('#plots'));

  const list = await api.takes();
  studio.takes = list.takes;
  $('#push').disabled = !list.push;
  for (const t of list.takes) {
    const o = document.createElement('option');
    o.value = t.id;
    o.textContent = t.id === '.' ? t.session_id : t.id;
    $('#take').appendChild(o);
  }
  const wanted = new URLSearchParams(window.location.search).get('take');
  await loadTake(wanted && list.takes.some((t) => t.id === wanted) ? wanted : list.takes[0].id);
  const d = duration();
  $('#seek').max = d;
  $('#seek').step = 'any';
  studio.ready = true;
}

main().catch((e) => message(e.message, true));
