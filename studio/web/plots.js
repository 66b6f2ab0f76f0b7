// SPDX-License-Identifier: MIT
// Per-axis plots against time (uPlot): position, velocity and orientation.
// Each axis shows the optimised samples (solid) and the reproduced curve
// (light), the previous result's curve as a faded ghost, the deviation
// between optimised and reproduced shaded, keyframes as red ticks and the
// playhead as a line.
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

// Optimised columns spread onto the input times (null at outliers).
function spread(result, field) {
  const n = result.reproduced.t.length;
  const out = new Array(n).fill(null);
  const outliers = new Set(result.outliers);
  let j = 0;
  for (let i = 0; i < n; i += 1) {
    if (!outliers.has(i)) out[i] = result.optimized[field][j++];
  }
  return out;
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
      kind.fields.forEach((f, a) => {
        series.push({ label: `${f} optimised`, stroke: AXES[a].color, width: 1, spanGaps: false, points: { show: false } });
        series.push({ label: `${f} reproduced`, stroke: AXES[a].light, width: 2, points: { show: false } });
      });
      kind.fields.forEach((f) => {
        series.push({ label: `${f} previous`, stroke: 'rgba(106,122,138,0.5)', width: 1, dash: [4, 4], points: { show: false } });
      });
      const k = { ...kind, scale: 'y' };
      const div = document.createElement('div');
      div.className = 'plot';
      div.dataset.kind = kind.id;
      this.container.appendChild(div);
      const chart = new uPlot({
        title: kind.title,
        width,
        height: 170,
        series,
        legend: { show: false },
        cursor: { drag: { x: true, y: false }, points: { show: false } },
        scales: { x: { time: false } },
        hooks: {
          draw: [(u) => { shadeDeviation(u, k); drawKeyframes(u, this.keyframeTimes); }],
        },
      }, [[0], [null], [null], [null], [null], [null], [null], [null], [null], [null]], div);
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
    const width = this.container.clientWidth;
    if (this.charts.length === 0) this.build(width);
    this.keyframeTimes = result.keyframes.t;
    const t = result.reproduced.t;
    const sameTimes = previous && previous.reproduced.t.length === t.length;
    KINDS.forEach((kind, c) => {
      const data = [t];
      for (const f of kind.fields) {
        data.push(spread(result, f));
        data.push(result.reproduced[f]);
      }
      for (const f of kind.fields) data.push(sameTimes ? previous.reproduced[f] : t.map(() => null));
      this.charts[c].setData(data);
    });
  }

  setPlayhead(time) {
    for (const { chart, head } of this.playheads) {
      const x = chart.valToPos(time, 'x');
      head.style.transform = `translateX(${x}px)`;
      head.style.display = Number.isFinite(x) && x >= 0 && x <= chart.over.clientWidth ? 'block' : 'none';
    }
  }

  resize(width) {
    for (const c of this.charts) c.setSize({ width, height: 170 });
  }
}
