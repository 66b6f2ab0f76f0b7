// SPDX-License-Identifier: MIT
// The timeline: transport (play, pause, seek, speed, the `call` scale), the
// playhead, keyframe ticks, and the smoothing sections as bars that can be
// edited: drag an end, add one at the playhead, remove the selected one.
// Section edits are reported through onSections(sections) on release.

const MIN_SECTION_S = 0.05;

export class Timeline {
  constructor(root, { onSeek, onSections }) {
    this.root = root;
    this.onSeek = onSeek;
    this.onSections = onSections;
    this.duration = 1;
    this.width = 0;
    this.sections = [];
    this.auto = false;
    this.selected = -1;
    this.track = root.querySelector('#track');
    this.playhead = root.querySelector('#track .playhead');
    this.ticks = root.querySelector('#track canvas');
    this.bars = root.querySelector('#track .bars');
    this.track.addEventListener('pointerdown', (e) => {
      if (e.target === this.track || e.target === this.ticks) {
        this.select(-1);
        this.onSeek(this.timeAt(e.clientX));
      }
    });
    root.querySelector('#add-section').addEventListener('click', () => this.addAt(this.playheadT ?? 0));
    root.querySelector('#remove-section').addEventListener('click', () => this.removeSelected());
    window.addEventListener('keydown', (e) => {
      if (e.key === 'Delete' && this.selected >= 0 && document.activeElement === document.body) this.removeSelected();
    });
    // The track's size as the observer reports it: reading it in draw()
    // would lay the page out again in the middle of a redraw.
    this.size = null;
    new ResizeObserver(() => {
      this.size = { w: this.track.clientWidth, h: this.track.clientHeight };  // laid out already
      this.draw();
    }).observe(this.track);
  }

  timeAt(clientX) {
    const r = this.track.getBoundingClientRect();
    return Math.min(this.duration, Math.max(0, ((clientX - r.left) / r.width) * this.duration));
  }

  // The track's width is read once per draw (reading it after each style
  // change would lay the page out again for every section).
  xOf(t) {
    return (t / this.duration) * this.width;
  }

  // sections: [{start, end, degree}]; auto: they come from section_length
  // or automatic smoothing (shown as fitted; the first edit makes them explicit).
  set(duration, sections, auto, keyframeTimes) {
    this.duration = Math.max(duration, 1e-6);
    this.sections = sections.map((s) => ({ start: s.start, end: s.end, degree: s.degree }));
    this.auto = auto;
    this.keyframeTimes = keyframeTimes;
    if (this.selected >= this.sections.length) this.selected = -1;
    this.draw();
  }

  select(i) {
    this.selected = i;
    this.bars.querySelectorAll('.section').forEach((el, j) => el.classList.toggle('selected', j === i));
    this.root.querySelector('#remove-section').disabled = i < 0;
  }

  commit() {
    this.auto = false;
    this.onSections(this.sections.map((s) => ({ ...s })));
  }

  addAt(t) {
    const s = [...this.sections].sort((a, b) => a.start - b.start);
    let lo = 0;
    let hi = this.duration;
    for (const x of s) {
      if (x.end <= t) lo = Math.max(lo, x.end);
      else if (x.start >= t) hi = Math.min(hi, x.start);
      else return;  // inside a section already
    }
    const start = Math.max(lo, t - 1);
    const end = Math.min(hi, t + 1);
    if (end - start < MIN_SECTION_S) return;
    const degree = this.sections[0]?.degree ?? 5;
    this.sections.push({ start, end, degree });
    this.sections.sort((a, b) => a.start - b.start);
    this.commit();
  }

  removeSelected() {
    if (this.selected < 0) return;
    this.sections.splice(this.selected, 1);
    this.select(-1);
    this.commit();
  }

  draw() {
    const { w, h } = this.size ?? { w: this.track.clientWidth, h: this.track.clientHeight };
    this.width = w;
    if (w === 0) return;
    this.ticks.width = w * devicePixelRatio;
    this.ticks.height = h * devicePixelRatio;
    const ctx = this.ticks.getContext('2d', { willReadFrequently: true });  // drawn by the CPU, see plots.js
    ctx.clearRect(0, 0, this.ticks.width, this.ticks.height);
    ctx.strokeStyle = '#e01b24';
    ctx.beginPath();
    for (const t of this.keyframeTimes ?? []) {
      const x = Math.round(this.xOf(t) * devicePixelRatio) + 0.5;
      ctx.moveTo(x, this.ticks.height);
      ctx.lineTo(x, this.ticks.height - 8 * devicePixelRatio);
    }
    ctx.stroke();
    // One bar per section, made when the number of sections changes and
    // otherwise only moved.
    if (this.bars.children.length !== this.sections.length) {
      this.bars.replaceChildren(...this.sections.map((_, i) => this.bar(i)));
    }
    this.sections.forEach((s, i) => {
      const el = this.bars.children[i];
      el.className = `section${this.auto ? ' auto' : ''}${i === this.selected ? ' selected' : ''}`;
      el.style.left = `${this.xOf(s.start)}px`;
      el.style.width = `${Math.max(1, this.xOf(s.end) - this.xOf(s.start))}px`;
      el.title = `section ${s.start.toFixed(3)}–${s.end.toFixed(3)} s, degree ${s.degree}`;
    });
  }

  // The bar of section i with its two grips.
  bar(i) {
    const el = document.createElement('div');
    el.dataset.index = i;
    for (const side of ['start', 'end']) {
      const grip = document.createElement('div');
      grip.className = `grip ${side}`;
      grip.dataset.index = i;
      grip.dataset.side = side;
      grip.addEventListener('pointerdown', (e) => this.drag(e, i, side));
      el.appendChild(grip);
    }
    el.addEventListener('pointerdown', (e) => {
      if (!e.target.classList.contains('grip')) this.select(i);
    });
    return el;
  }

  drag(e, i, side) {
    e.preventDefault();
    e.stopPropagation();
    const grip = e.target;
    grip.setPointerCapture(e.pointerId);
    const s = this.sections[i];
    const prev = this.sections[i - 1];
    const next = this.sections[i + 1];
    const move = (ev) => {
      const t = this.timeAt(ev.clientX);
      if (side === 'start') s.start = Math.min(Math.max(t, prev ? prev.end : 0), s.end - MIN_SECTION_S);
      else s.end = Math.max(Math.min(t, next ? next.start : this.duration), s.start + MIN_SECTION_S);
      const el = grip.parentElement;
      el.style.left = `${this.xOf(s.start)}px`;
      el.style.width = `${Math.max(1, this.xOf(s.end) - this.xOf(s.start))}px`;
    };
    const up = () => {
      grip.removeEventListener('pointermove', move);
      grip.removeEventListener('pointerup', up);
      this.commit();
    };
    grip.addEventListener('pointermove', move);
    grip.addEventListener('pointerup', up);
  }

  setPlayhead(t) {
    this.playheadT = t;
    this.playhead.style.transform = `translateX(${this.xOf(t)}px)`;
  }
}
