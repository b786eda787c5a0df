// Live strip charts on a 2D canvas: a window of the last `span` seconds of machine time.

export class StripChart {
  /**
   * canvas: the element; series: [{label, color, dash?}]; opts: {span (s), minRange, symmetric}
   */
  constructor(canvas, series, opts = {}) {
    this.canvas = canvas;
    this.series = series;
    this.span = opts.span || 30;
    this.minRange = opts.minRange || 1;
    this.symmetric = !!opts.symmetric;
    this.t = [];
    this.v = series.map(() => []);
    this.dirty = true;
  }

  clear() {
    this.t = [];
    this.v = this.series.map(() => []);
    this.dirty = true;
  }

  /** Appends one sample (t in s, values one per series). */
  push(t, values) {
    const n = this.t.length;
    if (n && t < this.t[n - 1]) this.clear(); // machine clock restarted
    if (n && t === this.t[n - 1]) return;
    this.t.push(t);
    values.forEach((x, i) => this.v[i].push(x));
    // Drop what left the window (in chunks: cheap amortised).
    const cut = t - this.span * 1.1;
    if (this.t.length > 64 && this.t[32] < cut) {
      let k = 0;
      while (k < this.t.length && this.t[k] < cut) k++;
      this.t.splice(0, k);
      this.v.forEach((a) => a.splice(0, k));
    }
    this.dirty = true;
  }

  draw() {
    if (!this.dirty) return;
    this.dirty = false;
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(10, Math.round(c.clientWidth * dpr));
    const h = Math.max(10, Math.round(c.clientHeight * dpr));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const W = w / dpr, H = h / dpr;
    g.clearRect(0, 0, W, H);
    const left = 46, right = 6, top = 6, bottom = 16;
    const pw = W - left - right, ph = H - top - bottom;
    const n = this.t.length;
    const tEnd = n ? this.t[n - 1] : this.span;
    const tStart = tEnd - this.span;
    let lo = Infinity, hi = -Infinity;
    for (let i = 0; i < n; i++) {
      if (this.t[i] < tStart) continue;
      for (const a of this.v) {
        const x = a[i];
        if (x === null || !Number.isFinite(x)) continue;
        if (x < lo) lo = x;
        if (x > hi) hi = x;
      }
    }
    if (!Number.isFinite(lo)) { lo = 0; hi = this.minRange; }
    if (this.symmetric) {
      const m = Math.max(Math.abs(lo), Math.abs(hi), this.minRange / 2);
      lo = -m; hi = m;
    } else {
      lo = Math.min(lo, 0);
      if (hi - lo < this.minRange) hi = lo + this.minRange;
    }
    const pad = (hi - lo) * 0.08;
    lo -= this.symmetric ? pad : 0;
    hi += pad;
    const X = (t) => left + ((t - tStart) / this.span) * pw;
    const Y = (v) => top + (1 - (v - lo) / (hi - lo)) * ph;

    // Grid and labels.
    g.strokeStyle = '#262c33';
    g.fillStyle = '#7d8894';
    g.lineWidth = 1;
    g.font = '10px ui-monospace, DejaVu Sans Mono, monospace';
    g.textAlign = 'right';
    g.textBaseline = 'middle';
    const step = niceStep((hi - lo) / 4);
    for (let y = Math.ceil(lo / step) * step; y <= hi; y += step) {
      const py = Math.round(Y(y)) + 0.5;
      g.beginPath(); g.moveTo(left, py); g.lineTo(left + pw, py); g.stroke();
      g.fillText(fmtTick(y, step), left - 4, py);
    }
    g.textAlign = 'center';
    g.textBaseline = 'top';
    for (let s = 0; s <= this.span; s += 5) {
      const px = Math.round(left + (s / this.span) * pw) + 0.5;
      g.beginPath(); g.moveTo(px, top); g.lineTo(px, top + ph); g.stroke();
      g.fillText(s === this.span ? 'now' : `-${this.span - s}s`, px, top + ph + 2);
    }
    if (lo < 0 && hi > 0) {
      g.strokeStyle = '#3b444e';
      const py = Math.round(Y(0)) + 0.5;
      g.beginPath(); g.moveTo(left, py); g.lineTo(left + pw, py); g.stroke();
    }

    // Series.
    g.save();
    g.beginPath(); g.rect(left, top, pw, ph); g.clip();
    this.series.forEach((s, k) => {
      const a = this.v[k];
      g.strokeStyle = s.color;
      g.lineWidth = s.width || 1.3;
      g.setLineDash(s.dash || []);
      g.beginPath();
      let pen = false;
      for (let i = 0; i < n; i++) {
        if (this.t[i] < tStart - 1) continue;
        const x = a[i];
        if (x === null || !Number.isFinite(x)) { pen = false; continue; }
        const px = X(this.t[i]), py = Y(x);
        if (pen) g.lineTo(px, py); else { g.moveTo(px, py); pen = true; }
      }
      g.stroke();
    });
    g.restore();
    g.setLineDash([]);
  }
}

function niceStep(raw) {
  if (!(raw > 0)) return 1;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

function fmtTick(v, step) {
  const d = step >= 1 ? 0 : Math.min(3, Math.ceil(-Math.log10(step)));
  const s = v.toFixed(d);
  return s === '-0' ? '0' : s;
}
