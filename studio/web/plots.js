// SPDX-License-Identifier: MIT
// Per-axis plots against time (uPlot): position, velocity and orientation.
// Each axis shows the optimised samples (solid) and the reproduced curve
// (light), the previous result's curve as a faded ghost, the deviation
// between optimised and reproduced shaded, keyframes as red ticks and the
// playhead as a line. The layers may come decimated for display (rows with
// an `index`, docs/studio.md): both are on the same input samples, so the
// optimised rows are the reproduced ones that are no outlier. The charts
// are made once and get new data with setData; the previous curve, on
// times of its own, is drawn by a hook.
import uPlot from './vendor/uplot/dist/uPlot.esm.js';

const AXES = [
  { color: '#d62728', light: 'rgba(214,39,40,0.45)' },
  { color: '#2ca02c', light: 'rgba(44,160,44,0.45)' },
  { color: '#1f77b4', light: 'rgba(31,119,180,0.45)' },
];
export const KINDS = [
  { id: 'position', title: 'position [mm]', fields: ['x', 'y', 'z'] },
  { id: 'velocity', title: 'velocity [mm/s]', fields: ['vx', 'vy', 'vz'] },
  { id: 'orientation', title: 'orientation, Euler x-y-z [deg]', fields: ['rx', 'ry', 'rz'] },
];

// For each reproduced row, the optimised row at the same input sample, or
// -1 at an outlier.
function optimizedRows(result) {
  const rep = result.reproduced;
  const n = rep.t.length;
  const outliers = new Set(result.outliers);
  const rows = new Int32Array(n);
  let j = 0;
  for (let r = 0; r < n; r += 1) {
    const i = rep.index ? rep.index[r] : r;
    rows[r] = outliers.has(i) ? -1 : j++;
  }
  return rows;
}

// The optimised column on the reproduced rows (null at outliers).
function spread(result, rows, field) {
  const col = result.optimized[field];
  const out = new Array(rows.length);
  for (let r = 0; r < rows.length; r += 1) out[r] = rows[r] < 0 ? null : col[rows[r]];
  return out;
}

// The previous curve of one chart, dashed grey, on its own times: per
// pixel column the first, lowest, highest and last value, as uPlot draws
// its own series.
function drawPrevious(u, prev, fields) {
  if (!prev) return;
  const ctx = u.ctx;
  ctx.save();
  ctx.beginPath();
  ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  ctx.clip();
  ctx.strokeStyle = 'rgba(106,122,138,0.5)';
  ctx.lineWidth = devicePixelRatio;
  ctx.setLineDash([4 * devicePixelRatio, 4 * devicePixelRatio]);
  const t = prev.t;
  const lo = u.scales.x.min;
  const hi = u.scales.x.max;
  let i0 = 0;
  while (i0 + 1 < t.length && t[i0 + 1] < lo) i0 += 1;
  ctx.beginPath();
  for (const f of fields) {
    const v = prev[f];
    let col = null;
    let first;
    let min;
    let max;
    let last;
    const flush = (start) => {
      if (start) ctx.moveTo(col, first);
      else ctx.lineTo(col, first);
      if (min !== first) ctx.lineTo(col, min);
      if (max !== min) ctx.lineTo(col, max);
      if (last !== max) ctx.lineTo(col, last);
    };
    let started = false;
    for (let i = i0; i < t.length; i += 1) {
      const x = Math.round(u.valToPos(t[i], 'x', true));
      const y = u.valToPos(v[i], 'y', true);
      if (x !== col) {
        if (col !== null) {
          flush(!started);
          started = true;
        }
        col = x;
        first = min = max = last = y;
      } else {
        if (y < min) min = y;
        if (y > max) max = y;
        last = y;
      }
      if (t[i] > hi) break;
    }
    if (col !== null) flush(!started);
  }
  ctx.stroke();
  ctx.restore();
}

// The y range of a chart: its data and the previous curve.
function rangeWith(prev, fields) {
  return (u, min, max) => {
    let lo = min;
    let hi = max;
    if (prev()) {
      for (const f of fields) {
        for (const v of prev()[f]) {
          if (v < lo) lo = v;
          if (v > hi) hi = v;
        }
      }
    }
    if (!(hi > lo)) return [lo - 1, hi + 1];
    const pad = 0.05 * (hi - lo);
    return [lo - pad, hi + pad];
  };
}

function shadeDeviation(u, kind) {
  const ctx = u.ctx;
  const [x0, x1] = u.series[0].idxs ?? [0, u.data[0].length - 1];
  ctx.save();
  ctx.beginPath();
  ctx.rect(u.bbox.left, u.bbox.top, u.bbox.width, u.bbox.height);
  ctx.clip();
  for (let a = 0; a < 3; a += 1) {
    const opt = u.data[1 + 2 * a];  // series: t, then (optimised, reproduced) per axis
    const rep = u.data[2 + 2 * a];
    const sx = (i) => Math.round(u.valToPos(u.data[0][i], 'x', true));
    const sy = (v) => u.valToPos(v, kind.scale, true);
    ctx.beginPath();
    let open = false;
    const back = [];
    const flush = () => {
      for (let b = back.length - 1; b >= 0; b -= 1) ctx.lineTo(back[b][0], back[b][1]);
      ctx.closePath();
      open = false;
      back.length = 0;
    };
    let lastX = null;
    for (let i = Math.max(0, x0 - 1); i <= Math.min(u.data[0].length - 1, x1 + 1); i += 1) {
      if (opt[i] === null) {
        if (open) flush();
        continue;
      }
      const x = sx(i);
      if (x === lastX && open) continue;  // one point per pixel column is enough
      lastX = x;
      if (!open) {
        ctx.moveTo(x, sy(opt[i]));
        open = true;
      } else {
        ctx.lineTo(x, sy(opt[i]));
      }
      back.push([x, sy(rep[i])]);
    }
    if (open) flush();
    ctx.fillStyle = AXES[a].light.replace('0.45', '0.22');
    ctx.fill();
  }
  ctx.restore();
}

