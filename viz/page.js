// twolink-pin: the offline page of one recorded motion.  The meshcat viewer (inlined
// before this script) draws the arm and replays its animation; this script loads the
// scene from the embedded data, draws the plots as SVG (plots.js, inlined before it), keeps a cursor on them at the
// animation's time, reveals the tip trail up to that time, and seeks on request
// (URL fragment "#t=SECONDS", the slider, a click on a plot, or window.twolink.seek(t));
// the button or the space bar plays and pauses.
// It makes no network request.
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("twolink-data").textContent);
  // meshcat puts its controls at the top right of its element's parent: the viewer
  // draws in #scene-view so that they sit in the scene pane's corner, not over the title.
  var viewer = TwolinkScene.open(document.getElementById("scene-view"), data.commands);  // scene.js
  var animator = viewer.animator;
  var t0 = data.t0, duration = data.duration;

  function now() {  // animation time [s] from the start of the motion
    var a = animator.actions;
    return a.length ? a[0].time : 0;
  }

  // ---------------------------------------------------------------- plots (SVG, plots.js)
  var plotT = data.plot_t, cursors = [];
  data.plots.forEach(function (plot) {
    var box = document.createElement("figure");
    box.className = "plot";
    document.getElementById("plots").appendChild(box);
    cursors.push(TwolinkPlots.draw(box, plotT, plot, function (t) { seek(t - t0); }));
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
      cursors.forEach(function (c) { c.cursor(t0 + t); });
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
