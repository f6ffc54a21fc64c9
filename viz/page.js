// twolink-pin: the offline page of one recorded motion.  The meshcat viewer (inlined
// before this script) draws the arm and replays its animation; this script loads the
// scene from the embedded data, draws the plots as SVG, keeps a cursor on them at the
// animation's time, reveals the tip trail up to that time, and seeks on request
// (URL fragment "#t=SECONDS", the slider, a click on a plot, or window.twolink.seek(t));
// the button or the space bar plays and pauses.
// It makes no network request.
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("twolink-data").textContent);
  // meshcat puts its controls at the top right of its element's parent: the viewer
  // draws in #scene-view so that they sit in the scene pane's corner, not over the title.
  var viewer = new MeshCat.Viewer(document.getElementById("scene-view"));
  function bytes(b64) {
    var s = atob(b64), out = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  data.commands.forEach(function (c) { viewer.handle_command_bytearray(bytes(c)); });
  var animator = viewer.animator;
  var t0 = data.t0, duration = data.duration;

  function now() {  // animation time [s] from the start of the motion
    var a = animator.actions;
    return a.length ? a[0].time : 0;
  }

  // ---------------------------------------------------------------- plots (SVG)
  var NS = "http://www.w3.org/2000/svg", W = 460, H = 170, L = 52, R = 8, T = 22, B = 26;
  var cursors = [];
  function el(name, attrs, parent) {
    var e = document.createElementNS(NS, name);
    for (var k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function niceTicks(lo, hi, n) {
    var step = Math.pow(10, Math.floor(Math.log10((hi - lo) / n || 1)));
    [1, 2, 5, 10].some(function (m) { if ((hi - lo) / (step * m) <= n) { step *= m; return true; } return false; });
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) out.push(Math.abs(v) < 1e-12 ? 0 : v);
    return out;
  }
  var tx = function (t) { return L + (W - L - R) * (t - data.plot_t[0]) / ((data.plot_t[data.plot_t.length - 1] - data.plot_t[0]) || 1); };
  data.plots.forEach(function (plot) {
    var box = document.createElement("figure");
    box.className = "plot";
    document.getElementById("plots").appendChild(box);
    var svg = el("svg", {viewBox: "0 0 " + W + " " + H, role: "img", "aria-label": plot.title}, box);
    var lo = Infinity, hi = -Infinity;
    plot.series.forEach(function (s) { s.values.forEach(function (v) { if (v < lo) lo = v; if (v > hi) hi = v; }); });
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    var pad = 0.05 * (hi - lo); lo -= pad; hi += pad;
    var ty = function (v) { return T + (H - T - B) * (hi - v) / (hi - lo); };
    niceTicks(lo, hi, 5).forEach(function (v) {
      el("line", {x1: L, x2: W - R, y1: ty(v), y2: ty(v), "class": "grid"}, svg);
      el("text", {x: L - 4, y: ty(v) + 4, "class": "tick", "text-anchor": "end"}, svg).textContent = +v.toPrecision(3);
    });
    niceTicks(data.plot_t[0], data.plot_t[data.plot_t.length - 1], 6).forEach(function (t) {
      el("text", {x: tx(t), y: H - 8, "class": "tick", "text-anchor": "middle"}, svg).textContent = +t.toPrecision(3);
    });
    el("text", {x: L - 12, y: H - 8, "class": "tick", "text-anchor": "end"}, svg).textContent = "t [s]";
    el("text", {x: L, y: 14, "class": "title"}, svg).textContent = plot.title + " [" + plot.unit + "]";
    var caption = document.createElement("figcaption");
    plot.series.forEach(function (s) {
      var label = document.createElement("span");
      label.style.color = s.colour;
      label.textContent = s.label;
      caption.appendChild(label);
      var pts = s.values.map(function (v, i) { return tx(data.plot_t[i]).toFixed(1) + "," + ty(v).toFixed(1); });
      el("polyline", {points: pts.join(" "), fill: "none", stroke: s.colour, "stroke-width": 1.3}, svg);
    });
    box.appendChild(caption);
    el("rect", {x: L, y: T, width: W - L - R, height: H - T - B, "class": "frame"}, svg);
    cursors.push(el("line", {x1: L, x2: L, y1: T, y2: H - B, "class": "cursor"}, svg));
    svg.addEventListener("click", function (evt) {
      var r = svg.getBoundingClientRect(), x = (evt.clientX - r.left) * W / r.width;
      var first = data.plot_t[0], last = data.plot_t[data.plot_t.length - 1];
      seek(first + (x - L) / (W - L - R) * (last - first) - t0);
    });
  });

  // ---------------------------------------------------------------- trail and time
  var trail = null, readout = document.getElementById("time-readout");
  function trailObject() {
    if (trail === null && data.trail) trail = viewer.scene_tree.find(data.trail.path.split("/").filter(Boolean).concat(["<object>"])).object;
    return trail;
  }
  var shown = -1;
  // ---------------------------------------------------------------- play/pause and scrub bar
  var button = document.getElementById("play-button"), slider = document.getElementById("time-slider");
  slider.max = duration;
  slider.step = Math.max(duration / 2000, 1e-4);
  slider.addEventListener("input", function () { seek(parseFloat(slider.value)); });
  button.addEventListener("click", function () {
    if (animator.playing) { animator.pause(); }
    else { if (now() >= duration - 1e-9) seek(0); animator.play(); }
  });
  document.addEventListener("keydown", function (evt) {  // space: play/pause
    if (evt.key === " " && evt.target === document.body) { evt.preventDefault(); button.click(); }
  });
  function update() {
    button.textContent = animator.playing ? "pause" : "play";
    var t = now();
    if (t !== shown) {
      shown = t;
      var x = tx(t0 + t);
      cursors.forEach(function (c) { c.setAttribute("x1", x); c.setAttribute("x2", x); });
      readout.textContent = "t = " + (t0 + t).toFixed(2) + " s";
      if (document.activeElement !== slider) slider.value = t;
      var line = trailObject();
      if (line && line.geometry) {
        var k = Math.round(t * data.trail.fps), n = Math.round(data.trail.seconds * data.trail.fps);
        var start = Math.max(0, k - n);
        line.geometry.setDrawRange(start, k - start + 1);
        viewer.set_dirty();
      }
    }
    requestAnimationFrame(update);
  }

  function seek(t) {  // t [s] from the start of the motion; pauses the animation there
    t = Math.max(0, Math.min(duration, +t || 0));
    animator.pause();
    animator.seek(t);
    animator.display_progress(t);
    return t;
  }

  var match = /[#&?]t=([0-9.eE+-]+)/.exec(location.hash + location.search);
  if (match) seek(parseFloat(match[1]) - t0);
  window.twolink = {
    seek: function (t) { return t0 + seek(t - t0); },  // t [s] on the trajectory's clock
    time: function () { return t0 + now(); },
    play: function () { animator.play(); },
    pause: function () { animator.pause(); },
    // Resolves after two frames are drawn, so that a screenshot shows the current state.
    drawn: function () { return new Promise(function (ok) { requestAnimationFrame(function () { requestAnimationFrame(function () { ok(t0 + now()); }); }); }); },
    duration: duration
  };
  update();
  document.body.setAttribute("data-ready", "1");
})();
