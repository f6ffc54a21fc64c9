// twolink-pin: line plots against time as SVG, shared by the offline pages.
// TwolinkPlots.draw(figure, t, plot, onSeek) fills the <figure> with the plot
// {title, unit, series: [{label, colour, values}], marks: [{value, colour}] (optional,
// dashed horizontal lines)} over the times t, and returns {cursor(time)} that moves the
// red cursor; a click on the plot calls onSeek(time) with the time clicked.
(function (root) {
  "use strict";
  var NS = "http://www.w3.org/2000/svg", W = 460, H = 170, L = 52, R = 8, T = 22, B = 26;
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
  function draw(box, t, plot, onSeek) {
    while (box.firstChild) box.removeChild(box.firstChild);
    var first = t[0], last = t[t.length - 1];
    var tx = function (x) { return L + (W - L - R) * (x - first) / ((last - first) || 1); };
    var svg = el("svg", {viewBox: "0 0 " + W + " " + H, role: "img", "aria-label": plot.title}, box);
    var lo = Infinity, hi = -Infinity;
    plot.series.forEach(function (s) {
      for (var i = 0; i < s.values.length; i++) { var v = s.values[i]; if (v < lo) lo = v; if (v > hi) hi = v; }
    });
    (plot.marks || []).forEach(function (m) { if (m.value < lo) lo = m.value; if (m.value > hi) hi = m.value; });
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    var pad = 0.05 * (hi - lo); lo -= pad; hi += pad;
    var ty = function (v) { return T + (H - T - B) * (hi - v) / (hi - lo); };
    niceTicks(lo, hi, 5).forEach(function (v) {
      el("line", {x1: L, x2: W - R, y1: ty(v), y2: ty(v), "class": "grid"}, svg);
      el("text", {x: L - 4, y: ty(v) + 4, "class": "tick", "text-anchor": "end"}, svg).textContent = +v.toPrecision(3);
    });
    niceTicks(first, last, 6).forEach(function (x) {
      el("text", {x: tx(x), y: H - 8, "class": "tick", "text-anchor": "middle"}, svg).textContent = +x.toPrecision(3);
    });
    el("text", {x: L - 12, y: H - 8, "class": "tick", "text-anchor": "end"}, svg).textContent = "t [s]";
    el("text", {x: L, y: 14, "class": "title"}, svg).textContent = plot.title + " [" + plot.unit + "]";
    (plot.marks || []).forEach(function (m) {
      el("line", {x1: L, x2: W - R, y1: ty(m.value), y2: ty(m.value), stroke: m.colour, "stroke-dasharray": "4 3",
        "stroke-width": 1}, svg);
    });
    var caption = document.createElement("figcaption");
    plot.series.forEach(function (s) {
      var label = document.createElement("span");
      label.style.color = s.colour;
      label.textContent = s.label;
      caption.appendChild(label);
      var pts = [];
      for (var i = 0; i < s.values.length; i++) pts.push(Math.round(10 * tx(t[i])) / 10 + "," + Math.round(10 * ty(s.values[i])) / 10);
      el("polyline", {points: pts.join(" "), fill: "none", stroke: s.colour, "stroke-width": 1.3}, svg);
    });
    box.appendChild(caption);
    el("rect", {x: L, y: T, width: W - L - R, height: H - T - B, "class": "frame"}, svg);
    var cursor = el("line", {x1: L, x2: L, y1: T, y2: H - B, "class": "cursor"}, svg);
    if (onSeek) {
      svg.addEventListener("click", function (evt) {
        var r = svg.getBoundingClientRect(), x = (evt.clientX - r.left) * W / r.width;
        onSeek(first + (x - L) / (W - L - R) * (last - first));
      });
    }
    return {cursor: function (time) { var x = tx(time); cursor.setAttribute("x1", x); cursor.setAttribute("x2", x); }};
  }
  root.TwolinkPlots = {draw: draw, el: el, niceTicks: niceTicks};
})(window);