function drawKeyframes(u, times) {
  const ctx = u.ctx;
  ctx.save();
  ctx.strokeStyle = '#e01b24';
  ctx.lineWidth = devicePixelRatio;
  const bottom = u.bbox.top + u.bbox.height;
  const h = 8 * devicePixelRatio;
  ctx.beginPath();
  for (const t of times) {
    const x = Math.round(u.valToPos(t, 'x', true)) + 0.5;
    if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) continue;
    ctx.moveTo(x, bottom);
    ctx.lineTo(x, bottom - h);
  }
  ctx.stroke();
  ctx.restore();
}

// Makes the charts with 2-D canvases that the CPU draws (the canvas
// attribute willReadFrequently, which uPlot does not pass itself). Charts of
// thousands of points are quick to draw that way, and a browser whose WebGL
// is software (SwiftShader, as in the headless test) would otherwise draw
// their paths through that emulated GPU, seconds per update.
function withCpuCanvas(make) {
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function cpu(type, attributes) {
    return getContext.call(this, type, type === '2d' ? { ...attributes, willReadFrequently: true } : attributes);
  };
  try {
    return make();
  } finally {
    HTMLCanvasElement.prototype.getContext = getContext;
  }
}

export class Plots {
  constructor(container, onSeek) {
    this.container = container;
    this.onSeek = onSeek;
    this.charts = [];
    this.keyframeTimes = [];
    this.playheads = [];
  }

  build(width) {
    this.container.replaceChildren();
    this.charts = KINDS.map((kind) => {
      const series = [{ label: 't [s]' }];
      // Every line one pixel wide: the 2-D canvas draws such strokes as
      // hairlines, several times faster than wider ones.
      kind.fields.forEach((f, a) => {
        series.push({ label: `${f} optimised`, stroke: AXES[a].color, width: 1, spanGaps: false, points: { show: false } });
        series.push({ label: `${f} reproduced`, stroke: AXES[a].light, width: 1, points: { show: false } });
      });
      const k = { ...kind, scale: 'y' };
      const div = document.createElement('div');
      div.className = 'plot';
      div.dataset.kind = kind.id;
      this.container.appendChild(div);
      const chart = withCpuCanvas(() => new uPlot({
        title: kind.title,
        width,
        height: 170,
        series,
        legend: { show: false },
        cursor: { drag: { x: true, y: false }, points: { show: false } },
        scales: { x: { time: false }, y: { range: rangeWith(() => this.previous, kind.fields) } },
        hooks: {
          draw: [(u) => {
            shadeDeviation(u, k);
            drawPrevious(u, this.previous, kind.fields);
            drawKeyframes(u, this.keyframeTimes);
          }],
        },
      }, [[0], [null], [null], [null], [null], [null], [null]], div));
      chart.over.addEventListener('dblclick', (e) => {
        this.onSeek(chart.posToVal(e.offsetX, 'x'));
      });
      const head = document.createElement('div');
      head.className = 'playhead';
      chart.over.appendChild(head);
      this.playheads.push({ chart, head });
      return chart;
    });
  }

  show(result, previous) {
    if (this.charts.length === 0) this.build(this.container.clientWidth);
    this.keyframeTimes = result.keyframes.t;
    this.previous = previous ? previous.reproduced : null;
    const t = result.reproduced.t;
    const rows = optimizedRows(result);
    KINDS.forEach((kind, c) => {
      const data = [t];
      for (const f of kind.fields) {
        data.push(spread(result, rows, f));
        data.push(result.reproduced[f]);
      }
      if (!previous && !this.warmedUp) this.warmUp(this.charts[c], data, result.reproduced);
      this.charts[c].setData(data);
    });
    this.warmedUp ||= !previous;
  }

  // Draws a chart at once (uPlot's batch) with a previous curve before its
  // first picture: the first drawing of each kind runs slower, and would
  // otherwise fall on the first change.
  warmUp(chart, data, previous) {
    const kept = this.previous;
    this.previous = previous;
    chart.batch(() => chart.setData(data));
    this.previous = kept;
  }

  setPlayhead(time) {
    for (const { chart, head } of this.playheads) {
      const x = chart.valToPos(time, 'x');
      head.style.transform = `translateX(${x}px)`;
      head.style.display = Number.isFinite(x) && x >= 0 && x <= chart.bbox.width / devicePixelRatio ? 'block' : 'none';
    }
  }

  resize(width) {
    for (const c of this.charts) c.setSize({ width, height: 170 });
  }
}
