// A small canvas plotting module for the page: axes with round ticks, lines, points, vertical
// bands and lines, a cell grid (the regime map), and the inverse map from a click to data
// coordinates. Written here (no library is fetched at run time; see the crate's README).

const FONT = '12px sans-serif';

// Round tick values covering [lo, hi]: steps of 1, 2 or 5 times a power of ten.
export function ticks(lo, hi, count = 6) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / count;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return out;
}

function tickLabel(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(1);
  return String(Number(v.toPrecision(6)));
}

// The range of finite values of several arrays, widened a little (and made non-empty).
export function extent(arrays, pad = 0.04) {
  let lo = Infinity;
  let hi = -Infinity;
  for (const a of arrays) {
    for (const v of a) {
      if (Number.isFinite(v)) {
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
  }
  if (!Number.isFinite(lo)) return [0, 1];
  if (hi === lo) {
    const d = Math.abs(lo) > 0 ? Math.abs(lo) * 0.1 : 1;
    return [lo - d, hi + d];
  }
  const d = (hi - lo) * pad;
  return [lo - d, hi + d];
}

export class Plot {
  constructor(canvas, options = {}) {
    this.canvas = canvas;
    this.xlabel = options.xlabel || '';
    this.ylabel = options.ylabel || '';
    this.title = options.title || '';
    this.layers = [];
    this.xrange = [0, 1];
    this.yrange = [0, 1];
    this.margin = { left: 62, right: 14, top: 24, bottom: 42 };
  }

  set(xrange, yrange, layers) {
    this.xrange = xrange;
    this.yrange = yrange;
    this.layers = layers;
    this.draw();
  }

  // Plot area in CSS pixels.
  area() {
    const w = this.canvas.clientWidth || this.canvas.width;
    const h = this.canvas.clientHeight || this.canvas.height;
    const m = this.margin;
    return { x: m.left, y: m.top, w: Math.max(10, w - m.left - m.right), h: Math.max(10, h - m.top - m.bottom), cw: w, ch: h };
  }

  px(x) {
    const a = this.area();
    return a.x + ((x - this.xrange[0]) / (this.xrange[1] - this.xrange[0])) * a.w;
  }

  py(y) {
    const a = this.area();
    return a.y + a.h - ((y - this.yrange[0]) / (this.yrange[1] - this.yrange[0])) * a.h;
  }

  // Data coordinates of a point given in CSS pixels relative to the canvas, or null outside.
  toData(cx, cy) {
    const a = this.area();
    if (cx < a.x || cx > a.x + a.w || cy < a.y || cy > a.y + a.h) return null;
    const x = this.xrange[0] + ((cx - a.x) / a.w) * (this.xrange[1] - this.xrange[0]);
    const y = this.yrange[0] + ((a.y + a.h - cy) / a.h) * (this.yrange[1] - this.yrange[0]);
    return [x, y];
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const a = this.area();
    if (c.width !== Math.round(a.cw * dpr) || c.height !== Math.round(a.ch * dpr)) {
      c.width = Math.round(a.cw * dpr);
      c.height = Math.round(a.ch * dpr);
    }
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = '#fff';
    g.fillRect(0, 0, a.cw, a.ch);
    g.save();
    g.beginPath();
    g.rect(a.x, a.y, a.w, a.h);
    g.clip();
    for (const layer of this.layers) this.drawLayer(g, layer, a);
    g.restore();
    this.drawAxes(g, a);
  }

  drawAxes(g, a) {
    g.strokeStyle = '#333';
    g.lineWidth = 1;
    g.strokeRect(a.x + 0.5, a.y + 0.5, a.w, a.h);
    g.fillStyle = '#222';
    g.font = FONT;
    g.textAlign = 'center';
    g.textBaseline = 'top';
    for (const t of ticks(this.xrange[0], this.xrange[1])) {
      const x = this.px(t);
      g.beginPath();
      g.moveTo(x, a.y + a.h);
      g.lineTo(x, a.y + a.h + 4);
      g.stroke();
      g.fillText(tickLabel(t), x, a.y + a.h + 6);
    }
    g.textAlign = 'right';
    g.textBaseline = 'middle';
    for (const t of ticks(this.yrange[0], this.yrange[1], 5)) {
      const y = this.py(t);
      g.beginPath();
      g.moveTo(a.x - 4, y);
      g.lineTo(a.x, y);
      g.stroke();
      g.fillText(tickLabel(t), a.x - 6, y);
    }
    g.textAlign = 'center';
    g.textBaseline = 'bottom';
    g.fillText(this.xlabel, a.x + a.w / 2, a.ch - 4);
    g.textBaseline = 'top';
    g.fillText(this.title, a.x + a.w / 2, 4);
    g.save();
    g.translate(12, a.y + a.h / 2);
    g.rotate(-Math.PI / 2);
    g.textBaseline = 'middle';
    g.fillText(this.ylabel, 0, 0);
    g.restore();
  }

  drawLayer(g, l, a) {
    g.strokeStyle = l.color || '#1f5fa8';
    g.fillStyle = l.color || '#1f5fa8';
    g.lineWidth = l.width || 1.2;
    g.setLineDash(l.dash || []);
    if (l.type === 'line') {
      g.beginPath();
      let pen = false;
      for (let i = 0; i < l.x.length; i++) {
        const x = l.x[i];
        const y = l.y[i];
        if (!Number.isFinite(x) || !Number.isFinite(y)) {
          pen = false;
          continue;
        }
        if (pen) g.lineTo(this.px(x), this.py(y));
        else g.moveTo(this.px(x), this.py(y));
        pen = true;
      }
      g.stroke();
    } else if (l.type === 'points') {
      const s = l.size || 1.5;
      for (let i = 0; i < l.x.length; i++) {
        if (Number.isFinite(l.x[i]) && Number.isFinite(l.y[i])) {
          g.fillRect(this.px(l.x[i]) - s / 2, this.py(l.y[i]) - s / 2, s, s);
        }
      }
    } else if (l.type === 'range') {
      // A min/max envelope: one vertical stroke per bucket, joined.
      g.beginPath();
      for (let i = 0; i < l.x.length; i++) {
        const x = this.px(l.x[i]);
        g.moveTo(x, this.py(l.lo[i]));
        g.lineTo(x, this.py(l.hi[i]));
        if (i + 1 < l.x.length) g.lineTo(this.px(l.x[i + 1]), this.py(l.lo[i + 1]));
      }
      g.stroke();
    } else if (l.type === 'band') {
      g.globalAlpha = l.alpha || 0.18;
      g.fillRect(this.px(l.x0), a.y, this.px(l.x1) - this.px(l.x0), a.h);
      g.globalAlpha = 1;
    } else if (l.type === 'vline') {
      g.beginPath();
      g.moveTo(this.px(l.x), a.y);
      g.lineTo(this.px(l.x), a.y + a.h);
      g.stroke();
    } else if (l.type === 'hline') {
      g.beginPath();
      g.moveTo(a.x, this.py(l.y));
      g.lineTo(a.x + a.w, this.py(l.y));
      g.stroke();
    } else if (l.type === 'grid') {
      // Cells centred on the grid values; colour(ix, iy) or null for a cell not yet computed.
      const nx = l.x.length;
      const ny = l.y.length;
      const half = (v, i) => {
        const lo = i > 0 ? (v[i - 1] + v[i]) / 2 : v[i] - (v.length > 1 ? (v[1] - v[0]) / 2 : 0.5);
        const hi = i + 1 < v.length ? (v[i] + v[i + 1]) / 2 : v[i] + (v.length > 1 ? (v[i] - v[i - 1]) / 2 : 0.5);
        return [lo, hi];
      };
      for (let iy = 0; iy < ny; iy++) {
        const [y0, y1] = half(l.y, iy);
        for (let ix = 0; ix < nx; ix++) {
          const col = l.colour(ix, iy);
          if (!col) continue;
          const [x0, x1] = half(l.x, ix);
          g.fillStyle = col;
          const X0 = this.px(x0);
          const Y1 = this.py(y1);
          g.fillRect(X0, Y1, this.px(x1) - X0 + 0.5, this.py(y0) - Y1 + 0.5);
        }
      }
    } else if (l.type === 'marker') {
      g.beginPath();
      g.arc(this.px(l.x), this.py(l.y), l.size || 4, 0, 2 * Math.PI);
      g.fill();
      if (l.label) {
        g.font = FONT;
        g.textAlign = 'left';
        g.textBaseline = 'bottom';
        g.fillStyle = '#222';
        g.fillText(l.label, this.px(l.x) + 5, this.py(l.y) - 3);
      }
    }
    g.setLineDash([]);
  }
}
