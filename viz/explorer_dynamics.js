// twolink-pin spring explorer: the planar two-link arm's equations in the page.
//
// The general planar two-link form of the library (twolink_pin.model.planar), with the
// constants (m11_0, a, b, delta, s, g1, phi1, g2, phi2, V0, k1, k2, r1, r2, d1, d2) that
// the page is given.  theta = (q1, s q2); springs and dampers act on q:
//   M_theta(theta2) theta'' + C + G = S (-k (q - r) - d q'),   q'' = S theta''
// with the kernel's order of operations.  Then an adaptive Dormand-Prince 5(4)
// integrator with its dense output, the energies and the ledger, the static equilibria
// of the springs (grid of Newton starts, as twolink_pin.analysis.equilibria) and the
// natural frequencies about a stable one (H phi = w^2 M phi).  No DOM, no network.
(function (root) {
  "use strict";

  // -------------------------------------------------------------- the equations
  // out = d/dt [q1, q2, v1, v2, W_d] (W_d: energy dissipated by the dampers [J]).
  function derivative(c, x, out) {
    var q1 = x[0], q2 = x[1], v1 = x[2], v2 = x[3], s = c.s;
    var t2 = s * q2, w2 = s * v2;
    var cc = Math.cos(t2 + c.delta), h = c.a * Math.sin(t2 + c.delta);
    var m11 = c.m11_0 + 2.0 * c.a * cc, m12 = c.b + c.a * cc;
    var g12 = c.g2 * Math.cos(q1 + t2 + c.phi2);
    var rhs1 = h * (2.0 * v1 * w2 + w2 * w2) - c.g1 * Math.cos(q1 + c.phi1) - g12 - c.k1 * (q1 - c.r1) - c.d1 * v1;
    var rhs2 = -h * v1 * v1 - g12 - s * c.k2 * (q2 - c.r2) - s * c.d2 * v2;
    var det = m11 * c.b - m12 * m12;
    out[0] = v1;
    out[1] = v2;
    out[2] = (c.b * rhs1 - m12 * rhs2) / det;
    out[3] = s * ((m11 * rhs2 - m12 * rhs1) / det);
    out[4] = c.d1 * v1 * v1 + c.d2 * v2 * v2;
  }

  // Kinetic, gravity, spring and total energy [J] at (q, v).
  function energies(c, q1, q2, v1, v2) {
    var t2 = c.s * q2, w2 = c.s * v2, cc = Math.cos(t2 + c.delta);
    var m11 = c.m11_0 + 2.0 * c.a * cc, m12 = c.b + c.a * cc;
    var kinetic = 0.5 * (m11 * v1 * v1 + 2.0 * m12 * v1 * w2 + c.b * w2 * w2);
    var gravity = c.V0 + c.g1 * Math.sin(q1 + c.phi1) + c.g2 * Math.sin(q1 + t2 + c.phi2);
    var e1 = q1 - c.r1, e2 = q2 - c.r2, spring = 0.5 * (c.k1 * e1 * e1 + c.k2 * e2 * e2);
    return {kinetic: kinetic, gravity: gravity, spring: spring, total: kinetic + gravity + spring};
  }

  // -------------------------------------------------------------- Dormand-Prince 5(4)
  var C = [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1];
  var A = [[], [1 / 5], [3 / 40, 9 / 40], [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]];
  var B = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84];
  var E = [-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40];  // b - b_hat
  // Dense output: y(t + th h) = y + h sum_i k_i (P_i1 th + P_i2 th^2 + P_i3 th^3 + P_i4 th^4).
  var P = [[1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]];
  var N = 5, NE = 4;  // state size; the error norm is over [q, v] only (the ledger rides along)

  // Integrate from x0 = [q1, q2, v1, v2] over [0, tFinal] and return the state at the
  // increasing sample times ``times`` (dense output), with the ledger.
  // opts: rtol, atol (defaults 1e-9, 1e-12), maxSteps (default 200000).
  function integrate(c, x0, tFinal, times, opts) {
    opts = opts || {};
    var rtol = opts.rtol || 1e-9, atol = opts.atol || 1e-12, maxSteps = opts.maxSteps || 200000;
    var y = new Float64Array(N), yn = new Float64Array(N), tmp = new Float64Array(N);
    var k = [];
    for (var i = 0; i < 7; i++) k.push(new Float64Array(N));
    y.set([x0[0], x0[1], x0[2], x0[3], 0.0]);
    var nt = times.length, out = new Float64Array(nt * N), next = 0;
    var t = 0.0, nfev = 1, steps = 0, rejected = 0, status = "finished";
    derivative(c, y, k[0]);
    // Initial step (Hairer, Norsett and Wanner's heuristic, order 5).
    var d0 = 0, d1 = 0, d2 = 0, j, sc;
    for (j = 0; j < NE; j++) {
      sc = atol + rtol * Math.abs(y[j]);
      d0 += (y[j] / sc) * (y[j] / sc);
      d1 += (k[0][j] / sc) * (k[0][j] / sc);
    }
    d0 = Math.sqrt(d0 / NE); d1 = Math.sqrt(d1 / NE);
    var h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = Math.min(h0, tFinal);
    for (j = 0; j < N; j++) tmp[j] = y[j] + h0 * k[0][j];
    derivative(c, tmp, k[1]); nfev++;
    for (j = 0; j < NE; j++) {
      sc = atol + rtol * Math.abs(y[j]);
      d2 += ((k[1][j] - k[0][j]) / sc) * ((k[1][j] - k[0][j]) / sc);
    }
    d2 = Math.sqrt(d2 / NE) / h0;
    var h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? Math.max(1e-6, h0 * 1e-3) : Math.pow(0.01 / Math.max(d1, d2), 1 / 5);
    var h = Math.min(100 * h0, h1, tFinal);
    while (next < nt && times[next] <= 0.0) { out.set(y, next * N); next++; }
    while (t < tFinal && next < nt) {
      if (steps >= maxSteps) { status = "step limit"; break; }
      var last = t + h >= tFinal;
      if (last) h = tFinal - t;
      for (var s = 1; s < 6; s++) {
        for (j = 0; j < N; j++) {
          var acc = 0.0;
          for (var m = 0; m < s; m++) acc += A[s][m] * k[m][j];
          tmp[j] = y[j] + h * acc;
        }
        derivative(c, tmp, k[s]);
      }
      for (j = 0; j < N; j++) {
        yn[j] = y[j] + h * (B[0] * k[0][j] + B[2] * k[2][j] + B[3] * k[3][j] + B[4] * k[4][j] + B[5] * k[5][j]);
      }
      derivative(c, yn, k[6]);
      nfev += 6;
      var err = 0.0;
      for (j = 0; j < NE; j++) {
        var e = h * (E[0] * k[0][j] + E[2] * k[2][j] + E[3] * k[3][j] + E[4] * k[4][j] + E[5] * k[5][j] + E[6] * k[6][j]);
        sc = atol + rtol * Math.max(Math.abs(y[j]), Math.abs(yn[j]));
        err += (e / sc) * (e / sc);
      }
      err = Math.sqrt(err / NE);
      if (!isFinite(err)) { status = "non-finite"; break; }
      if (err <= 1.0) {
        var tn = last ? tFinal : t + h;
        while (next < nt && times[next] <= tn) {  // dense output inside [t, tn]
          var th = (times[next] - t) / h, p, th2 = th * th;
          for (j = 0; j < N; j++) {
            var sum = 0.0;
            for (i = 0; i < 7; i++) {
              p = P[i];
              if (p[0] === 0 && p[1] === 0) continue;
              sum += k[i][j] * (p[0] * th + p[1] * th2 + p[2] * th2 * th + p[3] * th2 * th2);
            }
            out[next * N + j] = y[j] + h * sum;
          }
          next++;
        }
        t = tn; steps++;
        y.set(yn);
        var swap = k[0]; k[0] = k[6]; k[6] = swap;  // first same as last
        h *= Math.min(10.0, 0.9 * Math.pow(Math.max(err, 1e-10), -0.2));
      } else {
        rejected++;
        h *= Math.max(0.2, 0.9 * Math.pow(err, -0.2));
        if (h < 1e-14 * Math.max(1.0, t)) { status = "step too small"; break; }
      }
    }
    return {x: out, count: next, steps: steps, rejected: rejected, nfev: nfev, status: status};
  }

  // The motion sampled at n evenly spaced times over [0, tFinal]: {t, q1, q2, v1, v2, dissipated, ...}.
  function motion(c, x0, tFinal, n, opts) {
    var times = new Float64Array(n);
    for (var i = 0; i < n; i++) times[i] = n > 1 ? tFinal * i / (n - 1) : 0.0;
    if (n > 1) times[n - 1] = tFinal;
    var run = integrate(c, x0, tFinal, times, opts), m = run.count, cols = {};
    ["q1", "q2", "v1", "v2", "dissipated"].forEach(function (name, j) {
      var a = new Float64Array(m);
      for (var r = 0; r < m; r++) a[r] = run.x[r * N + j];
      cols[name] = a;
    });
    cols.t = times.subarray(0, m);
    cols.steps = run.steps; cols.rejected = run.rejected; cols.nfev = run.nfev; cols.status = run.status;
    return cols;
  }

  // Energies along a motion and the ledger's drift E(t) + W_d(t) - E(0) (no input torque here).
  function energyColumns(c, mo) {
    var n = mo.t.length, out = {kinetic: new Float64Array(n), gravity: new Float64Array(n),
      spring: new Float64Array(n), total: new Float64Array(n), drift: new Float64Array(n)};
    for (var i = 0; i < n; i++) {
      var e = energies(c, mo.q1[i], mo.q2[i], mo.v1[i], mo.v2[i]);
      out.kinetic[i] = e.kinetic; out.gravity[i] = e.gravity; out.spring[i] = e.spring; out.total[i] = e.total;
      out.drift[i] = e.total + mo.dissipated[i] - out.total[0];
    }
    return out;
  }

  // -------------------------------------------------------------- statics
  // Gradient r = dU/dq and Hessian H of U = V(theta) + spring energy, in q.
  function residual(c, q1, q2) {
    var psi = q1 + c.s * q2 + c.phi2, g12 = c.g2 * Math.cos(psi);
    return [c.g1 * Math.cos(q1 + c.phi1) + g12 + c.k1 * (q1 - c.r1), c.s * g12 + c.k2 * (q2 - c.r2)];
  }
  function hessian(c, q1, q2) {
    var h2 = c.g2 * Math.sin(q1 + c.s * q2 + c.phi2);
    return [[-c.g1 * Math.sin(q1 + c.phi1) - h2 + c.k1, -c.s * h2], [-c.s * h2, -h2 + c.k2]];
  }
  function potential(c, q1, q2) { return energies(c, q1, q2, 0, 0).gravity + energies(c, q1, q2, 0, 0).spring; }
  function massMatrix(c, q2) {  // in q: S M_theta S
    var cc = Math.cos(c.s * q2 + c.delta), m12 = c.b + c.a * cc;
    return [[c.m11_0 + 2.0 * c.a * cc, c.s * m12], [c.s * m12, c.b]];
  }
  function solve2(m, r) {
    var det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    return [(m[1][1] * r[0] - m[0][1] * r[1]) / det, (m[0][0] * r[1] - m[1][0] * r[0]) / det];
  }
  function symEig(h) {  // eigenvalues of a symmetric 2x2, ascending
    var mean = 0.5 * (h[0][0] + h[1][1]), dif = 0.5 * (h[0][0] - h[1][1]);
    var rad = Math.sqrt(dif * dif + h[0][1] * h[0][1]);
    return [mean - rad, mean + rad];
  }
  function rmax(r) { return Math.max(Math.abs(r[0]), Math.abs(r[1])); }

  // Classification as twolink_pin.analysis.equilibria.classify.
  function classify(c, q) {
    var h = hessian(c, q[0], q[1]), eig = symEig(h);
    var zero = 1e-9 * Math.max(1.0, Math.abs(eig[0]), Math.abs(eig[1]));
    var index = (eig[0] < -zero ? 1 : 0) + (eig[1] < -zero ? 1 : 0);
    var kind = index > 0 ? "unstable" : (Math.abs(eig[0]) <= zero || Math.abs(eig[1]) <= zero ? "degenerate" : "stable");
    return {q: q, kind: kind, index: index, eigenvalues: eig, hessian: h,
      residual: rmax(residual(c, q[0], q[1])), potential_energy: potential(c, q[0], q[1])};
  }

  // Every equilibrium in the box [lo, hi]^2 (default [-pi, pi]^2): damped Newton from a
  // grid of starts at most ``spacing`` apart (default pi/6), steps capped at 0.5 rad,
  // polished, residual <= tol [N m], merged within 1e-6 rad; sorted by potential energy.
  function equilibria(c, opts) {
    opts = opts || {};
    var lo = opts.lo === undefined ? -Math.PI : opts.lo, hi = opts.hi === undefined ? Math.PI : opts.hi;
    var spacing = opts.spacing || Math.PI / 6, tol = opts.tol || 1e-10;
    var n = Math.max(2, Math.ceil((hi - lo) / spacing) + 1), found = [], width = hi - lo;
    for (var i = 0; i < n; i++) {
      for (var j = 0; j < n; j++) {
        var q = [lo + (hi - lo) * i / (n - 1), lo + (hi - lo) * j / (n - 1)];
        var r = residual(c, q[0], q[1]), cost = rmax(r);
        for (var it = 0; it < 80 && cost > 0; it++) {
          var step = solve2(hessian(c, q[0], q[1]), r);
          var norm = Math.max(Math.abs(step[0]), Math.abs(step[1]));
          if (!isFinite(norm)) break;
          var f = Math.min(1.0, 0.5 / Math.max(norm, 1e-300)), moved = false;
          for (var tries = 0; tries < 30; tries++, f *= 0.5) {  // backtrack until |r| falls
            var trial = [q[0] - f * step[0], q[1] - f * step[1]], rt = residual(c, trial[0], trial[1]);
            if (rmax(rt) < cost) { q = trial; r = rt; cost = rmax(rt); moved = true; break; }
          }
          if (!moved || norm * f <= 1e-15 * Math.max(1.0, Math.abs(q[0]), Math.abs(q[1]))) break;
          if (q[0] < lo - width || q[0] > hi + width || q[1] < lo - width || q[1] > hi + width) break;
        }
        var slack = 1e-9 * Math.max(1.0, Math.abs(lo), Math.abs(hi));
        if (!(cost <= tol) || q[0] < lo - slack || q[0] > hi + slack || q[1] < lo - slack || q[1] > hi + slack) continue;
        if (found.some(function (p) { return Math.max(Math.abs(p[0] - q[0]), Math.abs(p[1] - q[1])) <= 1e-6; })) continue;
        found.push(q);
      }
    }
    return found.map(function (q) { return classify(c, q); })
      .sort(function (x, y) { return x.potential_energy - y.potential_energy || x.q[0] - y.q[0] || x.q[1] - y.q[1]; });
  }

  // Undamped natural frequencies [Hz] about the rest pose q: H phi = w^2 M phi.
  // Returns {omega_squared: [w1^2, w2^2] ascending [1/s^2], frequency_hz: [f1, f2] (0 where w^2 <= 0)}.
  function modes(c, q) {
    var h = hessian(c, q[0], q[1]), m = massMatrix(c, q[1]);
    var a = m[0][0] * m[1][1] - m[0][1] * m[0][1];
    var b = -(h[0][0] * m[1][1] + h[1][1] * m[0][0] - 2.0 * h[0][1] * m[0][1]);
    var d = h[0][0] * h[1][1] - h[0][1] * h[0][1];
    var disc = Math.sqrt(Math.max(0.0, b * b - 4.0 * a * d));
    var big = (-b + (b <= 0 ? disc : -disc)) / (2.0 * a);  // the root of larger magnitude, without cancellation
    var small = big !== 0 ? d / (a * big) : 0.0;
    var w2 = [Math.min(big, small), Math.max(big, small)];
    return {omega_squared: w2, frequency_hz: w2.map(function (w) { return w > 0 ? Math.sqrt(w) / (2 * Math.PI) : 0.0; })};
  }

  var api = {derivative: derivative, energies: energies, integrate: integrate, motion: motion,
    energyColumns: energyColumns, residual: residual, hessian: hessian, massMatrix: massMatrix,
    classify: classify, equilibria: equilibria, modes: modes};
  root.TwolinkPlanar = api;
  if (typeof module !== "undefined" && module.exports) module.exports = api;
})(typeof window !== "undefined" ? window : this);
