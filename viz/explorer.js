// twolink-pin spring explorer: sliders for the springs, dampers and start; on every
// change the motion is recomputed here (explorer_dynamics.js), the meshcat arm replays
// it and the plots, equilibria and frequencies follow.  Settings live in the URL
// fragment (#k=K1,K2&q0=R1,R2&d=D1,D2&q=Q1,Q2&v=V1,V2&t=T).  It makes no network request.
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("twolink-data").textContent);
  var P = window.TwolinkPlanar, Plots = window.TwolinkPlots;
  var viewer = TwolinkScene.open(document.getElementById("scene-view"), data.commands);  // scene.js, as page.js
  function node(path) { return viewer.scene_tree.find(path.split("/").filter(Boolean)); }
  var RTOL = data.rtol, ATOL = data.atol, STEP = 0.01;  // [s] between samples

  // ---------------------------------------------------------------- settings
  var KEYS = [  // [state key, joint, label, unit, range key]
    ["k", 0, "spring stiffness k1", "N m/rad", "k"], ["k", 1, "spring stiffness k2", "N m/rad", "k"],
    ["q0", 0, "rest angle r1", "rad", "angle"], ["q0", 1, "rest angle r2", "rad", "angle"],
    ["d", 0, "damping d1", "N m s/rad", "d"], ["d", 1, "damping d2", "N m s/rad", "d"],
    ["q", 0, "initial angle q1", "rad", "angle"], ["q", 1, "initial angle q2", "rad", "angle"],
    ["v", 0, "initial velocity v1", "rad/s", "v"], ["v", 1, "initial velocity v2", "rad/s", "v"],
    ["t_final", -1, "duration", "s", "t"]];
  function copy(s) {
    return {k: s.k.slice(), q0: s.q0.slice(), d: s.d.slice(), q: s.q.slice(), v: s.v.slice(), t_final: s.t_final};
  }
  var state = copy(data.start);
  function merged(over) {  // the current settings with some replaced (numbers checked)
    var s = copy(state);
    over = over || {};
    ["k", "q0", "d", "q", "v"].forEach(function (key) {
      if (over[key] === undefined) return;
      var x = over[key];
      if (!Array.isArray(x) || x.length !== 2 || !x.every(function (y) { return typeof y === "number" && isFinite(y); }))
        throw new Error(key + " must be two finite numbers, got " + JSON.stringify(x));
      s[key] = x.slice();
    });
    if (over.t_final !== undefined) s.t_final = +over.t_final;
    if (!(s.t_final > 0 && s.t_final <= data.max_duration))
      throw new Error("t_final must be in (0, " + data.max_duration + "] s, got " + over.t_final);
    if (s.k[0] < 0 || s.k[1] < 0 || s.d[0] < 0 || s.d[1] < 0) throw new Error("stiffness and damping must be >= 0");
    return s;
  }
  function constants(s) {
    var c = {};
    for (var name in data.constants) c[name] = data.constants[name];
    c.k1 = s.k[0]; c.k2 = s.k[1]; c.r1 = s.q0[0]; c.r2 = s.q0[1]; c.d1 = s.d[0]; c.d2 = s.d[1];
    return c;
  }
  function run(s, samples, rtol) {
    var n = samples || Math.max(2, Math.round(s.t_final / STEP) + 1);
    return P.motion(constants(s), [s.q[0], s.q[1], s.v[0], s.v[1]], s.t_final, n, {rtol: rtol || RTOL, atol: ATOL});
  }

  // ---------------------------------------------------------------- URL fragment
  function encode(s) {
    return "k=" + s.k.join(",") + "&q0=" + s.q0.join(",") + "&d=" + s.d.join(",") + "&q=" + s.q.join(",") +
      "&v=" + s.v.join(",") + "&t=" + s.t_final;
  }
  function decode(hash) {
    var over = {};
    hash.replace(/^#/, "").split("&").forEach(function (part) {
      var kv = part.split("="), key = kv[0] === "t" ? "t_final" : kv[0];
      if (kv.length !== 2) return;
      var vals = kv[1].split(",").map(Number);
      if (key === "t_final") over.t_final = vals[0];
      else if (["k", "q0", "d", "q", "v"].indexOf(key) >= 0) over[key] = vals;
    });
    try { return merged(over); } catch (err) { console.log("ignoring the URL's settings: " + err.message); return null; }
  }

  // ---------------------------------------------------------------- controls
  var controls = document.getElementById("settings"), inputs = [];
  KEYS.forEach(function (spec, i) {
    var key = spec[0], j = spec[1], range = data.ranges[spec[4]];
    var row = document.createElement("div");
    row.className = "setting";
    var label = document.createElement("label");
    label.textContent = spec[2] + " [" + spec[3] + "]";
    label.htmlFor = "num-" + i;
    var slider = document.createElement("input");
    slider.type = "range"; slider.min = range[0]; slider.max = range[1]; slider.step = Math.pow(10, Math.floor(Math.log10((range[1] - range[0]) / 500)));  // a round step
    slider.id = "slider-" + i; slider.setAttribute("aria-label", spec[2]);
    var num = document.createElement("input");
    num.type = "number"; num.step = "any"; num.id = "num-" + i;
    if (key !== "q0" && key !== "q" && key !== "v") num.min = key === "t_final" ? range[0] : 0;
    row.appendChild(label); row.appendChild(slider); row.appendChild(num);
    controls.appendChild(row);
    function set(value) {
      var over = {};
      if (key === "t_final") over.t_final = value;
      else { over[key] = state[key].slice(); over[key][j] = value; }
      try { apply(merged(over)); } catch (err) { status("not applied: " + err.message); }
    }
    slider.addEventListener("input", function () { set(parseFloat(slider.value)); });
    num.addEventListener("change", function () { set(parseFloat(num.value)); });
    inputs.push({spec: spec, slider: slider, num: num});
  });
  function showSettings() {
    inputs.forEach(function (x) {
      var value = x.spec[0] === "t_final" ? state.t_final : state[x.spec[0]][x.spec[1]];
      if (document.activeElement !== x.slider) x.slider.value = value;
      if (document.activeElement !== x.num) x.num.value = +value.toPrecision(12);
    });
  }
  document.getElementById("reset-button").addEventListener("click", function () { apply(copy(data.start)); });

  // ---------------------------------------------------------------- the arm in the scene
  function rotation(axis, angle) {  // 3x3 rotation about a unit axis (Rodrigues)
    var x = axis[0], y = axis[1], z = axis[2], c = Math.cos(angle), s = Math.sin(angle), t = 1 - c;
    return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y], [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
      [t * x * z - s * y, t * y * z + s * x, t * z * z + c]];
  }
  var joints = data.joints.map(function (jn) { return {spec: jn, node: node(jn.path)}; });
  var coils = Object.keys(data.coils).map(function (i) {
    return {index: +i, node: node(data.coils[i].replace(/\/<object>$/, "")), mesh: node(data.coils[i])};
  });
  function mix(a, b, f) { return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])]; }
  function pose(q, scale) {  // liMi = placement . R(axis, q) of each joint; coils coloured by -k (q - r)
    joints.forEach(function (j) {
      var p = j.spec.placement, r = rotation(j.spec.axis, q[j.spec.index]), m = new Array(16);
      for (var row = 0; row < 3; row++) {
        for (var col = 0; col < 3; col++) {
          m[col * 4 + row] = p[row][0] * r[0][col] + p[row][1] * r[1][col] + p[row][2] * r[2][col];
        }
        m[12 + row] = p[row][3];
      }
      m[3] = 0; m[7] = 0; m[11] = 0; m[15] = 1;
      j.node.set_transform(m);
    });
    coils.forEach(function (cl) {
      var k = state.k[cl.index], tau = -k * (q[cl.index] - state.q0[cl.index]);
      var f = scale > 0 ? Math.max(-1, Math.min(1, tau / scale)) : 0;
      var rgb = mix(data.colours.neutral, f >= 0 ? data.colours.positive : data.colours.negative, Math.abs(f));
      cl.node.object.visible = k > 0;
      if (cl.mesh.object && cl.mesh.object.material) cl.mesh.object.material.color.setRGB(rgb[0], rgb[1], rgb[2]);
    });
    viewer.set_dirty();
  }

  // ---------------------------------------------------------------- plots and statics
  var PALETTE = data.palette, current = null, figures = {};
  function figure(id) {
    if (!figures[id]) {
      var box = document.createElement("figure");
      box.className = "plot";
      document.getElementById("plots").appendChild(box);
      figures[id] = box;
    }
    return figures[id];
  }
  function decimated(a, stride) {
    var out = [];
    for (var i = 0; i < a.length; i += stride) out.push(a[i]);
    if ((a.length - 1) % stride !== 0) out.push(a[a.length - 1]);
    return out;
  }
  var cursors = [];
  function drawPlots(mo, en, eqs) {
    var stride = Math.max(1, Math.ceil(mo.t.length / data.max_plot_points)), t = decimated(mo.t, stride);
    var names = data.joint_names, stable = eqs.filter(function (e) { return e.kind === "stable"; });
    function series(cols, labels) {
      return cols.map(function (col, i) { return {label: labels[i], colour: PALETTE[i], values: decimated(col, stride)}; });
    }
    var marks = stable.length ? [{value: stable[0].q[0], colour: PALETTE[0]}, {value: stable[0].q[1], colour: PALETTE[1]}] : [];
    var plots = [
      ["angles", {title: "Joint angles q (dashed: the lowest stable equilibrium)", unit: "rad",
        series: series([mo.q1, mo.q2], names), marks: marks}],
      ["velocities", {title: "Joint velocities q'", unit: "rad/s", series: series([mo.v1, mo.v2], names)}],
      ["energies", {title: "Energies", unit: "J", series: series([en.kinetic, en.gravity, en.spring, en.total],
        ["T kinetic", "V gravity", "U spring", "E total"])}],
      ["ledger", {title: "Ledger drift E + dissipated - E(0)", unit: "J", series: series([en.drift], ["drift"])}]];
    cursors = plots.map(function (p) { return Plots.draw(figure(p[0]), t, p[1], function (x) { seek(x); }); });
  }
  function drawMap(mo, eqs) {  // the (q1, q2) plane over [-pi, pi]^2: the motion's path and the equilibria
    var box = figure("map"), el = Plots.el, W = 460, H = 300, L = 52, R = 8, T = 22, B = 26, lo = -Math.PI, hi = Math.PI;
    while (box.firstChild) box.removeChild(box.firstChild);
    var side = Math.min(W - L - R, H - T - B);
    var x = function (v) { return L + side * (v - lo) / (hi - lo); }, y = function (v) { return T + side * (hi - v) / (hi - lo); };
    var svg = el("svg", {viewBox: "0 0 " + W + " " + H, role: "img", "aria-label": "equilibria"}, box);
    el("text", {x: L, y: 14, "class": "title"}, svg).textContent =
      "Equilibria (filled stable, open unstable, grey degenerate), path [rad]";
    var clip = el("clipPath", {id: "map-clip"}, el("defs", {}, svg));
    el("rect", {x: L, y: T, width: side, height: side}, clip);
    Plots.niceTicks(lo, hi, 6).forEach(function (v) {
      el("line", {x1: x(v), x2: x(v), y1: T, y2: T + side, "class": "grid"}, svg);
      el("line", {x1: L, x2: L + side, y1: y(v), y2: y(v), "class": "grid"}, svg);
      el("text", {x: x(v), y: T + side + 14, "class": "tick", "text-anchor": "middle"}, svg).textContent = +v.toPrecision(3);
      el("text", {x: L - 4, y: y(v) + 4, "class": "tick", "text-anchor": "end"}, svg).textContent = +v.toPrecision(3);
    });
    var pts = [], stride = Math.max(1, Math.ceil(mo.t.length / data.max_plot_points));
    for (var i = 0; i < mo.t.length; i += stride) pts.push(x(mo.q1[i]).toFixed(1) + "," + y(mo.q2[i]).toFixed(1));
    el("polyline", {points: pts.join(" "), fill: "none", stroke: "#2e8b57", "stroke-width": 1, "clip-path": "url(#map-clip)"}, svg);
    eqs.forEach(function (e) {
      var colour = e.kind === "stable" ? "#2ca02c" : (e.kind === "unstable" ? "#d62728" : "#7f7f7f");
      el("circle", {cx: x(e.q[0]), cy: y(e.q[1]), r: 5, fill: e.kind === "stable" ? colour : "#fff", stroke: colour,
        "stroke-width": 2, "class": "equilibrium " + e.kind}, svg);
    });
    el("rect", {x: L, y: T, width: side, height: side, "class": "frame"}, svg);
    var legend = el("text", {x: L + side + 10, y: T + 12, "class": "tick"}, svg);
    legend.textContent = "q1 across, q2 up";  // the plot is square: the legend sits right of it
  }
  function fmt(v, n) { return (+v).toPrecision(n || 4); }
  function describeStatics(eqs) {
    var list = document.getElementById("equilibria");
    while (list.firstChild) list.removeChild(list.firstChild);
    eqs.forEach(function (e) {
      var li = document.createElement("li"), text = e.kind + " at q = (" + fmt(e.q[0]) + ", " + fmt(e.q[1]) +
        ") rad, potential " + fmt(e.potential_energy) + " J";
      if (e.modes) text += "; natural frequencies " + e.modes.frequency_hz.map(function (f) { return fmt(f); }).join(", ") + " Hz";
      li.textContent = text;
      li.className = e.kind;
      list.appendChild(li);
    });
    if (!eqs.length) list.appendChild(document.createElement("li")).textContent = "none in [-pi, pi]^2";
  }

  // ---------------------------------------------------------------- recompute on every change
  var time = 0, playing = true, lastFrame = null, timing = {};
  function status(text) { document.getElementById("status").textContent = text; }
  function recompute() {
    var start = performance.now();
    var mo = run(state), c = constants(state), en = P.energyColumns(c, mo);
    var simulated = performance.now();
    var eqs = P.equilibria(c);
    eqs.forEach(function (e) { if (e.kind === "stable") e.modes = P.modes(c, e.q); });
    var scale = 0;
    for (var i = 0; i < mo.t.length; i++) {
      scale = Math.max(scale, Math.abs(state.k[0] * (mo.q1[i] - state.q0[0])), Math.abs(state.k[1] * (mo.q2[i] - state.q0[1])));
    }
    current = {mo: mo, en: en, eqs: eqs, scale: scale};
    var statics = performance.now();
    drawPlots(mo, en, eqs);
    drawMap(mo, eqs);
    describeStatics(eqs);
    time = Math.min(time, state.t_final);
    slider.max = state.t_final; slider.step = Math.max(state.t_final / 2000, 1e-4);
    show(time);
    var end = performance.now();
    timing = {total_ms: end - start, motion_ms: simulated - start, statics_ms: statics - simulated,
      draw_ms: end - statics, steps: mo.steps, rejected: mo.rejected,
      nfev: mo.nfev, status: mo.status, samples: mo.t.length};
    var note = mo.status === "finished" ? "" : " STOPPED (" + mo.status + ") at t = " + fmt(mo.t[mo.t.length - 1]) + " s;";
    status("recomputed in " + timing.total_ms.toFixed(1) + " ms (motion and energies " + timing.motion_ms.toFixed(1) +
      " ms, " + mo.steps + " steps at rtol " + RTOL + ");" + note + " max ledger drift " +
      fmt(Math.max.apply(null, Array.prototype.map.call(en.drift, Math.abs)), 2) + " J");
    checkTolerance();
    return timing;
  }
  var pendingCheck = null;
  function checkTolerance() {  // the same motion at a 100x tighter tolerance: how much of it is the tolerance's
    var out = document.getElementById("tolerance");
    out.textContent = "tolerance check: running";
    if (pendingCheck) clearTimeout(pendingCheck);
    pendingCheck = setTimeout(function () {
      pendingCheck = null;
      var mo = current.mo, tight = run(state, mo.t.length, RTOL / 100), dev = 0;
      for (var i = 0; i < Math.min(mo.t.length, tight.t.length); i++) {
        dev = Math.max(dev, Math.abs(mo.q1[i] - tight.q1[i]), Math.abs(mo.q2[i] - tight.q2[i]));
      }
      out.textContent = "tolerance check: at rtol " + (RTOL / 100).toExponential(0) + " the angles differ by at most " + fmt(dev, 2) +
        " rad. " + (dev > data.chaos_threshold ?
        "This setting is sensitive (chaotic or close to it): the motion shown is still computed to the tolerance, " +
        "but its details after a while depend on that tolerance; its energies, equilibria and character do not." :
        "The motion shown does not depend on the tolerance at this scale.");
      out.classList.toggle("sensitive", dev > data.chaos_threshold);
    }, 30);
  }
  function apply(s) {
    state = s;
    showSettings();
    history.replaceState(null, "", "#" + encode(state));
    return recompute();
  }

  // ---------------------------------------------------------------- playback
  var button = document.getElementById("play-button"), slider = document.getElementById("time-slider");
  var readout = document.getElementById("time-readout");
  slider.addEventListener("input", function () { seek(parseFloat(slider.value)); });
  button.addEventListener("click", function () { playing = !playing; lastFrame = null; });
  function show(t) {
    var mo = current.mo, n = mo.t.length, f = Math.max(0, Math.min(n - 1, t / STEP)), i = Math.min(n - 2, Math.floor(f));
    if (n < 2) i = 0;
    var w = n < 2 ? 0 : f - i, j = Math.min(n - 1, i + 1);
    pose([mo.q1[i] + w * (mo.q1[j] - mo.q1[i]), mo.q2[i] + w * (mo.q2[j] - mo.q2[i])], current.scale);
    cursors.forEach(function (c) { c.cursor(t); });
    readout.textContent = "t = " + t.toFixed(2) + " s";
    if (document.activeElement !== slider) slider.value = t;
  }
  function seek(t) {
    playing = false;
    time = Math.max(0, Math.min(state.t_final, +t || 0));
    show(time);
    return time;
  }
  function frame(now) {
    if (playing && current) {
      if (lastFrame !== null) time += (now - lastFrame) / 1000;
      if (time > state.t_final) time = 0;  // loop
      lastFrame = now;
      show(time);
    }
    button.textContent = playing ? "pause" : "play";
    requestAnimationFrame(frame);
  }

  // ---------------------------------------------------------------- the page's API
  window.twolinkExplorer = {
    // {t, q, v} (q, v: one [q1, q2] per sample) at the settings given, the others the current ones.
    simulate: function (settings) {
      var s = merged(settings), n = settings && settings.samples;
      if (n !== undefined && !(Number.isInteger(n) && n >= 2 && n <= data.max_samples))
        throw new Error("samples must be an integer in [2, " + data.max_samples + "], got " + n);
      var mo = run(s, n), q = [], v = [];
      for (var i = 0; i < mo.t.length; i++) { q.push([mo.q1[i], mo.q2[i]]); v.push([mo.v1[i], mo.v2[i]]); }
      return {t: Array.from(mo.t), q: q, v: v, status: mo.status, steps: mo.steps, nfev: mo.nfev};
    },
    state: function () { return copy(state); },
    set: function (settings) { return apply(merged(settings)); },  // as if moved by hand; returns the timing
    reset: function () { return apply(copy(data.start)); },
    recompute: recompute,
    timing: function () { return timing; },
    equilibria: function () { return current.eqs; },
    energies: function () {
      var en = current.en;
      return {kinetic: Array.from(en.kinetic), gravity: Array.from(en.gravity), spring: Array.from(en.spring),
        total: Array.from(en.total), drift: Array.from(en.drift)};
    },
    seek: seek,
    viewer: viewer,  // meshcat's
    play: function () { playing = true; lastFrame = null; },
    pause: function () { playing = false; },
    drawn: function () { return new Promise(function (ok) { requestAnimationFrame(function () { requestAnimationFrame(function () { ok(time); }); }); }); }
  };
  window.addEventListener("hashchange", function () {  // a shared link pasted into this tab
    var s = location.hash.length > 1 && location.hash !== "#" + encode(state) ? decode(location.hash) : null;
    if (s) apply(s);
  });
  var fromUrl = location.hash.length > 1 ? decode(location.hash) : null;
  apply(fromUrl || copy(state));
  requestAnimationFrame(frame);
  document.body.setAttribute("data-ready", "1");
})();
