/* poise report renderer: builds every section of report.html from the embedded data.json
 * (schema in docs/report.md) with plotly.js. Sections whose data are absent say so instead of
 * failing; the sections of the measured-data pipeline (model order, sensor noise, r on the
 * records) are only shown when their data are there or the report is of `poise auto`. After the
 * plots are drawn, #poise-status records how many plots rendered and how many script errors
 * occurred (read by the browser test in tests/report/). */
(function () {
  "use strict";

  var COLORS = { meas: "#222222", rb: "#8c6bb1", P1: "#e07b00", P2: "#1a9a7a", d: "#222222",
                 conventional: "#8c6bb1", P1_dob: "#b35806", P2_dob: "#0b5d4a",
                 P1_ff: "#f4a442", P2_ff: "#66c2a5" };
  var NAMES = { rb: "ẑ_RB (rigid body)", P1: "observer P1", P2: "observer P2",
                conventional: "conventional loop (on y)", P1_dob: "on ẑ of P1 + d̂ compensation",
                P2_dob: "on ẑ of P2 + d̂ compensation",
                P1_ff: "on ẑ of P1 + acceleration feedforward",
                P2_ff: "on ẑ of P2 + acceleration feedforward",
                P1_design: "on ẑ of P1, designed controllers", P2_design: "on ẑ of P2, designed controllers",
                P1_design_dob: "on ẑ of P1, designed + sized d̂ compensation",
                P2_design_dob: "on ẑ of P2, designed + sized d̂ compensation",
                P1_design_ff: "on ẑ of P1, designed + acceleration feedforward",
                P2_design_ff: "on ẑ of P2, designed + acceleration feedforward" };
  var PALETTE = ["#d62728", "#1f77b4", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"];
  // The estimators (or models) present in an object keyed by name: ẑ_RB first (when wanted),
  // then P1 and P2, then any others in their order; array-valued bookkeeping keys are skipped.
  var NOT_ESTIMATORS = ["freq_hz", "t", "d", "recommended_r"];
  function keysOf(obj, withRb) {
    if (!obj || typeof obj !== "object") return [];
    var ks = Object.keys(obj).filter(function (k) {
      return NOT_ESTIMATORS.indexOf(k) < 0 && (withRb || k !== "rb") && obj[k] !== null && typeof obj[k] === "object";
    });
    var first = ["rb", "P1", "P2"].filter(function (k) { return ks.indexOf(k) >= 0; });
    return first.concat(ks.filter(function (k) { return first.indexOf(k) < 0; }));
  }
  function colorOf(k) {
    if (COLORS[k]) return COLORS[k];
    var h = 0;
    for (var i = 0; i < k.length; i++) h = (h * 31 + k.charCodeAt(i)) >>> 0;
    return PALETTE[h % PALETTE.length];
  }
  function nameOf(k) { return NAMES[k] || ("observer " + k); }
  var FONT = { family: "DejaVu Sans, Liberation Sans, Helvetica, Arial, sans-serif", size: 12, color: "#1d2330" };
  var CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["lasso2d", "select2d"] };
  var plotPromises = [];
  var plotDivs = [];

  function err(msg) { window.poiseErrors.push(msg); }

  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    if (attrs) for (var k in attrs) {
      if (k === "text") e.textContent = attrs[k];
      else if (k === "html") e.innerHTML = attrs[k];
      else e.setAttribute(k, attrs[k]);
    }
    (children || []).forEach(function (c) { e.appendChild(typeof c === "string" ? document.createTextNode(c) : c); });
    return e;
  }

  function fmt(v) {
    if (v === null || v === undefined) return "–";
    if (typeof v !== "number") return String(v);
    if (!isFinite(v)) return String(v);
    if (v === 0) return "0";
    var a = Math.abs(v);
    if (Number.isInteger(v) && a < 1e7) return String(v);
    if (a >= 1e-2 && a < 1e5) return String(Number(v.toPrecision(4)));
    var e = v.toExponential(3).split("e"), sup = { "-": "⁻", "0": "⁰", "1": "¹", "2": "²", "3": "³", "4": "⁴", "5": "⁵", "6": "⁶", "7": "⁷", "8": "⁸", "9": "⁹" };
    return e[0] + "·10" + e[1].replace("+", "").split("").map(function (c) { return sup[c] || c; }).join("");
  }

  function isObj(x) { return x !== null && typeof x === "object" && !Array.isArray(x); }

  /* A section with a heading, an entry in the table of contents and a body. */
  function section(id, title) {
    var s = el("section", { id: id });
    s.appendChild(el("h2", { text: title }));
    document.getElementById("content").appendChild(s);
    var toc = document.getElementById("toc");
    toc.appendChild(el("a", { href: "#" + id, text: title }));
    toc.appendChild(document.createTextNode(" "));  // lets the contents wrap between entries
    return s;
  }
  function explain(parent, text) { parent.appendChild(el("p", { "class": "explain", html: text })); }
  function missing(parent, what) { parent.appendChild(el("p", { "class": "missing", text: what + " is not in this data file." })); }
  function facts(parent, items) {
    var d = el("div", { "class": "facts" });
    items.forEach(function (it) { d.appendChild(el("span", {}, [el("b", { text: it[0] + ": " }), String(it[1])])); });
    parent.appendChild(d);
  }

  function baseLayout(extra) {
    var l = { font: FONT, margin: { l: 72, r: 24, t: 30, b: 52 }, paper_bgcolor: "#fff", plot_bgcolor: "#fff",
              hovermode: "closest", legend: { orientation: "h", x: 0, y: 1.02, yanchor: "bottom", font: { size: 12 } } };
    for (var k in extra) l[k] = extra[k];
    return l;
  }
  function axis(title, type, extra) {
    var a = { title: { text: title }, type: type || "linear", showgrid: true, gridcolor: "#e6e9ef", zeroline: false,
              linecolor: "#9aa3b0", mirror: true, ticks: "outside", exponentformat: "power" };
    for (var k in extra) a[k] = extra[k];
    return a;
  }

  /* Adds a plot div to parent and draws it; every plot is counted for #poise-status. */
  function plot(parent, traces, layout, height) {
    var div = el("div", { "class": "plot" });
    div.style.height = (height || 380) + "px";
    parent.appendChild(div);
    plotDivs.push(div);
    try {
      plotPromises.push(Promise.resolve(Plotly.newPlot(div, traces, layout, CONFIG)).catch(function (e) { err("plot: " + e); }));
    } catch (e) { err("plot: " + e); }
    return div;
  }

  function cabs(re, im) { return re.map(function (r, i) { return Math.hypot(r, im[i]); }); }
  /* Phase in degrees, wrapped to (−270°, 90°] so that the −180° of a mass line stays in one piece. */
  function cphase(re, im) {
    return re.map(function (r, i) {
      var p = Math.atan2(im[i], r) * 180 / Math.PI;
      return p > 90 ? p - 360 : p;
    });
  }
  /* Breaks a wrapped phase line where it jumps by more than 180° so no vertical lines are drawn. */
  function gapWraps(x, y) {
    var xs = [], ys = [];
    for (var i = 0; i < y.length; i++) {
      if (i > 0 && Math.abs(y[i] - y[i - 1]) > 180) { xs.push(null); ys.push(null); }
      xs.push(x[i]); ys.push(y[i]);
    }
    return [xs, ys];
  }
  function band(x, lo, hi, color, name, group, yaxis, show) {
    var common = { x: x, mode: "lines", line: { width: 0, color: color }, hoverinfo: "skip", legendgroup: group, yaxis: yaxis || "y" };
    return [
      Object.assign({ y: lo, showlegend: false, name: name }, common),
      Object.assign({ y: hi, fill: "tonexty", fillcolor: hexA(color, 0.18), name: name, showlegend: show !== false }, common)
    ];
  }
  function hexA(hex, a) {
    var n = parseInt(hex.slice(1), 16);
    return "rgba(" + ((n >> 16) & 255) + "," + ((n >> 8) & 255) + "," + (n & 255) + "," + a + ")";
  }
  function pretty(name) {
    return String(name).replace(/_/g, " ").replace(/(\d+)hz/gi, "$1 Hz");
  }
  function table(parent, head, rows) {
    var t = el("table");
    var tr = el("tr");
    head.forEach(function (h, i) { tr.appendChild(el("th", { "class": i === 0 ? "k" : "", text: h })); });
    t.appendChild(tr);
    rows.forEach(function (r) {
      var row = el("tr");
      r.forEach(function (c, i) { row.appendChild(el("td", { "class": i === 0 ? "k" : "", text: c })); });
      t.appendChild(row);
    });
    parent.appendChild(t);
    return t;
  }

  /* ---------------------------------------------------------------- sections */

  function stageSection(D) {
    var s = section("stage", "The stage");
    var st = D.stage;
    if (!isObj(st)) return missing(s, "The stage description");
    explain(s, "The flexible plate whose point of interest (POI) is estimated: its modes, and where the actuators, " +
               "sensors, POI and the disturbance (hood) sit on the plate. Coordinates are plate coordinates with the origin at the centre.");
    var pl = st.plate || {};
    facts(s, [["sample rate", fmt(st.fs_hz) + " Hz"], ["mass", fmt(st.mass_kg) + " kg"],
              ["plate", fmt(pl.length_x_m) + " m × " + fmt(pl.length_y_m) + " m × " + fmt(pl.thickness_m) + " m"],
              ["rigid-body modes", st.rigid_modes], ["flexible modes", (st.modes_hz || []).length]]);
    var two = el("div", { "class": "two" });
    s.appendChild(two);
    var left = el("div"), right = el("div");
    two.appendChild(left); two.appendChild(right);
    left.appendChild(el("h3", { text: "Modes" }));
    var rows = [];
    for (var r = 0; r < (st.rigid_modes || 0); r++) rows.push(["rigid " + (r + 1), "0 (free)"]);
    (st.modes_hz || []).forEach(function (f, i) { rows.push(["flexible " + (i + 1), fmt(f)]); });
    table(left, ["mode", "frequency (Hz)"], rows);

    right.appendChild(el("h3", { text: "Plate sketch" }));
    var lx = pl.length_x_m || 1, ly = pl.length_y_m || 1;
    var traces = [{ x: [-lx / 2, lx / 2, lx / 2, -lx / 2, -lx / 2], y: [-ly / 2, -ly / 2, ly / 2, ly / 2, -ly / 2],
                    mode: "lines", fill: "toself", fillcolor: "#eef2f7", line: { color: "#5a6373", width: 2 },
                    name: "plate", hoverinfo: "skip", showlegend: false }];
    function pts(list, prefix, name, symbol, color, size) {
      if (!Array.isArray(list) || !list.length) return;
      if (!Array.isArray(list[0])) list = [list];
      traces.push({ x: list.map(function (p) { return p[0]; }), y: list.map(function (p) { return p[1]; }),
                    mode: "markers+text", name: name, text: list.map(function (_, i) { return prefix + (list.length > 1 || prefix.length < 2 ? (i + 1) : ""); }),
                    textposition: "top center", textfont: { size: 11, color: color },
                    marker: { symbol: symbol, size: size, color: color, line: { color: "#fff", width: 1 } },
                    hovertemplate: name + "<br>x = %{x} m<br>y = %{y} m<extra></extra>" });
    }
    pts(st.actuators, "u", "actuators", "triangle-up", "#1f5fa8", 14);
    pts(st.sensors, "y", "sensors", "circle", "#1a9a7a", 12);
    // With the hood at the POI the two markers sit on each other: one label, "POI + hood".
    var together = Array.isArray(st.poi) && Array.isArray(st.disturbance) && st.poi.length === 2 &&
                   Math.abs(st.poi[0] - st.disturbance[0]) < 1e-9 && Math.abs(st.poi[1] - st.disturbance[1]) < 1e-9;
    pts(st.disturbance, "d", "disturbance (hood)", "square", "#c0392b", together ? 22 : 13);
    if (together) traces[traces.length - 1].mode = "markers";
    pts(st.poi, together ? "POI + hood" : "POI", together ? "point of interest (at the hood)" : "point of interest", "star", "#e07b00", 18);
    plot(right, traces, baseLayout({
      xaxis: axis("x (m)", "linear", { range: [-lx * 0.6, lx * 0.6] }),
      yaxis: axis("y (m)", "linear", { range: [-ly * 0.6, ly * 0.6], scaleanchor: "x", scaleratio: 1 }),
      legend: { orientation: "h", x: 0, y: -0.18 }, margin: { l: 64, r: 10, t: 10, b: 90 } }), 460);
  }

  function excitationSection(D) {
    var s = section("excitation", "The excitation");
    var ex = D.excitation;
    if (!isObj(ex)) return missing(s, "The excitation");
    explain(s, "A periodic multisine excites the stage only at the listed frequency lines, so the FRF is estimated " +
               "on exactly those lines; a low crest factor (peak over RMS) puts more energy into the lines for the same actuator peak.");
    facts(s, [["crest factor", fmt(ex.crest_factor)], ["lines", (ex.freq_hz || []).length],
              ["period", fmt(ex.period) + " samples" + (ex.fs_hz ? " (" + fmt(ex.period / ex.fs_hz) + " s)" : "")],
              ["sample rate", fmt(ex.fs_hz) + " Hz"]]);
    if (Array.isArray(ex.freq_hz) && Array.isArray(ex.amplitude)) {
      var xs = [], ys = [];
      ex.freq_hz.forEach(function (f, i) { xs.push(f, f, null); ys.push(0, ex.amplitude[i], null); });
      plot(s, [{ x: xs, y: ys, mode: "lines", line: { color: "#1f5fa8", width: 1.5 }, name: "line amplitude", hoverinfo: "skip", showlegend: false },
               { x: ex.freq_hz, y: ex.amplitude, mode: "markers", marker: { color: "#1f5fa8", size: 5 }, name: "amplitude",
                 hovertemplate: "%{x} Hz<br>%{y}<extra></extra>", showlegend: false }],
           baseLayout({ xaxis: axis("frequency (Hz)", "log"), yaxis: axis("amplitude per line", "linear", { rangemode: "tozero" }),
                        margin: { l: 72, r: 24, t: 16, b: 52 } }), 300);
    }
    if (Array.isArray(ex.signal)) {
      var t = Array.isArray(ex.signal_t) ? ex.signal_t : ex.signal.map(function (_, i) { return i; });
      plot(s, [{ x: t, y: ex.signal, mode: "lines", line: { color: "#17324f", width: 1 }, name: "signal" }],
           baseLayout({ xaxis: axis(Array.isArray(ex.signal_t) ? "time (s)" : "sample", "linear"),
                        yaxis: axis("excitation (normalized)", "linear"), showlegend: false, margin: { l: 72, r: 24, t: 16, b: 52 } }), 260);
    }
  }

  function frfSection(D) {
    var s = section("frf", "Frequency response and model fits (Fig. 6)");
    var F = D.frf, M = D.models || {};
    if (!isObj(F)) return missing(s, "The FRF estimate");
    explain(s, "The measured frequency response of every actuator/disturbance input to every sensor/POI output, with its 95 % " +
               "uncertainty band (from " + fmt(F.periods) + " periods), and the P1 and P2 model fits overlaid. Choose the element below; " +
               "click a panel in the grid further down to select it.");
    var fr = [["lines", (F.freq_hz || []).length], ["inputs", (F.inputs || []).join(", ")], ["outputs", (F.outputs || []).join(", ")]];
    if (isObj(M.P1)) fr.push(["P1 states", M.P1.states]);
    if (isObj(M.P2)) fr.push(["P2 states", M.P2.states + (M.P2.resonance_hz ? " (resonance " + fmt(M.P2.resonance_hz) + " Hz, ζ = " + fmt(M.P2.damping) + ")" : "")]);
    facts(s, fr);
    var outs = F.outputs || [], ins = F.inputs || [];
    var ctl = el("div", { "class": "controls" }, ["FRF element (output ← input):"]);
    var sel = el("select", { id: "frf-element" });
    outs.forEach(function (o, i) { ins.forEach(function (u, j) { sel.appendChild(el("option", { value: i + "," + j, text: o + " ← " + u })); }); });
    ctl.appendChild(sel);
    s.appendChild(ctl);

    function bodeTraces(i, j) {
      var f = F.freq_hz, re = F.re[i][j], im = F.im[i][j];
      var mag = cabs(re, im), ph = cphase(re, im), b = F.bound ? F.bound[i][j] : null;
      var tr = [];
      if (b) {
        var lo = mag.map(function (m, k) { return Math.max(m - b[k], m * 1e-2); });
        var hi = mag.map(function (m, k) { return m + b[k]; });
        tr = tr.concat(band(f, lo, hi, "#5a6373", "95 % band", "band", "y"));
        var plo = ph.map(function (p, k) { return b[k] < mag[k] ? p - Math.asin(b[k] / mag[k]) * 180 / Math.PI : p - 180; });
        var phi = ph.map(function (p, k) { return b[k] < mag[k] ? p + Math.asin(b[k] / mag[k]) * 180 / Math.PI : p + 180; });
        tr = tr.concat(band(f, plo, phi, "#5a6373", "95 % band", "band", "y2", false));
      }
      tr.push({ x: f, y: mag, mode: "markers", marker: { size: 4, color: COLORS.meas }, name: "measured", legendgroup: "meas",
                hovertemplate: "%{x} Hz<br>%{y:.3e} m/N<extra>measured</extra>" });
      tr.push({ x: f, y: ph, yaxis: "y2", mode: "markers", marker: { size: 4, color: COLORS.meas }, name: "measured", legendgroup: "meas",
                showlegend: false, hovertemplate: "%{x} Hz<br>%{y:.1f}°<extra>measured</extra>" });
      keysOf(M, false).forEach(function (m) {
        if (!isObj(M[m]) || !M.freq_hz) return;
        var mm = cabs(M[m].re[i][j], M[m].im[i][j]), mp = gapWraps(M.freq_hz, cphase(M[m].re[i][j], M[m].im[i][j]));
        tr.push({ x: M.freq_hz, y: mm, mode: "lines", line: { color: colorOf(m), width: 2 }, name: m + " fit", legendgroup: m,
                  hovertemplate: "%{x:.4g} Hz<br>%{y:.3e} m/N<extra>" + m + "</extra>" });
        tr.push({ x: mp[0], y: mp[1], yaxis: "y2", mode: "lines", line: { color: colorOf(m), width: 2 }, name: m + " fit", legendgroup: m,
                  showlegend: false, hovertemplate: "%{x:.4g} Hz<br>%{y:.1f}°<extra>" + m + "</extra>" });
      });
      return tr;
    }
    function bodeLayout(i, j) {
      return baseLayout({
        annotations: [{ text: "<b>" + outs[i] + " ← " + ins[j] + "</b>", xref: "x domain", yref: "y domain", x: 0.99, y: 0.98,
                        xanchor: "right", yanchor: "top", showarrow: false, font: { size: 14 }, bgcolor: "rgba(255,255,255,0.8)" }],
        xaxis: axis("frequency (Hz)", "log", { anchor: "y2" }),
        yaxis: axis("magnitude (m/N)", "log", { domain: [0.40, 1] }),
        yaxis2: axis("phase (°)", "linear", { domain: [0, 0.32], anchor: "x", range: [-280, 100], tickvals: [-270, -180, -90, 0, 90] }),
        margin: { l: 76, r: 24, t: 40, b: 52 } });
    }
    var bode = plot(s, bodeTraces(0, 0), bodeLayout(0, 0), 560);
    function select(v) {
      var ij = v.split(",").map(Number);
      try { Plotly.react(bode, bodeTraces(ij[0], ij[1]), bodeLayout(ij[0], ij[1]), CONFIG); } catch (e) { err("bode: " + e); }
    }
    sel.addEventListener("change", function () { select(sel.value); });

    // The grid of magnitudes: one panel per element, measured points and the P2 (else P1) fit.
    s.appendChild(el("h3", { text: "All elements: magnitude (m/N) against frequency (Hz)" }));
    var fitKeys = keysOf(M, false), fit = fitKeys.length ? fitKeys[fitKeys.length - 1] : null;
    var gt = [], gl = baseLayout({ grid: { rows: outs.length, columns: ins.length, pattern: "independent", xgap: 0.06, ygap: 0.09 },
                                   showlegend: false, margin: { l: 56, r: 14, t: 30, b: 40 }, annotations: [] });
    outs.forEach(function (o, i) {
      ins.forEach(function (u, j) {
        var k = i * ins.length + j + 1, sx = k === 1 ? "" : String(k);
        gt.push({ x: F.freq_hz, y: cabs(F.re[i][j], F.im[i][j]), xaxis: "x" + sx, yaxis: "y" + sx, mode: "markers",
                  marker: { size: 2.5, color: COLORS.meas }, name: o + " ← " + u, customdata: F.freq_hz.map(function () { return i + "," + j; }),
                  hovertemplate: o + " ← " + u + "<br>%{x} Hz<br>%{y:.3e} m/N<extra></extra>" });
        if (fit) gt.push({ x: M.freq_hz, y: cabs(M[fit].re[i][j], M[fit].im[i][j]), xaxis: "x" + sx, yaxis: "y" + sx, mode: "lines",
                           line: { color: colorOf(fit), width: 1.5 }, hoverinfo: "skip" });
        gl["xaxis" + sx] = axis("", "log", { showticklabels: i === outs.length - 1, tickfont: { size: 9 }, dtick: 1 });
        gl["yaxis" + sx] = axis("", "log", { tickfont: { size: 9 }, dtick: 2 });
        gl.annotations.push({ text: o + " ← " + u, xref: "x" + sx + " domain", yref: "y" + sx + " domain", x: 0.98, y: 0.98,
                              xanchor: "right", yanchor: "top", showarrow: false, font: { size: 10, color: "#5a6373" } });
      });
    });
    var grid = plot(s, gt, gl, Math.max(300, 150 * outs.length));
    explain(s, "Black points: measured FRF; " + (fit ? "line: the " + fit + " fit." : "no model fits in this file."));
    if (grid.on) grid.on("plotly_click", function (ev) {
      var p = ev.points && ev.points[0];
      if (p && p.customdata) { sel.value = p.customdata; select(p.customdata); bode.scrollIntoView({ behavior: "smooth" }); }
    });
  }

  function errorSection(D) {
    var s = section("error", "Estimation error |d → e_ẑ| (Figs. 5 and 7)");
    var E = D.error_response, EM = D.error_response_measured;
    if (!isObj(E) && !isObj(EM)) return missing(s, "The error response");
    explain(s, "How much of a disturbance force d at the hood appears in the error e_ẑ = z − ẑ of the POI estimate, in metres " +
               "per newton: lower is better. ẑ_RB is the rigid-body estimate from the sensors; P1 and P2 are the observers built on the two model fits.");
    var keys = keysOf(Object.assign({}, E, EM), true);
    if (isObj(E)) {
      s.appendChild(el("h3", { text: "True loop" }));
      var tr = keys.filter(function (k) { return Array.isArray(E[k]); }).map(function (k) {
        return { x: E.freq_hz, y: E[k], mode: "lines", line: { color: colorOf(k), width: 2 }, name: nameOf(k),
                 hovertemplate: "%{x:.4g} Hz<br>%{y:.3e} m/N<extra>" + nameOf(k) + "</extra>" };
      });
      plot(s, tr, baseLayout({ xaxis: axis("frequency (Hz)", "log"), yaxis: axis("|d → e_ẑ| (m/N)", "log") }), 400);
    }
    var G = D.error_response_gain;
    if (isObj(G) && Array.isArray(G.freq_hz)) {
      var model = typeof G.model === "string" ? G.model : "P2";
      s.appendChild(el("h3", { text: "Low and high observer gain (Fig. 5)" }));
      explain(s, "Observer " + model + " at three values of r on the true loop: a high gain (r/1000) follows the disturbance " +
                 "over a wider band, so its error is lower at low frequencies but it passes more sensor noise; a low gain (1000 r) " +
                 "leaves more of the disturbance in ẑ. The chosen r lies between them; ẑ_RB is the reference.");
      var GT = [{ k: "rb", name: NAMES.rb, color: COLORS.rb, dash: "dashdot" },
                { k: "low", name: "low gain", color: "#9ecae1", dash: "solid" },
                { k: "chosen", name: "chosen", color: colorOf(model), dash: "solid" },
                { k: "high", name: "high gain", color: "#08306b", dash: "solid" }];
      var gt = [];
      GT.forEach(function (c) {
        var v = G[c.k];
        if (!isObj(v) || !Array.isArray(v.abs)) return;
        var label = c.name + (positive(v.r) ? ", r = " + fmt(v.r) : "");
        gt.push({ x: G.freq_hz, y: v.abs, mode: "lines", line: { color: c.color, width: 2, dash: c.dash }, name: label,
                  hovertemplate: "%{x:.4g} Hz<br>%{y:.3e} m/N<extra>" + label + "</extra>" });
      });
      plot(s, gt, baseLayout({ xaxis: axis("frequency (Hz)", "log"), yaxis: axis("|d → e_ẑ| (m/N)", "log"),
                               legend: { orientation: "h", x: 0, y: -0.2 }, margin: { l: 72, r: 16, t: 16, b: 96 } }), 420);
    }
    if (isObj(EM)) {
      s.appendChild(el("h3", { text: "From measurements, with 95 % bounds (Fig. 7)" }));
      explain(s, "The same quantity estimated from the closed-loop experiments on the excitation lines; the shaded bands are the 95 % bounds.");
      var tm = [];
      keys.forEach(function (k) {
        var m = EM[k];
        if (!isObj(m)) return;
        if (m.lower && m.upper) tm = tm.concat(band(EM.freq_hz, m.lower, m.upper, colorOf(k), nameOf(k) + " 95 %", k, "y", false));
        tm.push({ x: EM.freq_hz, y: m.abs, mode: "lines+markers", marker: { size: 4, color: colorOf(k) }, line: { color: colorOf(k), width: 1 },
                  name: nameOf(k), legendgroup: k, hovertemplate: "%{x} Hz<br>%{y:.3e} m/N<extra>" + nameOf(k) + "</extra>" });
      });
      plot(s, tm, baseLayout({ xaxis: axis("frequency (Hz)", "log"), yaxis: axis("|d → e_ẑ| (m/N)", "log") }), 400);
    }
  }

  function tradeoffSection(D) {
    var T = D.tradeoff;
    if (!isObj(T) && isObj(D.tradeoff_measured)) return;  // measured data: r is chosen on the records (next section)
    var s = section("tradeoff", "Choosing r: noise against disturbance");
    if (!isObj(T)) return missing(s, "The trade-off curve");
    explain(s, "The observer weight r trades the sensor-noise part of the POI error (grows as r falls) against the disturbance part " +
               "(grows as r rises), both computed on the simulator's true loop for comparison. The noise part is the RMS of e_ẑ caused by white " +
               "noise of the given σ on every sensor, integrated over 0 … fs/2; the disturbance part is the RMS of e_ẑ that a random-walk hood " +
               "force of intensity q (PSD q/ω²) causes through |d → e_ẑ|, integrated from 0.1 Hz to fs/2. The disturbance part changes little " +
               "with r because most of it comes from near and above the first resonance, where the observer's gain does not reach and " +
               "|d → e_ẑ| is set by the model's error (the peaks of the figure above), not by r; only below the observer's bandwidth does a " +
               "higher gain (lower r) shrink it. Solid: total RMS error; dashed: noise part; dotted: disturbance part. The diamond marks the " +
               "recommended r.");
    var tr = [];
    keysOf(T, false).forEach(function (k) {
      var t = T[k];
      if (!isObj(t)) return;
      tr.push({ x: t.r, y: t.total_rms, mode: "lines", line: { color: colorOf(k), width: 2.5 }, name: nameOf(k) + " total", legendgroup: k });
      if (t.noise_rms) tr.push({ x: t.r, y: t.noise_rms, mode: "lines", line: { color: colorOf(k), width: 1.5, dash: "dash" }, name: k + " noise part", legendgroup: k });
      if (t.disturbance_rms) tr.push({ x: t.r, y: t.disturbance_rms, mode: "lines", line: { color: colorOf(k), width: 1.5, dash: "dot" }, name: k + " disturbance part", legendgroup: k });
      if (t.recommended_r) {
        // the total at the recommended r, interpolated in log-log coordinates
        var lr = Math.log(t.recommended_r), y = null;
        for (var i = 1; i < t.r.length; i++) {
          var a = Math.log(t.r[i - 1]), b = Math.log(t.r[i]);
          if ((lr - a) * (lr - b) <= 0 && a !== b) {
            var w = (lr - a) / (b - a);
            y = Math.exp((1 - w) * Math.log(t.total_rms[i - 1]) + w * Math.log(t.total_rms[i]));
            break;
          }
        }
        if (y !== null) tr.push({ x: [t.recommended_r], y: [y], mode: "markers", marker: { symbol: "diamond", size: 12, color: colorOf(k), line: { color: "#000", width: 1 } },
                                  name: k + " recommended r = " + fmt(t.recommended_r), legendgroup: k });
      }
    });
    if (isObj(T.rb) && tr.length) {
      var rs = T.P1 ? T.P1.r : T.P2.r;
      var tot = Math.hypot(T.rb.noise_rms || 0, T.rb.disturbance_rms || 0);
      tr.push({ x: [rs[0], rs[rs.length - 1]], y: [tot, tot], mode: "lines", line: { color: COLORS.rb, width: 2, dash: "dashdot" }, name: NAMES.rb + " (no r)" });
    }
    plot(s, tr, baseLayout({ xaxis: axis("observer weight r", "log"), yaxis: axis("RMS of e_ẑ (m)", "log"),
                             legend: { orientation: "v", x: 1.02, y: 1 }, margin: { l: 72, r: 10, t: 20, b: 52 } }), 420);
    var rows = [];
    keysOf(T, false).forEach(function (k) { if (isObj(T[k])) rows.push([nameOf(k), fmt(T[k].recommended_r)]); });
    if (rows.length) table(s, ["estimator", "recommended r"], rows);
  }

  /* A paragraph "label: text" whose text comes from the data file (never parsed as HTML). */
  function labeled(parent, label, text, cls) {
    parent.appendChild(el("p", { "class": cls || "explain" }, [el("b", { text: label + ": " }), String(text)]));
  }
  function warn(parent, text) {
    parent.appendChild(el("p", { "class": "warning", style: "color: #9a5a00; font-weight: 600; margin: 6px 0 10px;", text: "⚠ " + text }));
  }
  // A value with its standard deviation: the value to the σ's second significant digit.
  function withStd(v, sd) {
    if (typeof v !== "number" || !isFinite(v)) return "–";
    if (typeof sd !== "number" || !isFinite(sd) || !(sd > 0)) return fmt(v);
    var d = Math.min(12, Math.max(0, Math.ceil(-Math.log10(sd)) + 1));
    return v.toFixed(d) + " ± " + sd.toPrecision(2);
  }
  function hzBand(b) { return Array.isArray(b) && b.length === 2 ? fmt(b[0]) + "–" + fmt(b[1]) + " Hz" : null; }
  function positive(v) { return typeof v === "number" && isFinite(v) && v > 0; }
  /* The sections of the measured-data pipeline are left out of other reports; in a report of
   * `poise auto` (source "auto") an absent key is said to be missing. */
  function autoSection(D, key, id, title, what) {
    if (D[key] === undefined && D.source !== "auto") return null;
    var s = section(id, title);
    if (!isObj(D[key])) { missing(s, what); return null; }
    return s;
  }

  function stabilizationSection(D) {
    var s = autoSection(D, "stabilization", "stabilization", "Model order (stabilization diagram)", "The model-order search");
    if (!s) return;
    var S = D.stabilization, orders = (Array.isArray(S.orders) ? S.orders : []).filter(isObj);
    var G = isObj(S.diagram) ? S.diagram : {}, poles = Array.isArray(G.poles) ? G.poles : [];
    var clusters = (Array.isArray(G.clusters) ? G.clusters : []).filter(isObj);
    var fitted = (Array.isArray(S.modes) ? S.modes : []).filter(isObj);
    var chosen = S.chosen, b = Array.isArray(S.band_hz) && S.band_hz.length === 2 ? S.band_hz : null;
    var allowed = Array.isArray(G.allowed_hz) && G.allowed_hz.length === 2 ? G.allowed_hz : null;
    explain(s, "P2 needs the number k of flexible modes. A linear estimator (pLSCF, the polyreference least-squares " +
               "complex-frequency method of modal analysis) gives the poles of rational models of every order in one pass, " +
               "weighted by the FRF's variance; each pole is drawn at its frequency on the row of its model order (the number of poles). " +
               "Physical poles that stay put as the order grows (frequency, damping and participation vector) are linked into chains; " +
               "a chain long enough is a mode (filled). Open circles: linked but on a chain too short to count; grey dots: physical but " +
               "not linked; crosses: outside the physical band or with non-physical damping. The structured fit (rigid body, compliance " +
               "and the modes) then refines all modes together; the dotted lines are its modes.");
    var fr = [["modes", typeof chosen === "number" ? chosen + " mode" + (chosen === 1 ? "" : "s") : "–"],
              ["rigid-body rank", fmt(S.rigid_rank)], ["method", G.method || "–"], ["references", fmt(G.references)]];
    if (Array.isArray(G.orders) && G.orders.length === 2) fr.push(["orders (poles)", G.orders[0] + "…" + G.orders[1]]);
    if (typeof G.min_cluster_size === "number") fr.push(["a mode: a chain of at least", G.min_cluster_size + " poles"]);
    if (b) fr.push(["fitted band", hzBand(b)]);
    if (allowed) fr.push(["physical band", hzBand(allowed)]);
    facts(s, fr);

    var lo = b ? b[0] : 0, hi = allowed ? allowed[1] : (b ? b[1] : 1);
    if (!(hi > lo)) { lo = 0; hi = 1; }
    var pad = 0.02 * (hi - lo), x0 = Math.max(0, lo - pad), x1 = hi + pad;
    var kinds = {
      m: { name: "on a mode chain", marker: { symbol: "circle", color: "#17324f", size: 7 } },
      c: { name: "linked, chain too short", marker: { symbol: "circle-open", color: "#17324f", size: 7, line: { width: 1.2 } } },
      p: { name: "physical, not linked", marker: { symbol: "circle", color: "#9aa3b0", size: 4 } },
      n: { name: "not physical", marker: { symbol: "x-thin-open", color: "#c3c8cf", size: 5, line: { width: 1 } } }
    };
    var pts = { m: { x: [], y: [], text: [] }, c: { x: [], y: [], text: [] }, p: { x: [], y: [], text: [] }, n: { x: [], y: [], text: [] } };
    var omax = 0;
    poles.forEach(function (q) {
      if (!Array.isArray(q) || q.length < 6) return;
      var o = q[0], f = q[1], z = q[2], kind = !q[3] ? "n" : (q[5] >= 0 ? "m" : (q[4] ? "c" : "p"));
      if (typeof f !== "number" || !isFinite(f) || f < x0 || f > x1) return;
      omax = Math.max(omax, o);
      var P = pts[kind];
      P.x.push(f); P.y.push(o);
      P.text.push("order " + o + "<br>f = " + fmt(f) + " Hz<br>ζ = " + fmt(z));
    });
    var tr = [];
    ["n", "p", "c", "m"].forEach(function (kind) {
      var P = pts[kind];
      if (P.x.length) tr.push({ x: P.x, y: P.y, text: P.text, mode: "markers", marker: kinds[kind].marker, name: kinds[kind].name,
                                hovertemplate: "%{text}<extra></extra>", cliponaxis: false });
    });
    var shapes = [];
    if (b && x1 > b[1] + pad)
      shapes.push({ type: "rect", xref: "x", x0: b[1], x1: x1, yref: "paper", y0: 0, y1: 1, fillcolor: "rgba(90,99,115,0.08)",
                    line: { width: 0 }, layer: "below" });
    fitted.forEach(function (m) {
      if (positive(m.freq_hz) && m.freq_hz >= x0 && m.freq_hz <= x1)
        shapes.push({ type: "line", xref: "x", x0: m.freq_hz, x1: m.freq_hz, yref: "paper", y0: 0, y1: 1, layer: "below",
                      line: { color: colorOf("P2"), width: 1.2, dash: "dot" } });
    });
    if (tr.length)
      plot(s, tr, baseLayout({ xaxis: axis("frequency (Hz)", "linear", { range: [x0, x1] }),
                               yaxis: axis("model order (poles)", "linear", { range: [0, omax + 2], zeroline: false }),
                               shapes: shapes, margin: { l: 72, r: 24, t: 36, b: 52 } }), 420);

    // The modes: the diagram's cluster and the refined mode with its standard deviation.
    if (clusters.length || fitted.length) {
      var mrows = [], used = {};
      clusters.forEach(function (c, i) {
        var best = null, bi = -1;
        fitted.forEach(function (m, j) {
          if (used[j] || !positive(m.freq_hz)) return;
          var e = Math.abs(m.freq_hz - c.freq_hz) / c.freq_hz;
          if (e <= 0.01 && (best === null || e < Math.abs(best.freq_hz - c.freq_hz) / c.freq_hz)) { best = m; bi = j; }
        });
        if (bi >= 0) used[bi] = true;
        mrows.push([String(i + 1), fmt(c.freq_hz), fmt(c.damping), String(c.size) + " (" + c.first_order + "–" + c.last_order + ")",
                    best ? withStd(best.freq_hz, best.freq_std_hz) : "–", best ? withStd(best.damping, best.damping_std) : "–"]);
      });
      fitted.forEach(function (m, j) {
        if (!used[j]) mrows.push(["–", "–", "–", "–", withStd(m.freq_hz, m.freq_std_hz), withStd(m.damping, m.damping_std)]);
      });
      table(s, ["mode", "diagram f (Hz)", "diagram ζ", "chain (orders)", "refined f (Hz) ± σ", "refined ζ ± σ"], mrows);
    }

    var rows = orders.map(function (o) {
      var f = o.freq_hz || [], z = o.damping || [];
      return [String(o.modes) + (o.accepted ? " (chosen)" : ""), fmt(o.cost),
              typeof o.fraction_within_bound === "number" ? fmt(100 * o.fraction_within_bound) + " %" : "–",
              f.length ? f.map(function (fi, i) { return fmt(fi) + " (" + fmt(z[i]) + ")"; }).join(", ") : "–", o.verdict || ""];
    });
    if (rows.length) {
      var t = table(s, ["k", "χ²", "within 95 % bounds", "modes: f in Hz (ζ)", "what"], rows);
      Array.prototype.forEach.call(t.rows, function (row, i) {
        if (i > 0 && orders[i - 1].accepted) { row.style.background = hexA(colorOf("P2"), 0.12); row.style.fontWeight = "600"; }
        var last = row.cells[row.cells.length - 1];
        if (last) last.style.textAlign = "left";
        if (row.cells[3]) row.cells[3].style.textAlign = "left";
        row.cells[0].style.whiteSpace = "nowrap";
      });
    }
    (Array.isArray(S.warnings) ? S.warnings : []).forEach(function (w) { warn(s, w); });
    if (S.rank_decision) labeled(s, "Rigid-body rank", S.rank_decision);
    if (S.rule) labeled(s, "Rule", S.rule);
    if (S.decision) labeled(s, "Decision", S.decision);
  }

  function noiseSection(D) {
    var s = autoSection(D, "noise", "noise", "Sensor noise", "The sensor noise");
    if (!s) return;
    var N = D.noise, ch = Array.isArray(N.channels) ? N.channels : [], sg = Array.isArray(N.sigma_m) ? N.sigma_m : [];
    var n = Math.max(ch.length, sg.length), s2 = 0, cnt = 0;
    sg.forEach(function (v) { if (typeof v === "number" && isFinite(v)) { s2 += v * v; cnt++; } });
    var mean2 = cnt ? s2 / cnt : null, band = hzBand(N.band_hz);
    explain(s, (N.source === "given" ? "The noise σ_i of every sensor y, as given in the settings (not estimated from the records)."
                                      : "The noise σ_i of every sensor y, estimated from the period-to-period scatter of the periodic records" +
                                        (band ? " in the band " + band : "") + ".") +
               " It sets the shape of the observer's noise covariance R = r·diag(σ_i²)/σ̄², σ̄² the mean of the σ_i², so that r is the one " +
               "knob (R = r·I when all σ_i are equal).");
    var fr = [["source", N.source === "given" ? "given" : (N.source === "records" ? "estimated from the records" : (N.source || "–"))]];
    if (band) fr.push(["band", band]);
    if (mean2 !== null) fr.push(["σ̄ (RMS over the sensors)", fmt(Math.sqrt(mean2)) + " m"]);
    facts(s, fr);
    var rows = [];
    for (var i = 0; i < n; i++)
      rows.push([ch[i] !== undefined ? String(ch[i]) : "y" + (i + 1), fmt(sg[i]),
                 mean2 && typeof sg[i] === "number" ? fmt(sg[i] * sg[i] / mean2) : "–"]);
    table(s, ["sensor", "σ (m)", "σ_i²/σ̄² (diagonal of R/r)"], rows);
  }

  function tradeoffMeasuredSection(D) {
    var s = autoSection(D, "tradeoff_measured", "tradeoff-measured", "Choosing r on the records (Fig. 5, measured)", "The measured trade-off");
    if (!s) return;
    var T = D.tradeoff_measured, recs = Array.isArray(T.records) ? T.records : [];
    var budget = keysOf(T, false).some(function (k) { return isObj(T[k]) && T[k].criterion_kind === "budget"; });
    var b0 = keysOf(T, false).map(function (k) { return T[k]; }).filter(function (t) { return isObj(t) && Array.isArray(t.band_hz); })[0];
    if (budget)
      explain(s, "For every r of the grid each observer is designed and run on all records that have z (the identification sensor at the POI). " +
                 "The chosen r minimizes J, the error budget measured on the disturbance-excited record" + (b0 ? " " + pretty(b0.budget_record) : "") +
                 ": its disturbance part (dotted) is the RMS of e_ẑ that the design's random-walk disturbance (intensity q" +
                 (positive(T.q) ? " = " + fmt(T.q) + " N²/s" : "") + ") would cause through the measured |d → e_ẑ| over the excited lines" +
                 (b0 ? " (" + fmt(b0.band_hz[0]) + "–" + fmt(b0.band_hz[1]) + " Hz)" : "") + "; its noise part (dashed) is the part of e_ẑ that does not repeat " +
                 "from period to period, the sensor noise as the observer passes it on. Low r means high gain: the noise part grows; high r means low gain: " +
                 "the disturbance part grows, since the observer follows the disturbance late. This is the oracle's trade-off (the paper's Fig. 5), measured. " +
                 "Thin lines: the RMS of e_ẑ on each record alone (on records the fit did not use, a cross-validation). Diamond: the chosen r; " +
                 "dotted vertical: the noise-matched r₀ = σ̄²·Ts; dash-dot: ẑ_RB's budget, which has no r. A chosen r at the edge of the grid is flagged.");
    else
      explain(s, "For every r of the grid each observer is designed and run on all records that have z (the identification sensor at the POI), " +
                 "and scored by J, the RMS of e_ẑ = z − ẑ over all these records after the transient (no periodic record excites d with z recorded, " +
                 "so the error budget cannot be measured). Low r means high gain: the observer trusts the sensors and passes their noise on; high r means " +
                 "low gain: it trusts the model and follows the disturbance late. Solid: J(r) of each model; thin: each record alone; diamond: the chosen r " +
                 "(least J); dotted: the noise-matched r₀ = σ̄²·Ts; dash-dot: ẑ_RB, which has no r. A chosen r at the edge of the grid is flagged.");
    var keys = keysOf(T, false);
    var fr = [["scored records", recs.length ? recs.join(", ") : "–"]];
    keys.forEach(function (k) { if (isObj(T[k]) && T[k].chosen_r !== undefined) fr.push([k + " chosen r", fmt(T[k].chosen_r)]); });
    var r0s = keys.map(function (k) { return isObj(T[k]) ? T[k].noise_matched_r : null; }).filter(positive);
    var sameR0 = r0s.length && r0s.every(function (v) { return Math.abs(v - r0s[0]) <= 1e-9 * r0s[0]; });
    if (sameR0) fr.push(["noise-matched r₀", fmt(r0s[0])]);
    facts(s, fr);
    keys.forEach(function (k) {
      if (isObj(T[k]) && T[k].at_edge)
        warn(s, "The chosen r of " + nameOf(k) + " (" + fmt(T[k].chosen_r) + ") lies at the edge of the r grid: J may fall further " +
                "beyond it; widen the grid (poise auto --r-decades).");
    });

    var tr = [], rmin = Infinity, rmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    function span(xs, ys) {
      (xs || []).forEach(function (x, i) {
        if (positive(x) && positive(ys[i])) { rmin = Math.min(rmin, x); rmax = Math.max(rmax, x); ymin = Math.min(ymin, ys[i]); ymax = Math.max(ymax, ys[i]); }
      });
    }
    // null where the design failed: the line has a gap there.
    function clean(ys) { return (ys || []).map(function (v) { return positive(v) ? v : null; }); }
    // Legend: per model its J, the chosen r and the records, then r₀ and ẑ_RB (plotting order: records below J).
    keys.forEach(function (k, m) {
      var t = T[k];
      if (!isObj(t) || !Array.isArray(t.r)) return;
      var c = colorOf(k), J = clean(Array.isArray(t.criterion) ? t.criterion : t.rms_ez), rank = 100 + 10 * m;
      span(t.r, J);
      [["disturbance_rms", "dot", "disturbance part"], ["noise_rms", "dash", "noise part"]].forEach(function (p) {
        if (!Array.isArray(t[p[0]])) return;
        var y = clean(t[p[0]]);
        span(t.r, y);
        tr.push({ x: t.r, y: y, mode: "lines", line: { color: c, width: 1.5, dash: p[1] }, name: k + " " + p[2], legendgroup: k, legendrank: rank + 3 + (p[1] === "dash" ? 1 : 0),
                  hovertemplate: "r = %{x:.3e}<br>%{y:.3e} m<extra>" + k + " " + p[2] + "</extra>" });
      });
      (Array.isArray(t.record_rms_ez) ? t.record_rms_ez : []).forEach(function (ys, i) {
        var y = clean(ys), name = recs[i] !== undefined ? pretty(recs[i]) : "record " + (i + 1);
        span(t.r, y);
        tr.push({ x: t.r, y: y, mode: "lines", line: { color: c, width: 1 }, opacity: 0.4, name: k + " per record", legendgroup: k + "-records",
                  showlegend: i === 0, legendrank: rank + 2, hovertemplate: "r = %{x:.3e}<br>%{y:.3e} m<extra>" + k + ": " + name + "</extra>" });
      });
      tr.push({ x: t.r, y: J, mode: "lines+markers", line: { color: c, width: 2.5 }, marker: { size: 5, color: c }, name: nameOf(k) + " J(r)",
                legendgroup: k, legendrank: rank, hovertemplate: "r = %{x:.3e}<br>J = %{y:.3e} m<extra>" + nameOf(k) + "</extra>" });
      if (positive(t.chosen_r)) {
        // J at the chosen r: the grid point nearest in log r.
        var best = -1;
        t.r.forEach(function (r, i) { if (positive(r) && J[i] !== null && (best < 0 || Math.abs(Math.log(r / t.chosen_r)) < Math.abs(Math.log(t.r[best] / t.chosen_r)))) best = i; });
        if (best >= 0) tr.push({ x: [t.chosen_r], y: [J[best]], mode: "markers", legendgroup: k, legendrank: rank + 1, name: k + " chosen r = " + fmt(t.chosen_r) + (t.at_edge ? " (grid edge)" : ""),
                                 marker: { symbol: "diamond", size: 13, color: c, line: { color: "#000", width: 1 } },
                                 hovertemplate: "chosen r = %{x:.3e}<br>J = %{y:.3e} m<extra>" + nameOf(k) + "</extra>" });
      }
    });
    var rbJ = isObj(T.rb) ? (budget && positive(T.rb.total_rms) ? T.rb.total_rms : T.rb.rms_ez) : null;
    if (positive(rbJ)) { ymin = Math.min(ymin, rbJ); ymax = Math.max(ymax, rbJ); }
    if (tr.length && isFinite(ymin)) {
      var ylo = ymin / 1.5, yhi = ymax * 1.5;
      if (sameR0) tr.push({ x: [r0s[0], r0s[0]], y: [ylo, yhi], mode: "lines", line: { color: "#5a6373", width: 1.5, dash: "dot" },
                            legendrank: 900, name: "noise-matched r₀ = " + fmt(r0s[0]), hovertemplate: "r₀ = %{x:.3e}<extra></extra>" });
      else keys.forEach(function (k) {
        var r0 = isObj(T[k]) ? T[k].noise_matched_r : null;
        if (positive(r0)) tr.push({ x: [r0, r0], y: [ylo, yhi], mode: "lines", line: { color: colorOf(k), width: 1.5, dash: "dot" }, legendgroup: k, legendrank: 900,
                                    name: k + " noise-matched r₀ = " + fmt(r0), hovertemplate: "r₀ = %{x:.3e}<extra></extra>" });
      });
      if (positive(rbJ))
        tr.push({ x: [rmin, rmax], y: [rbJ, rbJ], mode: "lines", line: { color: COLORS.rb, width: 2, dash: "dashdot" },
                  legendrank: 901, name: NAMES.rb + " (no r)", hovertemplate: "J = %{y:.3e} m<extra>" + NAMES.rb + "</extra>" });
      plot(s, tr, baseLayout({ xaxis: axis("observer weight r", "log"),
                               yaxis: axis(budget ? "J (error budget), RMS of e_ẑ (m)" : "J: RMS of e_ẑ over the records (m)", "log", { range: [Math.log10(ylo), Math.log10(yhi)] }),
                               legend: { orientation: "v", x: 1.02, y: 1 }, margin: { l: 72, r: 10, t: 20, b: 52 } }), 440);
    }

    // At the chosen r: J and each record's RMS.
    var rows = [];
    keys.forEach(function (k) {
      var t = T[k];
      if (!isObj(t) || !Array.isArray(t.r)) return;
      var i = t.r.indexOf(t.chosen_r);
      if (i < 0) t.r.forEach(function (r, j) { if (positive(r) && (i < 0 || Math.abs(Math.log(r / t.chosen_r)) < Math.abs(Math.log(t.r[i] / t.chosen_r)))) i = j; });
      var at = function (a) { return i >= 0 && Array.isArray(a) && a[i] !== null && a[i] !== undefined ? fmt(a[i]) : "–"; };
      rows.push([nameOf(k), fmt(t.chosen_r), positive(t.noise_matched_r) ? fmt(t.chosen_r / t.noise_matched_r) : "–", t.at_edge ? "yes" : "no",
                 at(Array.isArray(t.criterion) ? t.criterion : t.rms_ez)].concat(budget ? [at(t.disturbance_rms), at(t.noise_rms)] : [], [at(t.rms_ez)],
                 recs.map(function (_, j) { return Array.isArray(t.record_rms_ez) ? at(t.record_rms_ez[j]) : "–"; })));
    });
    if (isObj(T.rb)) rows.push([NAMES.rb, "–", "–", "–", fmt(rbJ)].concat(budget ? [fmt(T.rb.disturbance_rms), fmt(T.rb.noise_rms)] : [], [fmt(T.rb.rms_ez)],
                                                                    recs.map(function () { return "–"; })));
    if (rows.length) table(s, ["estimator", "chosen r", "r / r₀", "at grid edge", "J (m)"].concat(budget ? ["disturbance part (m)", "noise part (m)"] : [],
                                                                                                ["RMS e_ẑ, all records (m)"], recs.map(function (r) { return pretty(r) + " (m)"; })), rows);
    if (budget) budgetBandsTable(s, T, keys);
    if (isObj(D.als)) alsTable(s, D.als, keys);
  }

  // Step 6: the noise estimated from the innovations (ALS), the whiteness verdict and the
  // calibrated error bar of each observer's redesign.
  function alsTable(s, A, keys) {
    var rows = [], lags = null, recs = null, level = null;
    keys.forEach(function (k) {
      var a = A[k];
      if (!isObj(a)) return;
      if (!a.ran) { rows.push([nameOf(k), "not run: " + (a.reason || "")].concat(["", "", "", "", "", ""])); return; }
      lags = a.lags; recs = a.records; level = a.whiteness_level;
      var sig = Array.isArray(a.sigma_m) ? a.sigma_m.map(function (v) { return fmt(v); }).join(", ") : "–";
      rows.push([nameOf(k), fmt(a.q) + (a.q_resolved ? "" : " (not resolved)"), fmt(a.q_s), sig,
                 fmt(a.whiteness_p) + (a.white ? " (white)" : " (not white)") + ", max ρ " + fmt(a.max_autocorrelation),
                 a.predicted_std_ez === null ? "–" : fmt(a.predicted_std_ez), a.measured_std_ez === null ? "–" : fmt(a.measured_std_ez)]);
    });
    if (!rows.length) return;
    explain(s, "Noise from the innovations: autocovariance least squares on each observer's innovations over " + (Array.isArray(recs) ? recs.map(pretty).join(", ") : "the records") +
               " (records not excited at d; periodic ones without the part that repeats from period to period), " + fmt(lags) + " lags, q, q_s and the sensor variances kept ≥ 0. " +
               "The observer is designed again with them; its innovations' whiteness (multivariate portmanteau test, level " + fmt(level) + ") is the verdict on the model, and its predicted " +
               "std of e_ẑ (with the z sensor's noise) stands next to the measured one.");
    table(s, ["estimator", "q (N²/s)", "q_s (N²·s)", "σ per sensor (m)", "whiteness p", "predicted std e_ẑ (m)", "measured std e_ẑ (m)"], rows);
  }

  // The error budget per band at the chosen r: measured on the excited lines, the model's below
  // and above them, and the model's own part over the measured band as its check.
  function budgetBandsTable(s, T, keys) {
    var rows = [], hi = null, lo = null, fmin = null, inJ = null;
    keys.forEach(function (k) {
      var t = T[k];
      if (!isObj(t) || !Array.isArray(t.r) || !Array.isArray(t.disturbance_below_band_rms)) return;
      var i = t.r.indexOf(t.chosen_r);
      if (i < 0) return;
      var bb = isObj(t.beyond_band) ? t.beyond_band : {};
      if (bb.computed === false) return;
      if (Array.isArray(t.band_hz)) { lo = t.band_hz[0]; hi = t.band_hz[1]; }
      fmin = bb.f_min_hz; inJ = bb;
      var v = function (a) { return Array.isArray(a) && a[i] !== null && a[i] !== undefined ? fmt(a[i]) : "–"; };
      rows.push([nameOf(k), v(t.disturbance_below_band_rms), v(t.disturbance_rms), v(t.disturbance_model_in_band_rms), v(t.disturbance_above_band_rms), v(t.noise_rms), v(t.criterion)]);
    });
    if (!rows.length) return;
    explain(s, "The disturbance part of the budget per band at the chosen r. Measured on the excited lines " + fmt(lo) + "–" + fmt(hi) + " Hz; below them (from " + fmt(fmin) +
               " Hz) and above them (to fs/2) the fitted P2 predicts it, with each observer as designed. The part below " + (inJ && inJ.below_in_j ? "enters" : "does not enter") +
               " J; the part above, which holds only the modes the records showed, " + (inJ && inJ.above_in_j ? "enters J." : "is the unmeasured share and does not enter J.") +
               " The model's part over the measured band is its check against the measured one.");
    table(s, ["estimator", "below the band, model (m)", "measured band (m)", "measured band, model (m)", "above the band, model (m)", "noise part (m)", "J (m)"], rows);
  }

  function timeSection(D) {
    var s = section("time", "Time-domain runs (Fig. 8)");
    var TD = D.time_domain, recorded = D.source === "recorded" || D.source === "auto";
    if (!isObj(TD)) return missing(s, "The time-domain runs");
    explain(s, (recorded ? "The estimators run on the recorded experiments (u and y as recorded; z and d where the records hold them)."
                                         : "Simulated closed-loop runs with three disturbances.") +
               " Top: the POI estimation error e_ẑ of each estimator; bottom: the observers' disturbance estimates d̂ against the disturbance d.");
    Object.keys(TD).forEach(function (name) {
      var r = TD[name];
      if (!isObj(r)) return;
      s.appendChild(el("h3", { text: (recorded ? "Record: " : "Disturbance: ") + pretty(name) }));
      var tr = [];
      keysOf(r.ez, true).forEach(function (k) {
        if (r.ez && Array.isArray(r.ez[k])) tr.push({ x: r.t, y: r.ez[k], mode: "lines", line: { color: colorOf(k), width: 1.3 }, name: "e_ẑ of " + nameOf(k), legendgroup: k });
      });
      if (Array.isArray(r.d)) tr.push({ x: r.t, y: r.d, yaxis: "y2", mode: "lines", line: { color: COLORS.d, width: 2 }, name: "d (true)" });
      keysOf(r.d_hat, false).forEach(function (k) {
        if (r.d_hat && Array.isArray(r.d_hat[k])) tr.push({ x: r.t, y: r.d_hat[k], yaxis: "y2", mode: "lines", line: { color: colorOf(k), width: 1.3, dash: "dash" }, name: "d̂ of " + nameOf(k), legendgroup: k });
      });
      plot(s, tr, baseLayout({ xaxis: axis("time (s)", "linear", { anchor: "y2" }),
                               yaxis: axis("e_ẑ (m)", "linear", { domain: [0.55, 1] }),
                               yaxis2: axis("d, d̂ (N)", "linear", { domain: [0, 0.45], anchor: "x" }),
                               margin: { l: 76, r: 24, t: 44, b: 52 } }), 480);
    });
  }

  var METRIC_LABELS = { rms_ez: "RMS e_ẑ (m)", max_abs_ma: "max |MA(e_ẑ)| (m)", max_msd: "max MSD(e_ẑ) (m)",
                        d_rel_error: "‖d̂ − d‖ / ‖d‖" };

  function metricsSection(D) {
    var s = section("metrics", "Metrics");
    var Mx = D.metrics;
    if (!isObj(Mx)) return missing(s, "The metrics");
    explain(s, "Per run and estimator: the RMS of the POI error, the largest moving average (MA) and moving standard deviation (MSD) " +
               "of the error, and the relative error of the disturbance estimate.");
    var keys = [];
    Object.keys(Mx).forEach(function (run) { Object.keys(Mx[run] || {}).forEach(function (est) {
      Object.keys(Mx[run][est] || {}).forEach(function (k) { if (keys.indexOf(k) < 0) keys.push(k); }); }); });
    var rows = [];
    Object.keys(Mx).forEach(function (run) { Object.keys(Mx[run] || {}).forEach(function (est) {
      rows.push([pretty(run) + " · " + nameOf(est)].concat(keys.map(function (k) { return fmt(Mx[run][est][k]); })));
    }); });
    table(s, ["run · estimator"].concat(keys.map(function (k) { return METRIC_LABELS[k] || k; })), rows);
  }

  // Inferential control: the loop closed on ẑ against the conventional one (docs/method.md §9).
  function loopName(k) { return k === "P1" || k === "P2" ? "on ẑ of " + k : nameOf(k); }
  function inferentialSection(D) {
    var I = D.inferential_control;
    if (!isObj(I)) return;  // reports of recorded data have no loop to close
    var s = section("inferential", "Inferential control: the loop closed on ẑ");
    explain(s, "The heave controller acts on the estimated POI height instead of the sensors' rigid-body heave: its coordinate becomes " +
               "(S y)<sub>heave</sub> + F·(ẑ − ẑ<sub>RB</sub>), the estimated local deformation at the POI added through a low-pass F, so that " +
               "the three controlled coordinates still span the rigid body and hold ẑ at its setpoint. Roll and pitch stay on the sensors, and the " +
               "controllers keep their tuning, except in the “designed” loops, whose three controllers (the same PI, lead, low-pass and notches) are " +
               "retuned on the observer's model to a stated specification and then checked here like the others. Each loop is checked on the true plant (all modes): its closed-loop poles and its modulus margin, " +
               "the smallest distance of the MIMO loop to −1. The “d̂ compensation” loops also cancel the estimated hood force. The “acceleration " +
               "feedforward” loops add u<sub>ff</sub> = A (S M<sub>inv</sub> A)<sup>−1</sup> e<sub>0</sub> a<sub>ref</sub> from the observer's model: " +
               "outside the loop, so their poles and margins are those of the loop without it; they change the setpoint move only.");
    var L = I.loops || {}, names = Object.keys(L);
    var order = ["conventional", "P1", "P2"].filter(function (k) { return names.indexOf(k) >= 0; });
    names.forEach(function (k) { if (order.indexOf(k) < 0) order.push(k); });
    var runs = isObj(I.metrics) ? I.metrics : {}, cases = Object.keys(runs);
    function margin(v, hz) { return typeof v === "number" ? fmt(v) + (positive(hz) ? " at " + fmt(hz) + " Hz" : "") : "–"; }
    var withFrf = order.some(function (k) { return L[k] && isObj(L[k].frf_check); });
    var rows = order.map(function (k) {
      var l = L[k] || {};
      var out = typeof l.modulus_margin_output === "number" ? l.modulus_margin_output : null;
      var row = [loopName(k), l.stable ? "yes" : "NO" + (l.message ? " (" + l.message + ")" : ""), fmt(l.max_abs_pole),
                 margin(typeof l.modulus_margin_input === "number" ? l.modulus_margin_input : l.modulus_margin,
                        typeof l.modulus_margin_input_hz === "number" ? l.modulus_margin_input_hz : l.modulus_margin_hz),
                 margin(out, l.modulus_margin_output_hz)];
      if (withFrf) {
        var F = l.frf_check;
        row.push(isObj(F) ? (F.stable ? "stable" : (F.resolved ? "UNSTABLE" : "unresolved")) + "; " +
                            margin(F.modulus_margin_input, F.modulus_margin_input_hz) + " · " +
                            margin(F.modulus_margin_output, F.modulus_margin_output_hz) +
                            (isObj(F.worst_case) ? " (over the bounds ≥ " + fmt(F.worst_case.input) + " · " + fmt(F.worst_case.output) + ")" : "")
                          : "–");
      }
      return row.concat(cases.map(function (c) { var r = (runs[c] || {})[k]; return isObj(r) && r.rms_z !== null ? fmt(r.rms_z) : "–"; }));
    });
    table(s, ["loop", "stable", "max |pole|", "modulus margin, plant input σ_min(I + KP)", "modulus margin, plant output σ_min(I + PK)"]
               .concat(withFrf ? ["on the measured FRF: verdict; input · output margin"] : [])
               .concat(cases.map(function (c) { return "RMS z − r_z, " + pretty(c) + " (m)"; })), rows);
    order.forEach(function (k) {
      var l = L[k];
      if (l && isObj(l.output_direction) && Array.isArray(l.output_direction.re))
        explain(s, loopName(k) + ": the output-side margin " + fmt(l.modulus_margin_output) + " at " + fmt(l.modulus_margin_output_hz) +
                   " Hz is attained for sensor noise in the direction [" + l.output_direction.re.map(function (v) { return v.toFixed(2); }).join(", ") +
                   "] (real parts; the largest entry real): the output sensitivity passes it with gain " + fmt(1 / l.modulus_margin_output) + ".");
    });
    order.forEach(function (k) { if (L[k] && L[k].stable === false) warn(s, loopName(k) + " is unstable on the true plant and was not run."); });
    // The designed loops: the specification, the shapes found and the figures on the model.
    order.forEach(function (k) {
      var G = L[k] && L[k].design;
      if (!isObj(G) || /_(dob|ff)$/.test(k)) return;
      var sp = G.spec || {}, sh = Array.isArray(G.shapes) && G.shapes.length ? G.shapes[0] : {}, M = G.model || {};
      var text = loopName(k) + ": designed on the observer's model to a POI response to the hood's rigid-body force at " + fmt(sp.target_hz) +
                 " Hz of at most " + fmt(sp.target_ratio) + " of the conventional loop's, modulus margins ≥ " + fmt(sp.modulus_margin) +
                 " on both sides, the response at " + fmt(sp.above_hz) + " Hz as small as these allow: crossover " + fmt(sh.bandwidth_hz) +
                 " Hz, integrator ratio " + fmt(sh.integrator_ratio) + ", lead ratio " + fmt(sh.lead_ratio) + ", low-pass ratio " + fmt(sh.lowpass_ratio) +
                 ", notches " + (Array.isArray(G.shapes) ? G.shapes.map(function (x) { return fmt(x.notch_hz); }).join(", ") : "–") +
                 " Hz; on the model the ratio " + fmt(M.target_ratio) + " at " + fmt(sp.target_hz) + " Hz and " + fmt(M.above_ratio) + " at " +
                 fmt(sp.above_hz) + " Hz, margins " + fmt(M.modulus_margin_input) + " · " + fmt(M.modulus_margin_output) +
                 " (" + G.evaluations + " evaluations; specification " + G.status + ").";
      if (G.status === "met") explain(s, text); else warn(s, text + (G.message ? " " + G.message : ""));
    });
    order.forEach(function (k) {
      var C = L[k] && L[k].compensation;
      if (!isObj(C)) return;
      if (C.status === "met")
        explain(s, loopName(k) + ": d̂ cancelled to a fraction " + fmt(C.gain) + " through a " + fmt(C.corner_hz) +
                   " Hz low-pass, the largest that keeps the margins on the model (" + fmt((C.model || {}).modulus_margin_input) + " · " +
                   fmt((C.model || {}).modulus_margin_output) + "); the full cancellation would spend the output side on the sensors' saddle pattern.");
      else warn(s, loopName(k) + ": " + (C.message || "no d̂ compensation keeps the margins") + "; run without it.");
    });
    order.forEach(function (k) {
      var F = L[k] && L[k].feedforward, r = (runs.setpoint || {})[k];
      if (!isObj(F)) return;
      explain(s, loopName(k) + ": the model's heave mass " + fmt(F.mass_kg) + " kg (true " + fmt(F.true_mass_kg) + " kg), gain error " +
                 fmt(F.gain_relative_error) + "; a<sub>ref</sub> read " + fmt(F.a_ref_shift_s) + " s ahead" +
                 (isObj(r) && typeof r.rms_z === "number" ? "; the setpoint move's RMS z − r<sub>z</sub> " + fmt(r.rms_z) + " m, the residual ẑ − r<sub>z</sub> " +
                  "the feedback sees " + fmt(r.rms_z_hat) + " m" : "") + ".");
    });

    var S = I.sensitivity;
    if (isObj(S) && Array.isArray(S.freq_hz)) {
      s.appendChild(el("h3", { text: "Sensitivity at the plant input" }));
      explain(s, "σ<sub>max</sub> of (I + L)<sup>−1</sup>: its peak is 1/(modulus margin). The dotted line is a margin of 0.4.");
      var tr = [];
      order.forEach(function (k) {
        if (Array.isArray(S[k])) tr.push({ x: S.freq_hz, y: S[k], mode: "lines", line: { color: colorOf(k), width: 1.5 }, name: loopName(k) });
      });
      tr.push({ x: [S.freq_hz[0], S.freq_hz[S.freq_hz.length - 1]], y: [2.5, 2.5], mode: "lines",
                line: { color: "#5a6373", width: 1.2, dash: "dot" }, name: "margin 0.4" });
      plot(s, tr, baseLayout({ xaxis: axis("frequency (Hz)", "log"), yaxis: axis("σ_max((I + L)⁻¹)", "log"),
                               legend: { orientation: "h", x: 0, y: -0.22 }, margin: { l: 72, r: 16, t: 16, b: 96 } }), 420);
    }
    var So = I.sensitivity_output;
    if (isObj(So) && Array.isArray(So.freq_hz)) {
      s.appendChild(el("h3", { text: "Sensitivity at the plant output" }));
      explain(s, "σ<sub>max</sub> of (I + P K)<sup>−1</sup>, the gain from sensor noise and output disturbances into the loop: its peak is 1/(output modulus margin).");
      var to = [];
      order.forEach(function (k) {
        if (Array.isArray(So[k])) to.push({ x: So.freq_hz, y: So[k], mode: "lines", line: { color: colorOf(k), width: 1.5 }, name: loopName(k) });
      });
      to.push({ x: [So.freq_hz[0], So.freq_hz[So.freq_hz.length - 1]], y: [2.5, 2.5], mode: "lines",
                line: { color: "#5a6373", width: 1.2, dash: "dot" }, name: "margin 0.4" });
      plot(s, to, baseLayout({ xaxis: axis("frequency (Hz)", "log"), yaxis: axis("σ_max((I + PK)⁻¹)", "log"),
                               legend: { orientation: "h", x: 0, y: -0.22 }, margin: { l: 72, r: 16, t: 16, b: 96 } }), 420);
    }
    var R = I.runs;
    if (isObj(R)) Object.keys(R).forEach(function (c) {
      var r = R[c];
      if (!isObj(r) || !isObj(r.z_error)) return;
      s.appendChild(el("h3", { text: "True POI error: " + pretty(c) }));
      var tr = [];
      order.forEach(function (k) {
        if (Array.isArray(r.z_error[k])) tr.push({ x: r.t, y: r.z_error[k], mode: "lines", line: { color: colorOf(k), width: 1.3 }, name: loopName(k) });
      });
      if (Array.isArray(r.setpoint) && r.setpoint.some(function (v) { return v !== 0; }))
        tr.push({ x: r.t, y: r.setpoint, yaxis: "y2", mode: "lines", line: { color: COLORS.d, width: 1.5, dash: "dash" }, name: "setpoint r_z" });
      // The y range of the errors after the transient (shaded), where the metrics are taken.
      var lo = Infinity, hi = -Infinity, t0 = typeof I.transient_s === "number" ? I.transient_s : 0;
      tr.forEach(function (t) { if (t.yaxis !== "y2") t.y.forEach(function (v, i) { if (r.t[i] >= t0 && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }); });
      var pad = 0.1 * Math.max(hi - lo, 1e-12);
      var lay = { xaxis: axis("time (s)", "linear"),
                  yaxis: axis("z − r_z (m)", "linear", isFinite(lo) ? { range: [lo - pad, hi + pad] } : {}),
                  legend: { orientation: "h", x: 0, y: -0.22 }, margin: { l: 76, r: 96, t: 16, b: 96 } };
      if (tr.some(function (t) { return t.yaxis === "y2"; })) lay.yaxis2 = axis("r_z (m)", "linear", { overlaying: "y", side: "right" });
      if (typeof I.transient_s === "number")
        lay.shapes = [{ type: "rect", xref: "x", yref: "paper", x0: 0, x1: I.transient_s, y0: 0, y1: 1, fillcolor: "rgba(90,99,115,0.08)", line: { width: 0 } }];
      plot(s, tr, baseLayout(lay), 380);
    });
  }

  // A moving POI (poise scan, docs/method.md §9): the path, the error along it, the model's
  // mode-shape entries over the area.
  function movingSection(D) {
    var M = D.moving;
    if (!isObj(M)) return;
    var s = section("moving", "A moving point of interest");
    explain(s, "The POI and the hood force follow the scan path over the wafer. The model was identified from experiments at the " +
               "grid positions alone (one modal fit with shared poles; the d- and z-entries interpolated over the position) and checked at " +
               "held-out positions that the fit did not use. The fixed observer was designed at the centre of the path, the scheduled one on a " +
               "grid of positions; ẑ<sub>RB</sub>(ρ) is the model's rigid-body map at the POI.");
    var st = isObj(M.stability) ? M.stability : {};
    // A moving record validated by poise validate has no held-out positions, speed or stability check.
    var rows = [["positions identified", (M.identified || []).length]];
    if (Array.isArray(M.holdout) && M.holdout.length) {
      rows.push(["held-out positions", M.holdout.length],
                ["held-out error (1–50 Hz)", fmt(100 * M.holdout_rel_error_1_50hz) + " %"],
                ["held-out error (" + (Array.isArray(M.holdout_high_band_hz) ? fmt(M.holdout_high_band_hz[0]) + "–" + fmt(M.holdout_high_band_hz[1]) : "above 50") +
                 " Hz, where the mode shapes move)", typeof M.holdout_rel_error_high === "number" ? fmt(100 * M.holdout_rel_error_high) + " %" : "–"]);
    }
    if (typeof M.record === "string") rows.push(["moving record", M.record]);
    rows.push(["scan", (typeof M.speed_m_s === "number" ? fmt(M.speed_m_s) + " m/s, " : "") + fmt(M.duration_s) + " s"],
              ["scheduled designs", Array.isArray(M.schedule_grid) ? M.schedule_grid[0] + " × " + M.schedule_grid[1] : "–"],
              ["hand-overs", M.switches]);
    if (isObj(M.stability)) rows.push(["stable along the scan at " + fmt(st.speed_m_s) + " m/s", st.stable ? "yes" : "NO"]);
    facts(s, rows);
    var Mx = isObj(D.metrics) && isObj(D.metrics.scan) ? D.metrics.scan : {};
    table(s, ["estimator", "RMS e_ẑ (m)", "max |MA(e_ẑ)| (m)"], ["rb", "fixed", "scheduled"].filter(function (k) { return isObj(Mx[k]); })
      .map(function (k) { return [SCAN_NAMES[k], fmt(Mx[k].rms_ez), fmt(Mx[k].max_abs_ma)]; }));
    if (st.stable === false) warn(s, "The scheduled observer's error did not decay along the scan at the maximum speed.");

    var pl = isObj(D.stage) && isObj(D.stage.plate) ? D.stage.plate : {};
    var lx = pl.length_x_m || 1, ly = pl.length_y_m || 1;
    s.appendChild(el("h3", { text: "The scan path over the plate" }));
    var tr = [{ x: [-lx / 2, lx / 2, lx / 2, -lx / 2, -lx / 2], y: [-ly / 2, -ly / 2, ly / 2, ly / 2, -ly / 2], mode: "lines", fill: "toself",
                fillcolor: "#eef2f7", line: { color: "#5a6373", width: 2 }, name: "plate", hoverinfo: "skip", showlegend: false }];
    if (isObj(M.path)) tr.push({ x: M.path.x, y: M.path.y, mode: "lines", line: { color: "#e07b00", width: 1.5 }, name: "POI + hood path" });
    function mark(list, name, symbol, color) {
      if (!Array.isArray(list) || !list.length) return;
      tr.push({ x: list.map(function (p) { return p[0]; }), y: list.map(function (p) { return p[1]; }), mode: "markers", name: name,
                marker: { symbol: symbol, size: 10, color: color, line: { color: "#fff", width: 1 } } });
    }
    mark(M.identified, "identified positions", "circle", "#1f5fa8");
    mark(M.holdout, "held-out positions", "x", "#c0392b");
    if (isObj(D.stage)) { mark(D.stage.actuators, "actuators", "triangle-up", "#5a6373"); mark(D.stage.sensors, "sensors", "diamond", "#1a9a7a"); }
    plot(s, tr, baseLayout({ xaxis: axis("x (m)", "linear", { range: [-lx * 0.6, lx * 0.6] }),
                             yaxis: axis("y (m)", "linear", { range: [-ly * 0.6, ly * 0.6], scaleanchor: "x", scaleratio: 1 }),
                             legend: { orientation: "h", x: 0, y: -0.18 }, margin: { l: 64, r: 10, t: 10, b: 90 } }), 480);

    if (isObj(M.ez) && Array.isArray(M.t)) {
      s.appendChild(el("h3", { text: "Estimation error along the path" }));
      explain(s, "e_ẑ = z − ẑ at the moving POI, over time; the shaded start is left out of the metrics.");
      var te = [];
      ["rb", "fixed", "scheduled"].forEach(function (k) {
        if (Array.isArray(M.ez[k])) te.push({ x: M.t, y: M.ez[k], mode: "lines", line: { color: SCAN_COLORS[k], width: 1.2 }, name: SCAN_NAMES[k] });
      });
      var lay = { xaxis: axis("time (s)", "linear"), yaxis: axis("e_ẑ (m)", "linear"), legend: { orientation: "h", x: 0, y: -0.22 },
                  margin: { l: 76, r: 16, t: 16, b: 96 } };
      if (typeof M.transient_s === "number")
        lay.shapes = [{ type: "rect", xref: "x", yref: "paper", x0: 0, x1: M.transient_s, y0: 0, y1: 1, fillcolor: "rgba(90,99,115,0.08)", line: { width: 0 } }];
      plot(s, te, baseLayout(lay), 380);
    }
    var H = M.heatmap;
    if (isObj(H) && Array.isArray(H.maps)) {
      s.appendChild(el("h3", { text: "Interpolated mode-shape entries over the area" }));
      explain(s, "c<sub>z</sub> of each fitted flexible mode, the z-entry of its shape at ρ (in the model's own scaling), from the interpolation " +
                 "over the identified positions (dots).");
      var grid = el("div", { "class": "two" });
      s.appendChild(grid);
      H.maps.forEach(function (m) {
        var box = el("div");
        grid.appendChild(box);
        // A heat map from square markers (the report's plotly bundle has scatter traces only).
        var hx = [], hy = [], hz = [];
        H.y.forEach(function (yv, j) { H.x.forEach(function (xv, i) { hx.push(xv); hy.push(yv); hz.push(m.z[j][i]); }); });
        var cell = Math.max(4, Math.floor(260 / Math.max(H.x.length, H.y.length)));
        var tr2 = [{ x: hx, y: hy, mode: "markers", showlegend: false,
                     marker: { symbol: "square", size: cell, color: hz, colorscale: "RdBu", cmid: 0, showscale: true, colorbar: { thickness: 12 } },
                     hovertemplate: "x = %{x:.3f} m<br>y = %{y:.3f} m<br>c_z = %{marker.color:.3g}<extra></extra>" }];
        if (Array.isArray(M.identified)) tr2.push({ x: M.identified.map(function (p) { return p[0]; }), y: M.identified.map(function (p) { return p[1]; }),
                                                    mode: "markers", marker: { color: "#222", size: 6 }, showlegend: false, hoverinfo: "skip" });
        // The title on the left, clear of plotly's mode bar at the top right.
        plot(box, tr2, baseLayout({ title: { text: m.name + " (" + fmt(m.freq_hz) + " Hz)", font: { size: 13 }, x: 0.02, xanchor: "left" },
                                     xaxis: axis("x (m)", "linear"), yaxis: axis("y (m)", "linear", { scaleanchor: "x", scaleratio: 1 }),
                                     showlegend: false, margin: { l: 64, r: 10, t: 36, b: 56 } }), 360);
      });
    }
  }
  var SCAN_NAMES = { rb: "ẑ_RB(ρ), rigid body", fixed: "fixed observer (centre)", scheduled: "scheduled observer" };
  var SCAN_COLORS = { rb: "#5a6373", fixed: "#c0392b", scheduled: "#1f5fa8" };

  function settingsSection(D) {
    var s = section("settings", "Settings used");
    if (!isObj(D.settings)) return missing(s, "The settings");
    explain(s, "Every setting of the run, as dotted keys (the same names as in the TOML configuration).");
    var rows = [];
    (function walk(o, prefix) {
      Object.keys(o).forEach(function (k) {
        var v = o[k], key = prefix ? prefix + "." + k : k;
        if (isObj(v)) walk(v, key);
        else rows.push([key, typeof v === "number" ? fmt(v) : (typeof v === "string" ? v : JSON.stringify(v))]);
      });
    })(D.settings, "");
    var t = table(s, ["key", "value"], rows);
    Array.prototype.forEach.call(t.querySelectorAll("td"), function (td) { td.classList.add("mono"); });
  }

  /* ---------------------------------------------------------------- main */

  function finish() {
    var rendered = plotDivs.filter(function (d) { return d.querySelector(".main-svg") !== null; }).length;
    var st = document.getElementById("poise-status") || el("div", { id: "poise-status", hidden: "hidden" });
    st.setAttribute("data-plots", String(rendered));
    st.setAttribute("data-expected", String(plotDivs.length));
    st.setAttribute("data-errors", String(window.poiseErrors.length));
    // Read by the browser test: the page must not scroll sideways.
    st.setAttribute("data-scrollwidth", String(document.documentElement.scrollWidth));
    st.setAttribute("data-clientwidth", String(document.documentElement.clientWidth));
    st.textContent = window.poiseErrors.join("\n");
    document.body.appendChild(st);
    if (window.poiseErrors.length) document.getElementById("poise-errors").textContent = "Script errors: " + window.poiseErrors.join("; ");
  }

  var D = {};
  try {
    D = JSON.parse(document.getElementById("poise-data").textContent);
  } catch (e) { err("data: " + e); }
  document.title = D.title || "poise report";
  document.getElementById("title").textContent = D.title || "poise report";
  var sub = [];
  if (isObj(D.stage)) sub.push((D.stage.modes_hz || []).length + " flexible modes");
  if (isObj(D.frf)) sub.push((D.frf.outputs || []).length + " × " + (D.frf.inputs || []).length + " FRF on " + (D.frf.freq_hz || []).length + " lines");
  if (isObj(D.stabilization) && typeof D.stabilization.chosen === "number")
    sub.push("order k = " + D.stabilization.chosen + " chosen from the data");
  if (isObj(D.tradeoff)) sub.push("observers P1 and P2");
  else if (isObj(D.tradeoff_measured)) sub.push("observers P1 and P2, r chosen on the records");
  if (D.kind === "scan") sub.push("a moving point of interest");
  document.getElementById("subtitle").textContent = sub.join(" · ");
  if (typeof Plotly === "undefined") err("plotly.js is missing");
  (D.kind === "scan" ? [movingSection, settingsSection] :
   [stageSection, excitationSection, frfSection, stabilizationSection, errorSection, tradeoffSection,
    noiseSection, tradeoffMeasuredSection, timeSection, metricsSection, inferentialSection, settingsSection])
    .forEach(function (f) { try { f(D); } catch (e) { err(f.name + ": " + (e && e.stack ? e.stack.split("\n")[0] : e)); } });
  Promise.all(plotPromises).then(finish, finish);
})();
