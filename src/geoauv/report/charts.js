/* geoauv charts: the time plots of a report (pose, wrench, thrusters), drawn in the page.
 *
 * Plain JavaScript on a 2D <canvas>; no library, no network. Data: the JSON text of the
 * element #geoauv-charts (an application/json script), written by geoauv.report.charts:
 *   {"times": {name: [t, ...]},
 *    "charts": [{"title", "columns", "t_end", "segments": [t, ...] | null,
 *                "legend": [{"name", "colour", "dash": [on, off] | [], "step": bool,
 *                            "marker": "star" | null}],
 *                "notes": [text, ...],
 *                "panels": [{"label", "unit", "min_span", "range": [lo, hi] | null,
 *                            "series": [{"k": legend index, "t": times name, "y": [...]}],
 *                            "points": [{"k", "t", "y"}],
 *                            "rules": [{"y", "colour"}]}]}]}
 * Chart i is drawn into <div class="geoauv-chart" data-chart="i">; panels fill the grid
 * down the columns (x, y, z | roll, pitch, yaw). null in a series is a gap.
 * Pointer: a cursor across the chart's panels and the values under it, below the chart.
 * After drawing: document.body.dataset.chartsReady = the number of charts drawn
 * (document.body.dataset.chartsError names a chart that could not be drawn).
 */
