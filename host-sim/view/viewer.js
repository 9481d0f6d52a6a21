// The viewer of `host-sim view` (host-sim/view/README.md): a canvas 2D drawing with its own
// perspective projection of the navigation frame (z up), the frames of the page's data block, a
// time slider and the per-axis error plot. No library, no network.
(function () {
  'use strict';

  var errorLog = document.getElementById('bracelet-error-log');
  var statusEl = document.getElementById('bracelet-status');
  var errors = [];
  function logError(msg) {
    errors.push(String(msg));
    errorLog.textContent = errors.join('\n');
    errorLog.hidden = false;
  }
  window.addEventListener('error', function (e) { logError(e.message); });

  var D = JSON.parse(document.getElementById('bracelet-data').textContent);
  var ARM = D.mode === 'arm';
  var N = D.frames;
  var PER = ARM ? 6 : 3;  // numbers per frame in est / ref
  var S = 1e-4;           // positions are integers of 0.1 mm

  // Colours: also what the browser test looks for at the drawn places.
  var C = {
    background: '#ffffff', grid: '#e3e6ea', floor: '#c9ced6',
    axis: ['#d62728', '#2ca02c', '#1f77b4'],
    anchor: '#c08000', shoulder: '#303030',
    unit: ['#1f5fbf', '#e8710a'],   // upper arm (or the tag), forearm
    ghost: '#a8a8a8', ghostTrail: '#cfcfcf',
    trail: ['#8fb0e0', '#f3b98a'],
    text: '#202020'
  };

  // ---- data access
  function pointOf(arr, k, j) {
    if (!arr) return null;
    var i = k * PER + 3 * j;
    if (arr[i] === null || arr[i + 1] === null || arr[i + 2] === null) return null;
    return [arr[i] * S, arr[i + 1] * S, arr[i + 2] * S];
  }
  function quatOf(k) {
    if (!D.q) return null;
    var i = 4 * k;
    if (D.q[i] === null) return null;
    var q = [D.q[i], D.q[i + 1], D.q[i + 2], D.q[i + 3]];
    var n = Math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    return n > 0 ? [q[0] / n, q[1] / n, q[2] / n, q[3] / n] : null;
  }
  function rotate(q, v) {  // q (scalar first) applied to v
    var w = q[0], x = q[1], y = q[2], z = q[3];
    var tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]), tz = 2 * (x * v[1] - y * v[0]);
    return [v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz),
            v[2] + w * tz + (x * ty - y * tx)];
  }
  var units = ARM ? 2 : 1;

  // Per-axis error [cm] per frame and unit (null where either is missing).
  var err = [];
  for (var u = 0; u < units; ++u) {
    var eu = [];
    for (var k = 0; k < N; ++k) {
      var e = pointOf(D.est, k, u), r = pointOf(D.ref, k, u);
      eu.push(e && r ? [100 * (e[0] - r[0]), 100 * (e[1] - r[1]), 100 * (e[2] - r[2])] : null);
    }
    err.push(eu);
  }

  // ---- scene bounds and camera: the whole room (anchors and paths) or near (the paths and the
  // shoulder), chosen with the view menu or #view=room|near in the URL.
  function Bounds() { this.lo = [Infinity, Infinity, Infinity]; this.hi = [-Infinity, -Infinity, -Infinity]; }
  Bounds.prototype.grow = function (p) {
    if (!p) return;
    for (var c = 0; c < 3; ++c) { this.lo[c] = Math.min(this.lo[c], p[c]); this.hi[c] = Math.max(this.hi[c], p[c]); }
  };
  var room = new Bounds(), focus = new Bounds();
  D.anchors.forEach(function (a) { room.grow(a.p); });
  [room, focus].forEach(function (b) {
    if (D.shoulder) b.grow(D.shoulder);
    for (var k2 = 0; k2 < N; ++k2)
      for (var u2 = 0; u2 < units; ++u2) { b.grow(pointOf(D.est, k2, u2)); b.grow(pointOf(D.ref, k2, u2)); }
  });
  if (!isFinite(room.lo[0])) { room.lo = [-1, -1, 0]; room.hi = [1, 1, 1]; focus = room; }
  var lo = room.lo, hi = room.hi;
  // The camera looks across the motion: from the horizontal direction in which the estimate's
  // points spread least (the minor axis of their x-y covariance), so that a swing is seen side on.
  var azHome = (function () {
    var n = 0, mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
    for (var k = 0; k < N; ++k)
      for (var u = 0; u < units; ++u) {
        var p = pointOf(D.est, k, u);
        if (!p) continue;
        ++n;
        var dx = p[0] - mx, dy = p[1] - my;
        mx += dx / n;
        my += dy / n;
        sxx += dx * (p[0] - mx);
        syy += dy * (p[1] - my);
        sxy += dx * (p[1] - my);
      }
    if (n < 2 || sxx + syy < 1e-9) return -2.2;
    var major = 0.5 * Math.atan2(2 * sxy, sxx - syy);
    var az = major + Math.PI / 2;        // the minor axis
    if (Math.sin(az) > 0) az -= Math.PI;  // of its two ends, the one towards -y
    return az;
  })();
  function home(b) {
    var r = Math.max(0.3, 0.5 * Math.hypot(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]));
    return { centre: [(b.lo[0] + b.hi[0]) / 2, (b.lo[1] + b.hi[1]) / 2, (b.lo[2] + b.hi[2]) / 2],
             radius: r, az: azHome, el: 0.35, dist: 2.6 * r };
  }
  // The view menu: 'near' frames the arm (arm mode) or the path (tag mode), 'room' the anchors too.
  var viewEl = document.getElementById('bracelet-view');
  viewEl.options[0].textContent = ARM ? 'arm' : 'path';
  var hv = /[#&]view=(room|near)/.exec(window.location.hash);
  viewEl.value = hv ? hv[1] : ARM ? 'near' : 'room';
  var HOME, cam, centre, radius;
  function resetCamera() {
    HOME = home(viewEl.value === 'near' ? focus : room);
    centre = HOME.centre;
    radius = HOME.radius;
    cam = { az: HOME.az, el: HOME.el, dist: HOME.dist };
  }
  resetCamera();
  var FOV = 0.8;  // vertical field of view [rad]

  var scene = document.getElementById('bracelet-scene');
  var plot = document.getElementById('bracelet-errors');
  var g = scene.getContext('2d'), gp = plot.getContext('2d');

  function layout() {
    var w = Math.max(320, Math.floor(document.documentElement.clientWidth - 24));
    scene.width = w;
    // From the width alone: a headless screenshot resizes the window's height after the load.
    scene.height = Math.max(240, Math.min(640, Math.floor(w * 0.55)));
    plot.width = w;
    plot.height = 170;
  }

  function view() {
    var ce = Math.cos(cam.el), eye = [centre[0] + cam.dist * ce * Math.cos(cam.az),
                                      centre[1] + cam.dist * ce * Math.sin(cam.az),
                                      centre[2] + cam.dist * Math.sin(cam.el)];
    var f = [centre[0] - eye[0], centre[1] - eye[1], centre[2] - eye[2]];
    var fn = Math.hypot(f[0], f[1], f[2]);
    f = [f[0] / fn, f[1] / fn, f[2] / fn];
    var r = [f[1], -f[0], 0];  // f x z
    var rn = Math.hypot(r[0], r[1]);
    r = [r[0] / rn, r[1] / rn, 0];
    var up = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    return { eye: eye, f: f, r: r, u: up, F: 0.5 * scene.height / Math.tan(FOV / 2),
             cx: scene.width / 2, cy: scene.height / 2 };
  }
  function project(V, p) {
    if (!p) return null;
    var d = [p[0] - V.eye[0], p[1] - V.eye[1], p[2] - V.eye[2]];
    var z = d[0] * V.f[0] + d[1] * V.f[1] + d[2] * V.f[2];
    if (z < 0.05) return null;
    var x = d[0] * V.r[0] + d[1] * V.r[1] + d[2] * V.r[2];
    var y = d[0] * V.u[0] + d[1] * V.u[1] + d[2] * V.u[2];
    return [V.cx + V.F * x / z, V.cy - V.F * y / z];
  }

  // ---- drawing primitives
  function line(V, a, b, colour, width) {
    var pa = project(V, a), pb = project(V, b);
    if (!pa || !pb) return;
    g.strokeStyle = colour;
    g.lineWidth = width;
    g.beginPath();
    g.moveTo(pa[0], pa[1]);
    g.lineTo(pb[0], pb[1]);
    g.stroke();
  }
  function polyline(V, pts, colour, width) {
    g.strokeStyle = colour;
    g.lineWidth = width;
    g.beginPath();
    var pen = false;
    pts.forEach(function (p) {
      var s = project(V, p);
      if (!s) { pen = false; return; }
      if (pen) g.lineTo(s[0], s[1]); else g.moveTo(s[0], s[1]);
      pen = true;
    });
    g.stroke();
  }
  function disc(V, p, rpx, colour) {
    var s = project(V, p);
    if (!s) return null;
    g.fillStyle = colour;
    g.beginPath();
    g.arc(s[0], s[1], rpx, 0, 2 * Math.PI);
    g.fill();
    return s;
  }
  function square(V, p, half, colour) {
    var s = project(V, p);
    if (!s) return null;
    g.fillStyle = colour;
    g.fillRect(s[0] - half, s[1] - half, 2 * half, 2 * half);
    return s;
  }
  function label(s, text, dx, dy) {
    if (!s) return;
    g.fillStyle = C.text;
    g.font = '12px sans-serif';
    g.fillText(text, s[0] + dx, s[1] + dy);
  }

  var frame = 0;
  var TRAIL_S = 3;  // trail length [s]

  function drawScene() {
    var V = view();
    g.fillStyle = C.background;
    g.fillRect(0, 0, scene.width, scene.height);
    // Floor grid (z = 0) over the scene's extent, 0.5 m spacing.
    var x0 = Math.floor(lo[0] * 2 - 1) / 2, x1 = Math.ceil(hi[0] * 2 + 1) / 2;
    var y0 = Math.floor(lo[1] * 2 - 1) / 2, y1 = Math.ceil(hi[1] * 2 + 1) / 2;
    for (var x = x0; x <= x1 + 1e-9; x += 0.5) line(V, [x, y0, 0], [x, y1, 0], C.grid, 1);
    for (var y = y0; y <= y1 + 1e-9; y += 0.5) line(V, [x0, y, 0], [x1, y, 0], C.grid, 1);
    // Navigation frame axes at the origin, 0.5 m: x east (red), y north (green), z up (blue).
    for (var a = 0; a < 3; ++a) {
      var tip = [0, 0, 0];
      tip[a] = 0.5;
      line(V, [0, 0, 0], tip, C.axis[a], 2);
      label(project(V, tip), 'xyz'[a], 3, -3);
    }
    var st = { frame: frame, t_s: frame * D.dt_s, canvas: scene.getBoundingClientRect().toJSON(),
               anchors: [], units: [], ghost: [], shoulder: null };
    D.anchors.forEach(function (an) { line(V, an.p, [an.p[0], an.p[1], 0], C.floor, 1); });
    // Trails of the last TRAIL_S seconds: reference (grey) then estimate (light colour).
    var k0 = Math.max(0, frame - Math.round(TRAIL_S / D.dt_s));
    for (var u3 = 0; u3 < units; ++u3) {
      var rt = [], et = [];
      for (var k = k0; k <= frame; ++k) { rt.push(pointOf(D.ref, k, u3)); et.push(pointOf(D.est, k, u3)); }
      if (!ARM) {  // a walk: the whole reference path as a faint line
        var all = [];
        for (var k3 = 0; k3 < N; ++k3) all.push(pointOf(D.ref, k3, 0));
        polyline(V, all, C.grid, 1);
      }
      polyline(V, rt, C.ghostTrail, 2);
      polyline(V, et, C.trail[u3], 2);
    }
    // The reference as a ghost, then the estimate on top.
    var sh = D.shoulder;
    var rp = [], ep = [];
    for (var u4 = 0; u4 < units; ++u4) { rp.push(pointOf(D.ref, frame, u4)); ep.push(pointOf(D.est, frame, u4)); }
    // Drawn in this order: the ghost's segments, the estimate's segments, the ghost's units, the
    // tag's axes, the estimate's units, the anchors on top (so that each marker's centre shows its
    // own colour unless another marker covers it).
    if (ARM) {
      polyline(V, [sh, rp[0], rp[1]], C.ghost, 5);
      // Segments: shoulder - upper-arm unit (upper arm), upper-arm unit - forearm unit (forearm).
      if (sh && ep[0]) line(V, sh, ep[0], C.unit[0], 4);
      if (ep[0] && ep[1]) line(V, ep[0], ep[1], C.unit[1], 4);
      st.shoulder = sh ? square(V, sh, 5, C.shoulder) : null;
      label(st.shoulder, 'shoulder', 8, 4);
    }
    rp.forEach(function (p) { st.ghost.push(disc(V, p, 8, C.ghost)); });
    if (!ARM) {
      // The tag's body axes (x red, y green, z blue), 0.25 m, under its marker.
      var q = quatOf(frame);
      if (q && ep[0]) {
        for (var a2 = 0; a2 < 3; ++a2) {
          var v = [0, 0, 0];
          v[a2] = 0.25;
          var w = rotate(q, v);
          line(V, ep[0], [ep[0][0] + w[0], ep[0][1] + w[1], ep[0][2] + w[2]], C.axis[a2], 2);
        }
      }
    }
    for (var u5 = 0; u5 < units; ++u5) st.units.push(disc(V, ep[u5], 5, C.unit[u5]));
    // Anchors: squares with their ids.
    D.anchors.forEach(function (an) {
      var s = square(V, an.p, 6, C.anchor);
      label(s, String(an.id), 8, -8);
      st.anchors.push(s);
    });
    // Legend.
    g.font = '12px sans-serif';
    var items = ARM ? [[C.unit[0], 'upper arm (shoulder - unit)'], [C.unit[1], 'forearm (unit - unit)'],
                       [C.ghost, 'reference'], [C.anchor, 'anchors']]
                    : [[C.unit[0], 'tag estimate'], [C.ghost, 'reference'], [C.anchor, 'anchors']];
    items.forEach(function (it, i) {
      g.fillStyle = it[0];
      g.fillRect(10, 10 + 18 * i, 12, 12);
      g.fillStyle = C.text;
      g.fillText(it[1], 28, 21 + 18 * i);
    });
    return st;
  }

  // ---- error plot: one panel per unit, x y z error [cm] against time, a cursor at the frame
  var PAD = { l: 44, r: 10, t: 18, b: 22 };
  function panels() {
    var w = (plot.width - 10 * (units - 1)) / units, out = [];
    for (var u = 0; u < units; ++u)
      out.push({ x: u * (w + 10) + PAD.l, y: PAD.t, w: w - PAD.l - PAD.r, h: plot.height - PAD.t - PAD.b });
    return out;
  }
  var errMax = err.map(function (eu) {
    var m = 0;
    eu.forEach(function (e) { if (e) m = Math.max(m, Math.abs(e[0]), Math.abs(e[1]), Math.abs(e[2])); });
    return m > 0 ? m * 1.1 : 1;
  });
  function drawPlot() {
    gp.fillStyle = C.background;
    gp.fillRect(0, 0, plot.width, plot.height);
    gp.font = '11px sans-serif';
    var P = panels(), T = Math.max(1, N - 1);
    P.forEach(function (p, u) {
      var m = errMax[u];
      var X = function (k) { return p.x + p.w * k / T; };
      var Y = function (v) { return p.y + p.h / 2 - (p.h / 2) * v / m; };
      gp.strokeStyle = C.floor;
      gp.lineWidth = 1;
      gp.strokeRect(p.x, p.y, p.w, p.h);
      gp.beginPath();
      gp.moveTo(p.x, Y(0));
      gp.lineTo(p.x + p.w, Y(0));
      gp.stroke();
      gp.fillStyle = C.text;
      gp.fillText((ARM ? D.labels[u] : 'tag') + ' error [cm]', p.x, p.y - 5);
      gp.fillText('+' + m.toFixed(m < 10 ? 1 : 0), p.x - 40, p.y + 10);
      gp.fillText('-' + m.toFixed(m < 10 ? 1 : 0), p.x - 40, p.y + p.h);
      gp.fillText((N * D.dt_s).toFixed(0) + ' s', p.x + p.w - 24, p.y + p.h + 15);
      if (!D.ref) { gp.fillText('no reference', p.x + 10, p.y + p.h / 2 - 4); return; }
      gp.lineWidth = 2;
      for (var a = 0; a < 3; ++a) {
        gp.strokeStyle = C.axis[a];
        gp.beginPath();
        var pen = false;
        for (var k = 0; k < N; ++k) {
          var e = err[u][k];
          if (!e) { pen = false; continue; }
          if (pen) gp.lineTo(X(k), Y(e[a])); else gp.moveTo(X(k), Y(e[a]));
          pen = true;
        }
        gp.stroke();
        gp.fillStyle = C.axis[a];
        gp.fillText('xyz'[a], p.x + p.w - 40 + 12 * a, p.y - 5);
      }
      gp.strokeStyle = C.text;
      gp.beginPath();
      gp.moveTo(X(frame), p.y);
      gp.lineTo(X(frame), p.y + p.h);
      gp.stroke();
    });
  }

  // ---- controls and playback
  var playBtn = document.getElementById('bracelet-play');
  var slider = document.getElementById('bracelet-slider');
  var timeEl = document.getElementById('bracelet-time');
  var speedEl = document.getElementById('bracelet-speed');
  slider.max = String(N - 1);
  var playing = false, lastMs = 0, playT = 0;

  function draw() {
    var st = drawScene();
    drawPlot();
    slider.value = String(frame);
    timeEl.textContent = (frame * D.dt_s).toFixed(2) + ' s / ' + ((N - 1) * D.dt_s).toFixed(2) + ' s';
    st.plot = plot.getBoundingClientRect().toJSON();
    st.errors = errors.length;
    statusEl.textContent = JSON.stringify(st);
  }
  function seek(k) {
    frame = Math.max(0, Math.min(N - 1, k));
    playT = frame * D.dt_s;
    draw();
  }
  // Playback on a 20 ms timer (the frames are 25 Hz or slower), time from performance.now(): a
  // timer also runs where animation frames do not (a hidden tab, a headless browser's virtual
  // time).
  var TICK_MS = 20;
  function tick() {
    if (!playing) return;
    var ms = window.performance.now();
    playT += (ms - lastMs) / 1000 * Number(speedEl.value);
    lastMs = ms;
    var k = Math.floor(playT / D.dt_s + 1e-9);
    if (k >= N - 1) { frame = N - 1; setPlaying(false); draw(); return; }
    if (k !== frame) { frame = k; draw(); }
    window.setTimeout(tick, TICK_MS);
  }
  function setPlaying(on) {
    playing = on;
    playBtn.textContent = on ? 'Pause' : 'Play';
    if (on) {
      if (frame >= N - 1) seek(0);
      lastMs = window.performance.now();
      window.setTimeout(tick, TICK_MS);
    }
  }
  playBtn.addEventListener('click', function () { setPlaying(!playing); });
  slider.addEventListener('input', function () { seek(Number(slider.value)); });
  document.addEventListener('keydown', function (e) {
    if (e.target === slider) return;
    if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
    if (e.key === 'ArrowRight') seek(frame + 1);
    if (e.key === 'ArrowLeft') seek(frame - 1);
  });
  plot.addEventListener('click', function (e) {
    var rect = plot.getBoundingClientRect(), x = e.clientX - rect.left;
    panels().forEach(function (p) {
      if (x >= p.x && x <= p.x + p.w) seek(Math.round((x - p.x) / p.w * (N - 1)));
    });
  });
  var drag = null;
  scene.addEventListener('mousedown', function (e) { drag = [e.clientX, e.clientY]; });
  window.addEventListener('mouseup', function () { drag = null; });
  window.addEventListener('mousemove', function (e) {
    if (!drag) return;
    cam.az -= (e.clientX - drag[0]) * 0.01;
    cam.el = Math.max(-1.4, Math.min(1.4, cam.el + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    draw();
  });
  scene.addEventListener('wheel', function (e) {
    e.preventDefault();
    cam.dist = Math.max(0.2 * radius, Math.min(20 * radius, cam.dist * Math.exp(e.deltaY * 0.001)));
    draw();
  }, { passive: false });
  scene.addEventListener('dblclick', function () { resetCamera(); draw(); });
  viewEl.addEventListener('change', function () { resetCamera(); draw(); });
  window.addEventListener('resize', function () { layout(); draw(); });

  // ---- header: what is shown, and the RMSE over every estimate row
  var info = [D.mode + ' mode', N + ' frames at ' + (1 / D.dt_s).toFixed(2) + ' Hz',
              'estimate ' + D.estimate];
  if (D.recording) info.push('recording ' + D.recording);
  if (D.rmse_cm) {
    D.rmse_cm.forEach(function (r, u) {
      info.push((ARM ? D.labels[u] : 'tag') + ' RMSE x y z ' + r.map(function (v) { return v.toFixed(2); }).join(' ') + ' cm');
    });
  } else {
    info.push(D.ref ? 'no overlap with the reference' : 'no reference');
  }
  document.getElementById('bracelet-info').textContent = info.join(' | ');

  layout();
  var m = /[#&]t=([0-9.]+)/.exec(window.location.hash);
  seek(m ? Math.round(Number(m[1]) / D.dt_s) : 0);
  if (/[#&]play=1/.test(window.location.hash)) setPlaying(true);
})();
