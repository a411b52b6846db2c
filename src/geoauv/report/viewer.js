/* geoauv motion viewer: planned and simulated motion of a vehicle in 3D.
 *
 * Plain JavaScript on a 2D <canvas> with its own perspective projection; no library,
 * no network. Data: the JSON text of the element #geoauv-data (an application/json script):
 *   {"t": [...], "planned": {"t", "positions", "quaternions"}, "simulated": {...},
 *    "goal": {"position", "quaternion"}, "start": {...},
 *    "vehicle": {"name", "size": [lx, ly, lz] m, "shape": "box" | "sphere" (diameter lx)},
 *    "thrust": {"names", "positions" (body, m), "directions" (body, unit), "limit" (N),
 *               "t": [...], "forces": [[N per thruster], ...]}}
 * in the NED earth frame (x north, y east, z down), quaternions (w, x, y, z) body -> earth.
 * Mouse: drag rotates, wheel zooms, shift-drag (or right-drag) pans, double-click resets.
 * After the first frame: document.body.dataset.viewerReady = "1" and
 * window.geoauvViewer = {frames, time, ...}.
 */
(function () {
  "use strict";

  var COL = {
    bg: "#f8fafc", grid: "#dde3ea", frame: "#8a96a3", text: "#1f2933", muted: "#5b6773",
    planned: "#1f6fd1", simulated: "#ee7d11", start: "#1a9850", goal: "#c2185b",
    surface: "#7fb3e6", ax: ["#d62728", "#2ca02c", "#1f5fbf"], thrust: "#7b2cbf"
  };
  var FONT = "12px system-ui, -apple-system, 'Segoe UI', sans-serif";
  var DEG = 180 / Math.PI;

  // ---- small vector helpers ------------------------------------------------------
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function mul(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function norm(a) { return Math.sqrt(dot(a, a)); }
  function unit(a) { var n = norm(a) || 1; return mul(a, 1 / n); }
  function fin(x) { return typeof x === "number" && isFinite(x); }
  function isVec(v, n) {
    if (!v || v.length !== n) { return false; }
    for (var i = 0; i < n; i++) { if (!fin(v[i])) { return false; } }
    return true;
  }
  function quatMat(q) {           // rows of R (body -> earth) from (w, x, y, z)
    var w = q[0], x = q[1], y = q[2], z = q[3];
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]];
  }
  function matVec(R, v) { return [dot(R[0], v), dot(R[1], v), dot(R[2], v)]; }
  function euler(R) {             // ZYX (roll, pitch, yaw) in degrees, docs/conventions.md
    var s = Math.max(-1, Math.min(1, -R[2][0])), th = Math.asin(s);
    if (Math.abs(s) > 0.999999) { return [0, th * DEG, Math.atan2(-R[0][1], R[1][1]) * DEG]; }
    return [Math.atan2(R[2][1], R[2][2]) * DEG, th * DEG, Math.atan2(R[1][0], R[0][0]) * DEG];
  }
  function qnorm(q) {
    var n = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    return n > 0 ? [q[0] / n, q[1] / n, q[2] / n, q[3] / n] : null;
  }
  function niceStep(v) {
    var e = Math.pow(10, Math.floor(Math.log(v) / Math.LN10)), m = v / e;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * e;
  }
  function fixed(x, d) {          // toFixed without a "-0.00"
    var s = x.toFixed(d);
    return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
  }
  function num(x, step) {
    return fixed(x, Math.max(0, Math.min(6, -Math.floor(Math.log(step) / Math.LN10 + 1e-9))));
  }

  // ---- data ------------------------------------------------------------------------
  function trajectory(raw) {     // keep the finite samples; quaternions sign-continuous
    if (!raw || !raw.t || !raw.positions) { return null; }
    var t = [], p = [], q = [], prev = null, hasQ = !!raw.quaternions;
    for (var i = 0; i < raw.t.length; i++) {
      if (!fin(raw.t[i]) || !isVec(raw.positions[i], 3)) { continue; }
      if (t.length && raw.t[i] < t[t.length - 1]) { continue; }
      var qi = hasQ && isVec(raw.quaternions[i], 4) ? qnorm(raw.quaternions[i]) : null;
      if (!qi) { qi = prev || [1, 0, 0, 0]; }
      if (prev && qi[0] * prev[0] + qi[1] * prev[1] + qi[2] * prev[2] + qi[3] * prev[3] < 0) {
        qi = [-qi[0], -qi[1], -qi[2], -qi[3]];
      }
      t.push(raw.t[i]); p.push(raw.positions[i].slice()); q.push(qi); prev = qi;
    }
    return t.length ? { t: t, p: p, q: q, hasQ: hasQ } : null;
  }
  function sample(tr, time) {     // linear position, normalised-lerp attitude
    var t = tr.t, n = t.length, lo = 0, hi = n - 1;
    if (n === 1 || time <= t[0]) { return { p: tr.p[0], q: tr.q[0], i: 0 }; }
    if (time >= t[n - 1]) { return { p: tr.p[n - 1], q: tr.q[n - 1], i: n - 1 }; }
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (t[mid] <= time) { lo = mid; } else { hi = mid; } }
    var a = t[hi] > t[lo] ? (time - t[lo]) / (t[hi] - t[lo]) : 0, q0 = tr.q[lo], q1 = tr.q[hi];
    return {
      p: add(tr.p[lo], mul(sub(tr.p[hi], tr.p[lo]), a)),
      q: qnorm([q0[0] + a * (q1[0] - q0[0]), q0[1] + a * (q1[1] - q0[1]),
                q0[2] + a * (q1[2] - q0[2]), q0[3] + a * (q1[3] - q0[3])]) || q0,
      i: lo
    };
  }
  function pose(raw) {
    if (!raw || !isVec(raw.position, 3)) { return null; }
    var q = isVec(raw.quaternion, 4) ? qnorm(raw.quaternion) : null;
    return { p: raw.position.slice(), q: q };
  }

  function thrustData(raw) {      // thrusters and their forces, or null when malformed
    if (!raw || !Array.isArray(raw.positions) || !Array.isArray(raw.directions) ||
        !Array.isArray(raw.t) || !Array.isArray(raw.forces) || raw.t.length !== raw.forces.length) {
      return null;
    }
    var n = raw.positions.length;
    if (raw.directions.length !== n || !raw.positions.every(function (v) { return isVec(v, 3); }) ||
        !raw.directions.every(function (v) { return isVec(v, 3); }) ||
        !raw.forces.every(function (f) { return Array.isArray(f) && f.length === n; })) {
      return null;
    }
    return { p: raw.positions, d: raw.directions, t: raw.t, f: raw.forces,
             limit: fin(raw.limit) && raw.limit > 0 ? raw.limit : 1 };
  }

  function buildScene(data) {
    var s = {
      planned: trajectory(data.planned), simulated: trajectory(data.simulated),
      start: pose(data.start), goal: pose(data.goal),
      name: data.vehicle && typeof data.vehicle.name === "string" ? data.vehicle.name : "vehicle"
    };
    var pts = [], tmin = Infinity, tmax = -Infinity;
    [s.planned, s.simulated].forEach(function (tr) {
      if (!tr) { return; }
      pts = pts.concat(tr.p);
      tmin = Math.min(tmin, tr.t[0]); tmax = Math.max(tmax, tr.t[tr.t.length - 1]);
    });
    if (data.t && data.t.length) {
      data.t.forEach(function (x) { if (fin(x)) { tmin = Math.min(tmin, x); tmax = Math.max(tmax, x); } });
    }
    if (s.start) { pts.push(s.start.p); }
    if (s.goal) { pts.push(s.goal.p); }
    if (!isFinite(tmin)) { tmin = 0; tmax = 0; }
    s.tmin = tmin; s.tmax = tmax;
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    pts.forEach(function (p) {
      for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
    });
    if (!pts.length) { lo = [-1, -1, 0]; hi = [1, 1, 1]; }
    var ext = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    var size = data.vehicle && isVec(data.vehicle.size, 3) ? data.vehicle.size.map(Math.abs) : null;
    if (!(ext > 0)) { ext = size ? 4 * Math.max(size[0], size[1], size[2]) : 1; }
    s.size = size || [0.12 * ext, 0.06 * ext, 0.05 * ext];
    s.shape = data.vehicle && data.vehicle.shape === "sphere" ? "sphere" : "box";
    s.thrust = thrustData(data.thrust);
    var pad = Math.max(s.size[0], s.size[1], s.size[2]) * 0.6 + 0.04 * ext;
    for (var k = 0; k < 3; k++) {
      var c = 0.5 * (lo[k] + hi[k]), h = Math.max(0.5 * (hi[k] - lo[k]) + pad, 0.15 * ext);
      lo[k] = c - h; hi[k] = c + h;
    }
    ext = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    var step = niceStep(ext / 5);
    for (k = 0; k < 3; k++) {
      lo[k] = Math.floor(lo[k] / step + 1e-9) * step; hi[k] = Math.ceil(hi[k] / step - 1e-9) * step;
    }
    s.lo = lo; s.hi = hi; s.step = step;
    s.center = mul(add(lo, hi), 0.5);
    s.radius = 0.5 * norm(sub(hi, lo));
    return s;
  }

  // ---- viewer ----------------------------------------------------------------------
  function Viewer(root, data) {
    var self = this;
    this.scene = buildScene(data || {});
    this.frames = 0; this.playing = false; this.time = this.scene.tmin;
    this.api = window.geoauvViewer = {
      frames: 0, time: this.time,
      play: function () { self.play(); }, pause: function () { self.pause(); },
      setTime: function (t) { self.setTime(t); }, redraw: function () { self.draw(); }
    };
    this.reset();
    this.buildDom(root);
  }

  Viewer.prototype.reset = function () {
    this.az = -135 / DEG; this.el = 25 / DEG; this.zoom = 1; this.panX = 0; this.panY = 0;
  };

  Viewer.prototype.buildDom = function (root) {
    var self = this, sc = this.scene, doc = document;
    function el(tag, attrs, text) {
      var e = doc.createElement(tag);
      Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
      if (text) { e.textContent = text; }
      return e;
    }
    root.textContent = "";
    this.canvas = el("canvas", { "class": "geoauv-canvas", tabindex: "0",
                                 "aria-label": "3D view of the planned and simulated motion" });
    var bar = el("div", { "class": "geoauv-controls" });
    this.btn = el("button", { type: "button", "data-geoauv": "play" }, "\u25B6 Play");
    this.slider = el("input", { type: "range", min: String(sc.tmin), max: String(sc.tmax),
                                step: "any", value: String(sc.tmin), "aria-label": "time",
                                "data-geoauv": "time" });
    this.readout = el("span", { "class": "geoauv-time", "data-geoauv": "readout" });
    this.speed = el("select", { "aria-label": "playback speed", "data-geoauv": "speed" });
    var dur = sc.tmax - sc.tmin, best = 1;
    [0.25, 0.5, 1, 2, 5, 10, 20, 50, 100].forEach(function (v) {
      var o = el("option", { value: String(v) }, "\u00D7" + v);
      self.speed.appendChild(o);
      if (Math.abs(Math.log((dur || 1) / v / 12)) < Math.abs(Math.log((dur || 1) / best / 12))) { best = v; }
    });
    this.speed.value = String(best);
    var rst = el("button", { type: "button", "data-geoauv": "reset" }, "Reset view");
    var hint = el("span", { "class": "geoauv-hint" },
                  "drag: rotate \u00B7 wheel: zoom \u00B7 shift-drag: pan \u00B7 double-click: reset");
    [this.btn, this.slider, this.readout, this.speed, rst, hint].forEach(function (e) { bar.appendChild(e); });
    root.appendChild(this.canvas); root.appendChild(bar);
    this.ctx = this.canvas.getContext("2d");
    if (dur <= 0) { this.btn.disabled = true; this.slider.disabled = true; }

    this.btn.addEventListener("click", function () { if (self.playing) { self.pause(); } else { self.play(); } });
    this.slider.addEventListener("input", function () { self.pause(); self.setTime(parseFloat(self.slider.value)); });
    rst.addEventListener("click", function () { self.reset(); self.draw(); });
    var c = this.canvas, drag = null;
    c.addEventListener("pointerdown", function (e) {
      drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
      try { c.setPointerCapture(e.pointerId); } catch (err) { /* capture is optional */ }
      e.preventDefault();
    });
    c.addEventListener("pointermove", function (e) {
      if (!drag) { return; }
      var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.pan) { self.panX += dx; self.panY += dy; } else {
        self.az += dx * 0.008;
        self.el = Math.max(-89 / DEG, Math.min(89 / DEG, self.el + dy * 0.008));
      }
      self.draw();
    });
    function end() { drag = null; }
    c.addEventListener("pointerup", end); c.addEventListener("pointercancel", end);
    c.addEventListener("contextmenu", function (e) { e.preventDefault(); });
    c.addEventListener("dblclick", function () { self.reset(); self.draw(); });
    c.addEventListener("wheel", function (e) {
      e.preventDefault();
      var d = e.deltaMode === 1 ? e.deltaY * 30 : e.deltaY;
      self.zoom = Math.max(0.2, Math.min(40, self.zoom * Math.exp(-d * 0.0015)));
      self.draw();
    }, { passive: false });
    c.addEventListener("keydown", function (e) {
      var st = (sc.tmax - sc.tmin) / 100;
      if (e.key === " ") { e.preventDefault(); self.btn.click(); }
      else if (e.key === "ArrowRight") { self.pause(); self.setTime(self.time + st); }
      else if (e.key === "ArrowLeft") { self.pause(); self.setTime(self.time - st); }
    });
    window.addEventListener("resize", function () { self.resize(); self.draw(); });
    this.resize();
  };

  Viewer.prototype.resize = function () {
    var dpr = window.devicePixelRatio || 1, w = this.canvas.clientWidth || 800;
    var h = this.canvas.clientHeight || Math.round(w * 0.6);
    this.W = w; this.H = h;
    this.canvas.width = Math.round(w * dpr); this.canvas.height = Math.round(h * dpr);
    this.ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  };

  Viewer.prototype.setTime = function (t) {
    var sc = this.scene;
    this.time = Math.max(sc.tmin, Math.min(sc.tmax, fin(t) ? t : sc.tmin));
    this.slider.value = String(this.time);
    this.draw();
  };

  Viewer.prototype.play = function () {
    var self = this, sc = this.scene;
    if (this.playing || sc.tmax <= sc.tmin) { return; }
    if (this.time >= sc.tmax) { this.time = sc.tmin; }
    this.playing = true; this.btn.textContent = "\u275A\u275A Pause";
    var last = null;
    function step(now) {
      if (!self.playing) { return; }
      if (last !== null) {
        self.time = Math.min(sc.tmax, self.time + (now - last) / 1000 * parseFloat(self.speed.value));
        self.slider.value = String(self.time);
      }
      last = now;
      self.draw();
      if (self.time >= sc.tmax) { self.pause(); } else { window.requestAnimationFrame(step); }
    }
    window.requestAnimationFrame(step);
  };

  Viewer.prototype.pause = function () {
    this.playing = false; this.btn.textContent = "\u25B6 Play";
  };

  // camera: looks along f (azimuth az from north towards east, elevation el downwards);
  // screen up is world up (-z) so depth grows downward on screen.
  Viewer.prototype.camera = function () {
    var ce = Math.cos(this.el), f = [ce * Math.cos(this.az), ce * Math.sin(this.az), Math.sin(this.el)];
    var u = unit(add([0, 0, -1], mul(f, f[2]))), r = cross(f, u), sc = this.scene;
    var dist = 4 * sc.radius;
    return { f: f, u: u, r: r, pos: sub(sc.center, mul(f, dist)),
             F: 0.5 * Math.min(this.W, this.H) * dist / sc.radius * this.zoom * 0.92 };
  };

  Viewer.prototype.project = function (p) {
    var cam = this.cam, v = sub(p, cam.pos), zc = Math.max(dot(v, cam.f), 1e-6 * this.scene.radius);
    return [this.W / 2 + this.panX + cam.F * dot(v, cam.r) / zc,
            this.H / 2 + this.panY - cam.F * dot(v, cam.u) / zc, zc];
  };

  Viewer.prototype.line = function (a, b, color, width, dash) {
    var ctx = this.ctx, p = this.project(a), q = this.project(b);
    ctx.strokeStyle = color; ctx.lineWidth = width || 1; ctx.setLineDash(dash || []);
    ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
  };

  Viewer.prototype.polyline = function (pts, color, width, dash, alpha) {
    if (pts.length < 2) { return; }
    var ctx = this.ctx;
    ctx.globalAlpha = alpha === undefined ? 1 : alpha;
    ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash || []);
    ctx.lineJoin = "round"; ctx.lineCap = "round";
    ctx.beginPath();
    for (var i = 0; i < pts.length; i++) {
      var s = this.project(pts[i]);
      if (i === 0) { ctx.moveTo(s[0], s[1]); } else { ctx.lineTo(s[0], s[1]); }
    }
    ctx.stroke(); ctx.globalAlpha = 1; ctx.setLineDash([]);
  };

  Viewer.prototype.text = function (s, x, y, color, align, base, font, halo) {
    var ctx = this.ctx;
    ctx.font = font || FONT; ctx.fillStyle = color || COL.text;
    ctx.textAlign = align || "left"; ctx.textBaseline = base || "middle";
    if (halo) {
      ctx.strokeStyle = "rgba(248,250,252,0.9)"; ctx.lineWidth = 3; ctx.lineJoin = "round";
      ctx.setLineDash([]); ctx.strokeText(s, x, y);
    }
    ctx.fillText(s, x, y);
  };

  Viewer.prototype.label3 = function (s, p, color, font) {
    var q = this.project(p);
    this.text(s, q[0], q[1], color || COL.muted, "center", "middle", font, true);
  };

  Viewer.prototype.drawFrame = function () {
    var sc = this.scene, lo = sc.lo, hi = sc.hi, st = sc.step, zb = hi[2], self = this, x, y, z;
    var eps = st * 1e-6;
    for (x = lo[0]; x <= hi[0] + eps; x += st) { this.line([x, lo[1], zb], [x, hi[1], zb], COL.grid, 1); }
    for (y = lo[1]; y <= hi[1] + eps; y += st) { this.line([lo[0], y, zb], [hi[0], y, zb], COL.grid, 1); }
    if (lo[2] <= 0 && hi[2] >= 0) {          // the sea surface, z = 0
      var ctx = this.ctx, cs = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]];
      ctx.beginPath();
      cs.forEach(function (c, i) {
        var s = self.project([c[0], c[1], 0]);
        if (i === 0) { ctx.moveTo(s[0], s[1]); } else { ctx.lineTo(s[0], s[1]); }
      });
      ctx.closePath(); ctx.globalAlpha = 0.10; ctx.fillStyle = COL.surface; ctx.fill();
      ctx.globalAlpha = 0.7; ctx.strokeStyle = COL.surface; ctx.lineWidth = 1; ctx.setLineDash([3, 4]);
      ctx.stroke(); ctx.setLineDash([]); ctx.globalAlpha = 1;
    }
    // vertical (depth) axis on the corner that is leftmost on screen, so that its labels
    // sit beside the scene rather than across the path
    var corners = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]], far = 0, best = Infinity;
    corners.forEach(function (c, i) { var sx = self.project([c[0], c[1], zb])[0]; if (sx < best) { best = sx; far = i; } });
    var cx = corners[far][0], cy = corners[far][1];
    this.line([cx, cy, lo[2]], [cx, cy, hi[2]], COL.frame, 1);
    var off = 0.05 * (hi[0] - lo[0] + hi[1] - lo[1]);
    var ox = cx === lo[0] ? -1.6 * off : 1.6 * off, oy = cy === lo[1] ? -1.6 * off : 1.6 * off;
    for (z = lo[2]; z <= hi[2] + eps; z += st) {
      this.line([cx, cy, z], [cx + ox * 0.3, cy + oy * 0.3, z], COL.frame, 1);
      this.label3(num(z, st), [cx + ox, cy + oy, z]);
    }
    // the axis name above the top of the depth axis, clear of its tick labels
    this.label3("D  z [m] \u2193", [cx + ox, cy + oy, lo[2] - 0.6 * st], COL.text, "bold " + FONT);
    // north / east tick labels on the bottom edges nearest the camera
    var yEdge = this.project([0.5 * (lo[0] + hi[0]), lo[1], zb])[2] < this.project([0.5 * (lo[0] + hi[0]), hi[1], zb])[2] ? lo[1] : hi[1];
    var xEdge = this.project([lo[0], 0.5 * (lo[1] + hi[1]), zb])[2] < this.project([hi[0], 0.5 * (lo[1] + hi[1]), zb])[2] ? lo[0] : hi[0];
    var sy = yEdge === lo[1] ? -1 : 1, sx = xEdge === lo[0] ? -1 : 1;
    this.line([lo[0], yEdge, zb], [hi[0], yEdge, zb], COL.frame, 1);
    this.line([xEdge, lo[1], zb], [xEdge, hi[1], zb], COL.frame, 1);
    for (x = lo[0]; x <= hi[0] + eps; x += st) { this.label3(num(x, st), [x, yEdge + sy * off, zb]); }
    for (y = lo[1]; y <= hi[1] + eps; y += st) {
      if (Math.abs(y - yEdge) > eps) { this.label3(num(y, st), [xEdge + sx * off, y, zb]); }
    }
    this.label3("N  x [m]", [0.5 * (lo[0] + hi[0]), yEdge + sy * 2.4 * off, zb], COL.text, "bold " + FONT);
    this.label3("E  y [m]", [xEdge + sx * 2.4 * off, 0.5 * (lo[1] + hi[1]), zb], COL.text, "bold " + FONT);
  };

  Viewer.prototype.drawPath = function (tr, color, width, dash) {
    var sc = this.scene, zb = sc.hi[2];
    this.polyline(tr.p.map(function (p) { return [p[0], p[1], zb]; }), "#9aa5b1", 1, dash, 0.35);
    var s = sample(tr, this.time), done = tr.p.slice(0, s.i + 1).concat([s.p]);
    this.polyline(done, color, width, dash, 1);
    this.polyline([s.p].concat(tr.p.slice(s.i + 1)), color, width * 0.8, dash, 0.45);
    this.line(s.p, [s.p[0], s.p[1], zb], "#9aa5b1", 1, [2, 3]);   // drop line to the bottom
    return s;
  };

  Viewer.prototype.triad = function (p, R, len, width, dash, labels) {
    for (var k = 0; k < 3; k++) {
      var e = [0, 0, 0]; e[k] = len;
      var tip = add(p, matVec(R, e));
      this.line(p, tip, COL.ax[k], width, dash);
      if (labels) { this.label3(labels[k], add(p, matVec(R, mul(e, 1.18))), COL.ax[k]); }
    }
    this.ctx.setLineDash([]);
  };

  Viewer.prototype.box = function (p, q, fill, stroke, alpha, dash) {
    var R = quatMat(q), h = mul(this.scene.size, 0.5), self = this, ctx = this.ctx, cam = this.cam;
    var faces = [[0, 1, [1, 0, 0]], [0, -1, [-1, 0, 0]], [1, 1, [0, 1, 0]], [1, -1, [0, -1, 0]],
                 [2, 1, [0, 0, 1]], [2, -1, [0, 0, -1]]].map(function (f) {
      var a = (f[0] + 1) % 3, b = (f[0] + 2) % 3, pts = [];
      [[-1, -1], [1, -1], [1, 1], [-1, 1]].forEach(function (ab) {
        var v = [0, 0, 0]; v[f[0]] = f[1] * h[f[0]]; v[a] = ab[0] * h[a]; v[b] = ab[1] * h[b];
        pts.push(add(p, matVec(R, v)));
      });
      var n = matVec(R, f[2]), c = mul(pts.reduce(add), 0.25);
      return { pts: pts, n: n, bow: f[0] === 0 && f[1] === 1, depth: dot(sub(c, cam.pos), cam.f) };
    });
    faces.sort(function (a, b) { return b.depth - a.depth; });
    var light = unit([0.3, 0.2, -1]);
    faces.forEach(function (f) {
      if (dot(f.n, cam.f) > 0 && alpha >= 0.99) { return; }    // hidden face of an opaque box
      ctx.beginPath();
      f.pts.forEach(function (w, i) {
        var s = self.project(w);
        if (i === 0) { ctx.moveTo(s[0], s[1]); } else { ctx.lineTo(s[0], s[1]); }
      });
      ctx.closePath();
      if (fill) {
        var shade = 0.55 + 0.45 * Math.max(0, dot(f.n, light));
        ctx.globalAlpha = alpha * shade; ctx.fillStyle = f.bow ? "#ffd166" : fill; ctx.fill();
      }
      ctx.globalAlpha = 1; ctx.strokeStyle = stroke; ctx.lineWidth = 1; ctx.setLineDash(dash || []);
      ctx.stroke();
    });
    ctx.setLineDash([]);
    return R;
  };

  Viewer.prototype.sphere = function (p, q, fill, stroke, dash) {
    // the vehicle as a sphere of diameter size[0]: shaded disc, body equator and meridian
    var R = quatMat(q), r = 0.5 * this.scene.size[0], ctx = this.ctx, self = this;
    var c = this.project(p), rad = this.cam.F * r / c[2];
    if (fill) {
      var g = ctx.createRadialGradient(c[0] - 0.35 * rad, c[1] - 0.35 * rad, 0.1 * rad, c[0], c[1], rad);
      g.addColorStop(0, "#e6ebf0"); g.addColorStop(1, fill);
      ctx.globalAlpha = 0.85; ctx.fillStyle = g;
      ctx.beginPath(); ctx.arc(c[0], c[1], rad, 0, 2 * Math.PI); ctx.fill(); ctx.globalAlpha = 1;
    }
    ctx.strokeStyle = stroke; ctx.lineWidth = 1; ctx.setLineDash(dash || []);
    ctx.beginPath(); ctx.arc(c[0], c[1], rad, 0, 2 * Math.PI); ctx.stroke();
    [[0, 1], [0, 2]].forEach(function (ab) {     // body x-y equator, x-z meridian
      ctx.beginPath();
      for (var i = 0; i <= 48; i++) {
        var a = 2 * Math.PI * i / 48, v = [0, 0, 0];
        v[ab[0]] = r * Math.cos(a); v[ab[1]] = r * Math.sin(a);
        var sp = self.project(add(p, matVec(R, v)));
        if (i === 0) { ctx.moveTo(sp[0], sp[1]); } else { ctx.lineTo(sp[0], sp[1]); }
      }
      ctx.stroke();
    });
    ctx.setLineDash([]);
    if (fill) {                                  // the bow: a yellow dot where body x exits
      var bow = add(p, matVec(R, [r, 0, 0])), b = this.project(bow);
      ctx.fillStyle = "#ffd166"; ctx.strokeStyle = "#46525e";
      ctx.beginPath(); ctx.arc(b[0], b[1], Math.max(3, 0.12 * rad), 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    }
    return R;
  };

  Viewer.prototype.body = function (p, q, fill, stroke, alpha, dash) {
    return this.scene.shape === "sphere" ? this.sphere(p, q, fill, stroke, dash)
                                         : this.box(p, q, fill, stroke, alpha, dash);
  };

  Viewer.prototype.thrusters = function (p, R) {
    // one arrow per thruster from its position along its direction, length ∝ thrust
    // (the force on the vehicle); the longest body dimension is the thrust limit
    var th = this.scene.thrust;
    if (!th || !th.t.length) { return; }
    var lo = 0, hi = th.t.length - 1, t = this.time;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (th.t[mid] <= t) { lo = mid; } else { hi = mid - 1; } }
    var f = th.f[lo], L = 1.2 * Math.max(this.scene.size[0], this.scene.size[1], this.scene.size[2]);
    var ctx = this.ctx;
    for (var k = 0; k < f.length; k++) {
      if (!fin(f[k]) || Math.abs(f[k]) < 1e-9 * th.limit) { continue; }
      var a = add(p, matVec(R, th.p[k])), b = add(a, mul(matVec(R, th.d[k]), L * f[k] / th.limit));
      var pa = this.project(a), pb = this.project(b);
      ctx.strokeStyle = COL.thrust; ctx.fillStyle = COL.thrust; ctx.lineWidth = 2; ctx.setLineDash([]);
      ctx.beginPath(); ctx.moveTo(pa[0], pa[1]); ctx.lineTo(pb[0], pb[1]); ctx.stroke();
      var dx = pb[0] - pa[0], dy = pb[1] - pa[1], len = Math.sqrt(dx * dx + dy * dy);
      if (len > 4) {
        var ux = dx / len, uy = dy / len, hs = Math.min(8, 0.4 * len);
        ctx.beginPath(); ctx.moveTo(pb[0], pb[1]);
        ctx.lineTo(pb[0] - hs * ux + 0.5 * hs * uy, pb[1] - hs * uy - 0.5 * hs * ux);
        ctx.lineTo(pb[0] - hs * ux - 0.5 * hs * uy, pb[1] - hs * uy + 0.5 * hs * ux);
        ctx.closePath(); ctx.fill();
      }
    }
  };

  Viewer.prototype.marker = function (p, color, ring, label) {
    var s = this.project(p), ctx = this.ctx;
    ctx.beginPath(); ctx.arc(s[0], s[1], 5, 0, 2 * Math.PI);
    if (ring) { ctx.strokeStyle = color; ctx.lineWidth = 2; ctx.stroke(); }
    else { ctx.fillStyle = color; ctx.fill(); }
    this.text(label, s[0] + 9, s[1] + 11, color, "left", "middle", "bold " + FONT, true);
  };

  Viewer.prototype.legend = function () {
    var sc = this.scene, ctx = this.ctx, rows = [];
    if (sc.planned) { rows.push(["line", COL.planned, [7, 5], "planned"]); }
    if (sc.simulated) { rows.push(["line", COL.simulated, [], "simulated"]); }
    if (sc.start) { rows.push(["dot", COL.start, null, "start"]); }
    if (sc.goal) { rows.push(["ring", COL.goal, null, "goal"]); }
    if (sc.lo[2] <= 0 && sc.hi[2] >= 0) { rows.push(["sea", COL.surface, null, "sea surface z = 0"]); }
    if (sc.planned || sc.simulated) {
      rows.push(["box", "#c9d3dd", null, sc.name + " at real size, " + fixed(sc.size[0], 2) +
                 (sc.shape === "sphere" ? " m across" : " \u00D7 " + fixed(sc.size[1], 2) + " \u00D7 " +
                  fixed(sc.size[2], 2) + " m") + " (bow yellow; body axes x y z)"]);
    }
    if (sc.thrust) { rows.push(["line", COL.thrust, [], "thrust (length \u221D force; " + fixed(sc.thrust.limit, 0) + " N = 1.2 \u00D7 size)"]); }
    if (!rows.length) { return; }
    ctx.font = FONT;
    var w = 0;
    rows.forEach(function (r) { w = Math.max(w, ctx.measureText(r[3]).width); });
    ctx.globalAlpha = 0.88; ctx.fillStyle = "#ffffff";
    ctx.fillRect(8, 8, w + 52, rows.length * 18 + 10); ctx.globalAlpha = 1;
    ctx.strokeStyle = "#c8d0d8"; ctx.lineWidth = 1; ctx.strokeRect(8, 8, w + 52, rows.length * 18 + 10);
    var self = this;
    rows.forEach(function (r, i) {
      var y = 22 + i * 18;
      ctx.setLineDash(r[2] || []);
      if (r[0] === "line") {
        ctx.strokeStyle = r[1]; ctx.lineWidth = 2.5; ctx.beginPath(); ctx.moveTo(16, y); ctx.lineTo(44, y); ctx.stroke();
      } else if (r[0] === "sea") {
        ctx.globalAlpha = 0.25; ctx.fillStyle = r[1]; ctx.fillRect(18, y - 5, 24, 10); ctx.globalAlpha = 1;
      } else if (r[0] === "box") {
        ctx.fillStyle = r[1]; ctx.fillRect(20, y - 5, 20, 10); ctx.fillStyle = "#ffd166"; ctx.fillRect(36, y - 5, 4, 10);
      } else {
        ctx.beginPath(); ctx.arc(30, y, 5, 0, 2 * Math.PI);
        if (r[0] === "ring") { ctx.strokeStyle = r[1]; ctx.lineWidth = 2; ctx.stroke(); } else { ctx.fillStyle = r[1]; ctx.fill(); }
      }
      ctx.setLineDash([]);
      self.text(r[3], 52, y, COL.text);
    });
  };

  Viewer.prototype.hud = function (cur, other) {
    var sc = this.scene, lines = ["t = " + fixed(this.time, 2) + " s  (" + fixed(sc.tmin, 2) +
                                  " \u2026 " + fixed(sc.tmax, 2) + " s)"];
    if (cur) {
      var R = quatMat(cur.q), e = euler(R);
      lines.push((cur.which) + ": x " + fixed(cur.p[0], 2) + "  y " + fixed(cur.p[1], 2) +
                 "  z " + fixed(cur.p[2], 2) + " m");
      lines.push("roll " + fixed(e[0], 1) + "\u00B0  pitch " + fixed(e[1], 1) + "\u00B0  yaw " + fixed(e[2], 1) + "\u00B0");
      if (other) { lines.push("|simulated \u2212 planned| = " + fixed(norm(sub(cur.p, other.p)), 3) + " m"); }
    }
    var ctx = this.ctx, w = 0;
    lines.forEach(function (s, i) {
      ctx.font = i === 0 ? "bold " + FONT : FONT; w = Math.max(w, ctx.measureText(s).width);
    });
    var x0 = this.W - w - 20;
    ctx.globalAlpha = 0.88; ctx.fillStyle = "#ffffff"; ctx.fillRect(x0 - 6, 8, w + 18, lines.length * 17 + 10);
    ctx.globalAlpha = 1; ctx.strokeStyle = "#c8d0d8"; ctx.lineWidth = 1; ctx.strokeRect(x0 - 6, 8, w + 18, lines.length * 17 + 10);
    for (var i = 0; i < lines.length; i++) {
      this.text(lines[i], x0, 21 + i * 17, COL.text, "left", "middle", i === 0 ? "bold " + FONT : FONT);
    }
  };

  Viewer.prototype.compass = function () {     // orientation of the NED axes, bottom left
    var ox = 46, oy = this.H - 46, cam = this.cam, names = ["N", "E", "D"];
    for (var k = 0; k < 3; k++) {
      var e = [0, 0, 0]; e[k] = 1;
      var dx = dot(e, cam.r) * 30, dy = -dot(e, cam.u) * 30, ctx = this.ctx;
      ctx.strokeStyle = COL.ax[k]; ctx.lineWidth = 2; ctx.setLineDash([]);
      ctx.beginPath(); ctx.moveTo(ox, oy); ctx.lineTo(ox + dx, oy + dy); ctx.stroke();
      this.text(names[k], ox + dx * 1.35, oy + dy * 1.35, COL.ax[k], "center", "middle", "bold " + FONT);
    }
  };

  Viewer.prototype.draw = function () {
    var sc = this.scene, ctx = this.ctx;
    ctx.setTransform(this.canvas.width / this.W, 0, 0, this.canvas.height / this.H, 0, 0);
    ctx.fillStyle = COL.bg; ctx.fillRect(0, 0, this.W, this.H);
    this.cam = this.camera();
    this.drawFrame();
    var sp = null, ss = null, L = Math.max(sc.size[0], sc.size[1], sc.size[2]);
    if (sc.planned) { sp = this.drawPath(sc.planned, COL.planned, 2.2, [7, 5]); sp.which = "planned"; }
    if (sc.simulated) { ss = this.drawPath(sc.simulated, COL.simulated, 2.6, []); ss.which = "simulated"; }
    if (sc.goal && sc.goal.q) { this.triad(sc.goal.p, quatMat(sc.goal.q), 0.8 * L, 1.5, [3, 3]); }
    if (sp && sc.planned.hasQ) { this.body(sp.p, sp.q, null, COL.planned, 1, [4, 3]); }
    var cur = ss || sp;
    if (cur) {
      var R = this.body(cur.p, cur.q, "#aab6c2", "#46525e", 0.9);
      this.triad(cur.p, R, 0.5 * sc.size[0] + 0.6 * L, 2, [], ["x", "y", "z"]);
      this.thrusters(cur.p, R);
    }
    if (sc.start) { this.marker(sc.start.p, COL.start, false, "start"); }
    if (sc.goal) { this.marker(sc.goal.p, COL.goal, true, "goal"); }
    if (!sc.planned && !sc.simulated) {
      this.text("no trajectory in the data", this.W / 2, this.H / 2, COL.muted, "center");
    }
    this.legend(); this.hud(cur, ss && sp ? sp : null); this.compass();
    this.readout.textContent = "t = " + fixed(this.time, 2) + " s / " + fixed(sc.tmax, 2) + " s";
    this.frames += 1;
    this.api.frames = this.frames; this.api.time = this.time;
    if (document.body && document.body.dataset.viewerReady !== "1") { document.body.dataset.viewerReady = "1"; }
  };

  function showError(root, msg) {
    if (root) {
      var p = document.createElement("p");
      p.className = "geoauv-error"; p.textContent = "3D view unavailable: " + msg;
      root.appendChild(p);
    }
  }

  function start() {
    var root = document.getElementById("geoauv-viewer"), node = document.getElementById("geoauv-data");
    if (!root) { root = document.createElement("div"); root.id = "geoauv-viewer"; document.body.appendChild(root); }
    var data = null;
    try {
      data = node ? JSON.parse(node.textContent || "null") : null;
    } catch (err) {
      console.error("geoauv viewer: the embedded data is not valid JSON:", err);
      showError(root, "invalid data");
      return;
    }
    try {
      var v = new Viewer(root, data && typeof data === "object" ? data : {});
      var origDraw = v.draw;
      v.draw = function () {        // never let a drawing error escape an event handler
        try { origDraw.call(v); } catch (err) {
          v.playing = false; v.draw = function () {};
          console.error("geoauv viewer: drawing failed:", err);
          showError(root, String(err && err.message || err));
        }
      };
      v.draw();
    } catch (err) {
      console.error("geoauv viewer: could not start:", err);
      showError(root, String(err && err.message || err));
    }
  }

  if (document.readyState === "loading") { document.addEventListener("DOMContentLoaded", start); } else { start(); }
})();