(function () {
  "use strict";

  var FONT = "11px system-ui, -apple-system, 'Segoe UI', sans-serif";
  var COL = { text: "#1f2933", muted: "#5b6773", grid: "#e3e8ee", frame: "#b8c1cb",
              segment: "#8a96a3", cursor: "#5b6773" };
  var PANEL_H = 132, TOP = 20, GAP = 30, LEFT = 62, RIGHT = 12, BOTTOM = 26;

  function fin(x) { return typeof x === "number" && isFinite(x); }

  function niceStep(span, n) {
    var raw = span / Math.max(1, n), e = Math.pow(10, Math.floor(Math.log(raw) / Math.LN10));
    var m = raw / e;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * e;
  }

  function ticks(lo, hi, n) {
    var step = niceStep(hi - lo, n), out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
      out.push(Math.abs(v) < 1e-12 * step ? 0 : v);
    }
    return { values: out, step: step };
  }

  function label(v, step) {
    var d = Math.max(0, Math.min(6, -Math.floor(Math.log(step) / Math.LN10 + 1e-9)));
    return v.toFixed(d);
  }

  function value(v) {
    if (!fin(v)) { return "—"; }
    var a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e5)) { return v.toExponential(3); }
    return String(Number(v.toPrecision(4)));
  }

  // the value of a series at time t: held (steps) or interpolated (lines); null outside
  function at(ts, ys, t, step) {
    var n = Math.min(ts.length, ys.length);
    if (!n || t < ts[0] || t > ts[n - 1]) { return null; }
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (ts[mid] <= t) { lo = mid; } else { hi = mid; }
    }
    if (ts[hi] <= t) { lo = hi; }
    if (step || lo === n - 1) { return ys[lo]; }
    var a = ys[lo], b = ys[lo + 1];
    if (!fin(a) || !fin(b)) { return fin(a) ? a : null; }
    var w = (t - ts[lo]) / ((ts[lo + 1] - ts[lo]) || 1);
    return a + w * (b - a);
  }

  function yRange(panel) {
    if (panel.range && fin(panel.range[0]) && fin(panel.range[1])) {
      return [panel.range[0], panel.range[1]];
    }
    var lo = Infinity, hi = -Infinity, i, j;
    function take(v) { if (fin(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
    for (i = 0; i < (panel.series || []).length; i++) {
      var ys = panel.series[i].y || [];
      for (j = 0; j < ys.length; j++) { take(ys[j]); }
    }
    for (i = 0; i < (panel.points || []).length; i++) { take(panel.points[i].y); }
    for (i = 0; i < (panel.rules || []).length; i++) { take(panel.rules[i].y); }
    if (!isFinite(lo)) { lo = -1; hi = 1; }
    var span = Math.max(hi - lo, panel.min_span || 0, 1e-12), c = 0.5 * (lo + hi);
    if (hi - lo < span) {
      if (Math.abs(c) < 1e-3 * span) { c = 0; }
      lo = c - 0.5 * span; hi = c + 0.5 * span;
    }
    var pad = 0.06 * (hi - lo);
    return [lo - pad, hi + pad];
  }

  function star(ctx, x, y, r) {
    ctx.beginPath();
    for (var i = 0; i < 10; i++) {
      var a = -Math.PI / 2 + i * Math.PI / 5, rr = i % 2 ? 0.45 * r : r;
      ctx.lineTo(x + rr * Math.cos(a), y + rr * Math.sin(a));
    }
    ctx.closePath();
    ctx.fill();
  }

  function Chart(box, spec, times) {
    this.spec = spec;
    this.times = times;
    this.legend = spec.legend || [];
    box.textContent = "";
    var leg = document.createElement("div");
    leg.className = "geoauv-chart-legend";
    for (var i = 0; i < this.legend.length; i++) {
      var e = this.legend[i], item = document.createElement("span"),
          sw = document.createElement("span");
      sw.className = "geoauv-swatch";
      sw.style.borderTopColor = e.colour;
      sw.style.borderTopStyle = e.marker ? "none" : (e.dash && e.dash.length ?
        (e.dash[0] <= 2 ? "dotted" : "dashed") : "solid");
      if (e.marker) { sw.textContent = "\u2605"; sw.style.color = e.colour; }
      item.appendChild(sw);
      item.appendChild(document.createTextNode(e.name));
      leg.appendChild(item);
    }
    for (i = 0; i < (spec.notes || []).length; i++) {
      var note = document.createElement("span");
      note.className = "geoauv-hint";
      note.textContent = spec.notes[i];
      leg.appendChild(note);
    }
    this.canvas = document.createElement("canvas");
    this.canvas.className = "geoauv-chart-canvas";
    this.readout = document.createElement("div");
    this.readout.className = "geoauv-chart-readout geoauv-hint";
    this.readout.textContent = "Point at a panel for its values.";
    box.appendChild(leg);
    box.appendChild(this.canvas);
    box.appendChild(this.readout);
    this.cursor = null;
    var self = this;
    this.canvas.addEventListener("mousemove", function (ev) { self.point(ev); });
    this.canvas.addEventListener("mouseleave", function () {
      self.cursor = null; self.draw(); self.readout.textContent = "Point at a panel for its values.";
    });
  }

  Chart.prototype.layout = function () {
    var spec = this.spec, n = spec.panels.length;
    var cols = Math.max(1, Math.min(spec.columns || 1, n)), rows = Math.ceil(n / cols);
    var w = Math.max(320, this.canvas.parentNode.clientWidth || 800);
    var h = TOP + rows * PANEL_H + (rows - 1) * GAP + BOTTOM;
    var pw = (w - cols * (LEFT + RIGHT)) / cols;
    this.width = w; this.height = h; this.rects = [];
    for (var i = 0; i < n; i++) {
      var r = i % rows, c = Math.floor(i / rows);
      this.rects.push({ x: c * (LEFT + RIGHT + pw) + LEFT, y: TOP + r * (PANEL_H + GAP),
                        w: pw, h: PANEL_H - 16, last: r === rows - 1 || i === n - 1,
                        first: r === 0 });
    }
  };

  Chart.prototype.draw = function () {
    var spec = this.spec, dpr = window.devicePixelRatio || 1;
    this.layout();
    var cv = this.canvas;
    if (cv.width !== Math.round(this.width * dpr) || cv.height !== Math.round(this.height * dpr)) {
      cv.width = Math.round(this.width * dpr);
      cv.height = Math.round(this.height * dpr);
      cv.style.height = this.height + "px";
    }
    var ctx = cv.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, this.width, this.height);
    ctx.font = FONT;
    this.ranges = [];
    for (var i = 0; i < spec.panels.length; i++) { this.panel(ctx, i); }
  };

  Chart.prototype.panel = function (ctx, i) {
    var spec = this.spec, p = spec.panels[i], R = this.rects[i];
    var t1 = fin(spec.t_end) && spec.t_end > 0 ? spec.t_end : 1;
    var yr = yRange(p);
    this.ranges.push(yr);
    function X(t) { return R.x + R.w * t / t1; }
    function Y(v) { return R.y + R.h * (1 - (v - yr[0]) / (yr[1] - yr[0])); }
    var k, j, tk;
    ctx.fillStyle = COL.text;
    ctx.textAlign = "left"; ctx.textBaseline = "bottom";
    ctx.fillText(p.label, R.x, R.y - 3);
    ctx.lineWidth = 1; ctx.setLineDash([]);
    tk = ticks(yr[0], yr[1], 4);
    ctx.textAlign = "right"; ctx.textBaseline = "middle"; ctx.fillStyle = COL.muted;
    for (j = 0; j < tk.values.length; j++) {
      var yy = Math.round(Y(tk.values[j])) + 0.5;
      ctx.strokeStyle = COL.grid;
      ctx.beginPath(); ctx.moveTo(R.x, yy); ctx.lineTo(R.x + R.w, yy); ctx.stroke();
      ctx.fillText(label(tk.values[j], tk.step), R.x - 5, yy);
    }
    tk = ticks(0, t1, Math.max(3, Math.floor(R.w / 80)));
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    for (j = 0; j < tk.values.length; j++) {
      var xx = Math.round(X(tk.values[j])) + 0.5;
      ctx.strokeStyle = COL.grid;
      ctx.beginPath(); ctx.moveTo(xx, R.y); ctx.lineTo(xx, R.y + R.h); ctx.stroke();
      if (R.last) { ctx.fillText(label(tk.values[j], tk.step), xx, R.y + R.h + 4); }
    }
    if (R.last) {
      ctx.textAlign = "right";
      ctx.fillText("t (s)", R.x + R.w, R.y + R.h + 15);
    }
    var seg = spec.segments || [];
    ctx.strokeStyle = COL.segment; ctx.setLineDash([1.5, 2.5]);
    for (j = 0; j < seg.length; j++) {
      if (!fin(seg[j])) { continue; }
      var sx = Math.round(X(seg[j])) + 0.5;
      ctx.beginPath(); ctx.moveTo(sx, R.y); ctx.lineTo(sx, R.y + R.h); ctx.stroke();
      if (R.first && j + 1 < seg.length) {
        ctx.fillStyle = COL.muted; ctx.textAlign = "center"; ctx.textBaseline = "top";
        ctx.fillText(String(j + 1), 0.5 * (X(seg[j]) + X(seg[j + 1])), R.y + 2);
      }
    }
    ctx.save();
    ctx.beginPath(); ctx.rect(R.x, R.y, R.w, R.h); ctx.clip();
    for (j = 0; j < (p.rules || []).length; j++) {
      var ru = p.rules[j];
      if (!fin(ru.y)) { continue; }
      ctx.strokeStyle = ru.colour; ctx.setLineDash([5, 3]); ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(R.x, Y(ru.y)); ctx.lineTo(R.x + R.w, Y(ru.y)); ctx.stroke();
    }
    for (j = 0; j < (p.series || []).length; j++) {
      var s = p.series[j], e = this.legend[s.k] || {}, ts = this.times[s.t] || [], ys = s.y || [];
      ctx.strokeStyle = e.colour || COL.text; ctx.lineWidth = e.dash && e.dash.length ? 1.5 : 1.3;
      ctx.setLineDash(e.dash || []);
      ctx.beginPath();
      var open = false, run = 0, lone = [];
      for (k = 0; k < Math.min(ts.length, ys.length); k++) {
        if (!fin(ys[k])) {
          if (run === 1) { lone.push(k - 1); }
          open = false; run = 0; continue;
        }
        var px = X(ts[k]), py = Y(ys[k]);
        run++;
        if (!open) { ctx.moveTo(px, py); open = true; continue; }
        if (e.step) { ctx.lineTo(px, Y(ys[k - 1])); }
        ctx.lineTo(px, py);
      }
      if (run === 1 && !e.step) { lone.push(Math.min(ts.length, ys.length) - 1); }
      ctx.fillStyle = e.colour || COL.text;
      for (k = 0; k < lone.length; k++) {   // a value between gaps: a dot, not nothing
        ctx.fillRect(X(ts[lone[k]]) - 1.5, Y(ys[lone[k]]) - 1.5, 3, 3);
      }
      if (e.step && open && ts.length) { ctx.lineTo(X(t1), Y(ys[Math.min(ts.length, ys.length) - 1])); }
      ctx.stroke();
    }
    ctx.setLineDash([]);
    for (j = 0; j < (p.points || []).length; j++) {
      var pt = p.points[j], pe = this.legend[pt.k] || {};
      if (!fin(pt.t) || !fin(pt.y)) { continue; }
      ctx.fillStyle = pe.colour || COL.text;
      star(ctx, X(pt.t), Y(pt.y), 7);
    }
    ctx.restore();
    ctx.strokeStyle = COL.frame; ctx.lineWidth = 1;
    ctx.strokeRect(Math.round(R.x) + 0.5, Math.round(R.y) + 0.5, Math.round(R.w), Math.round(R.h));
    if (this.cursor !== null) {
      var cx = Math.round(X(this.cursor)) + 0.5;
      ctx.strokeStyle = COL.cursor;
      ctx.beginPath(); ctx.moveTo(cx, R.y); ctx.lineTo(cx, R.y + R.h); ctx.stroke();
    }
  };

  Chart.prototype.point = function (ev) {
    var box = this.canvas.getBoundingClientRect(), x = ev.clientX - box.left,
        y = ev.clientY - box.top, spec = this.spec;
    for (var i = 0; i < this.rects.length; i++) {
      var R = this.rects[i];
      if (x < R.x || x > R.x + R.w || y < R.y || y > R.y + R.h) { continue; }
      var t1 = fin(spec.t_end) && spec.t_end > 0 ? spec.t_end : 1, t = t1 * (x - R.x) / R.w;
      this.cursor = t;
      this.draw();
      var p = spec.panels[i], parts = [];
      for (var j = 0; j < (p.series || []).length; j++) {
        var s = p.series[j], e = this.legend[s.k] || {};
        var v = at(this.times[s.t] || [], s.y || [], t, e.step);
        if (v !== null) { parts.push((e.name || "") + " " + value(v) + (p.unit ? " " + p.unit : "")); }
      }
      this.readout.textContent = "t " + t.toFixed(2) + " s · " + p.label + ": " +
        (parts.length ? parts.join(", ") : "no data");
      return;
    }
  };

  function start() {
    var el = document.getElementById("geoauv-charts");
    if (!el) { return; }
    var data, drawn = [], count = 0;
    try { data = JSON.parse(el.textContent); } catch (err) {
      document.body.dataset.chartsError = "data"; return;
    }
    var boxes = document.querySelectorAll(".geoauv-chart[data-chart]");
    for (var i = 0; i < boxes.length; i++) {
      var spec = (data.charts || [])[Number(boxes[i].getAttribute("data-chart"))];
      if (!spec || !spec.panels || !spec.panels.length) { continue; }
      try {
        var c = new Chart(boxes[i], spec, data.times || {});
        c.draw();
        drawn.push(c);
        count++;
      } catch (err) {
        boxes[i].textContent = "This chart could not be drawn: " + err;
        boxes[i].className += " geoauv-error";
        document.body.dataset.chartsError = String(i);
      }
    }
    var pending = false;
    window.addEventListener("resize", function () {
      if (pending) { return; }
      pending = true;
      window.requestAnimationFrame(function () {
        pending = false;
        for (var k = 0; k < drawn.length; k++) { drawn[k].draw(); }
      });
    });
    window.geoauvCharts = drawn;
    document.body.dataset.chartsReady = String(count);
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", start);
  } else {
    start();
  }
}());
