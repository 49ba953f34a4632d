// The report's animation: one clock drives every run's 3-D view (frame at or before the
// clock), its status line and the time cursor of its plots (.cursor, its time in data-t);
// the slider, the play button and a click on a plot set the clock. Data: the JSON element
// #servohex-data (servohex.report.data).
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("servohex-data").textContent);
  const runs = data.runs;
  const slider = document.getElementById("time-slider");
  const readout = document.getElementById("time-readout");
  const playButton = document.getElementById("play");
  const speedSelect = document.getElementById("speed");
  const colourSelect = document.getElementById("colour");
  const sceneDivs = runs.map((_, r) => document.getElementById("scene-" + r));
  const plotDivs = runs.map((_, r) => document.getElementById("plots-" + r));
  const state = { t: 0, playing: false, speed: 1, colour: "force", frame: runs.map(() => -1), last: null };
  const drawing = runs.map(() => ({ busy: false, again: false }));
  const cursors = plotDivs.map((div) => {
    const line = document.createElement("div");
    line.className = "cursor";
    div.appendChild(line);
    return line;
  });
  const framesOf = (r) => runs[r].frames;
  const config = { displaylogo: false, responsive: true };

  // the last frame at or before t (the first one before the run starts)
  function frameAt(times, t) {
    let lo = 0;
    let hi = times.length - 1;
    if (t >= times[hi]) return hi;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (times[mid] <= t) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  function joint(frames, k, i) {
    const row = frames.joints[k];
    return [row[3 * i], row[3 * i + 1], row[3 * i + 2]];
  }

  // a closed joint polygon as a triangle fan about its centre (mesh3d)
  function plate(points, order, colour, name) {
    const x = order.map((i) => points[i][0]);
    const y = order.map((i) => points[i][1]);
    const z = order.map((i) => points[i][2]);
    const n = order.length;
    x.push(x.reduce((a, b) => a + b, 0) / n);
    y.push(y.reduce((a, b) => a + b, 0) / n);
    z.push(z.reduce((a, b) => a + b, 0) / n);
    const i = [], j = [], k = [];
    for (let m = 0; m < n; m++) { i.push(n); j.push(m); k.push((m + 1) % n); }
    return { type: "mesh3d", x: x, y: y, z: z, i: i, j: j, k: k, color: colour, opacity: 0.55, name: name, hoverinfo: "name", showlegend: false };
  }

  function marks(frames, legs, k, base, name, symbol, colour) {
    const pts = legs.map((i) => { const s = joint(frames, k, i); return [0, 1, 2].map((c) => (base[i][c] + s[c]) / 2); });
    return {
      type: "scatter3d", mode: "markers", name: name, hoverinfo: "name+text",
      text: legs.map((i) => "leg " + (i + 1)),
      x: pts.map((p) => p[0]), y: pts.map((p) => p[1]), z: pts.map((p) => p[2]),
      marker: { symbol: symbol, color: colour, size: 7, line: { color: "black", width: 1 } },
    };
  }

  // the traces of run r at frame k: base, legs coloured by state.colour, table, marks
  function sceneTraces(r, k) {
    const run = runs[r];
    const frames = run.frames;
    const base = frames.base;
    const scale = data.colour[state.colour];
    const values = frames[state.colour][k];
    const x = [], y = [], z = [], c = [], text = [];
    const tableJoints = [];
    for (let i = 0; i < run.n_legs; i++) {
      const s = joint(frames, k, i);
      tableJoints.push(s);
      x.push(base[i][0], s[0], null);
      y.push(base[i][1], s[1], null);
      z.push(base[i][2], s[2], null);
      c.push(values[i], values[i], values[i]);
      const label = "leg " + (i + 1) + ": " + values[i].toPrecision(3);
      text.push(label, label, label);
    }
    const legs = {
      type: "scatter3d", mode: "lines", name: "legs", x: x, y: y, z: z, text: text, hoverinfo: "text", showlegend: false,
      line: {
        width: 9, color: c, cmin: -scale.max, cmax: scale.max, showscale: r === runs.length - 1,
        colorscale: [[0, "#2166ac"], [0.5, "#b8b8b8"], [1, "#b2182b"]],
        colorbar: { title: { text: scale.title, side: "right" }, thickness: 12, len: 0.6 },
      },
    };
    return [
      plate(base, data.base_order, "#999999", "base"),
      legs,
      plate(tableJoints, data.table_order, "#6b8fb3", "table"),
      marks(frames, frames.end_stop[k], k, base, "in end stop", "x", "black"),
      marks(frames, frames.saturated[k], k, base, "valve saturated", "diamond", "#fd8d3c"),
    ];
  }

  function legList(legs) {
    return legs.length ? "leg" + (legs.length > 1 ? "s " : " ") + legs.map((i) => i + 1).join(", ") : "none";
  }

  function drawScene(r) {
    const d = drawing[r];
    if (d.busy) { d.again = true; return; }
    d.busy = true;
    const div = sceneDivs[r];
    Plotly.react(div, sceneTraces(r, state.frame[r]), div.layout, config).then(() => {
      d.busy = false;
      if (d.again) { d.again = false; drawScene(r); }
    });
  }

  function showFrame(r, force) {
    const frames = runs[r].frames;
    const k = frameAt(frames.t, state.t);
    if (k === state.frame[r] && !force) return;
    state.frame[r] = k;
    drawScene(r);
    const tk = frames.t[k];
    document.getElementById("status-" + r).textContent =
      "t = " + tk.toFixed(3) + " s · in end stop: " + legList(frames.end_stop[k]) + " · valve saturated: " + legList(frames.saturated[k]);
    placeCursor(r, tk);
  }

  // the time cursor: a line over the plots, placed by the first subplot's drag area and the
  // shown time range (a plotly shape would redraw every line of the plots at each move)
  function placeCursor(r, t) {
    const line = cursors[r];
    line.dataset.t = String(t);
    const areas = plotDivs[r].querySelectorAll(".draglayer .nsewdrag");
    const first = areas[0];
    const last = areas[areas.length - 1];
    const range = plotDivs[r].layout.xaxis.range;
    const x0 = parseFloat(first.getAttribute("x"));
    const width = parseFloat(first.getAttribute("width"));
    const at = (t - range[0]) / (range[1] - range[0]);
    line.style.display = at >= 0 && at <= 1 ? "block" : "none";
    line.style.transform = "translateX(" + (x0 + at * width - 1) + "px)";  // composited: the plots are not repainted
    line.style.top = first.getAttribute("y") + "px";
    line.style.height = (parseFloat(last.getAttribute("y")) + parseFloat(last.getAttribute("height")) - parseFloat(first.getAttribute("y"))) + "px";
  }

  function setTime(t, force) {
    state.t = Math.min(Math.max(t, 0), data.t_end);
    slider.value = String(state.t);
    readout.textContent = "t = " + state.t.toFixed(3) + " s";
    for (let r = 0; r < runs.length; r++) showFrame(r, force);
  }

  function tick(now) {
    if (!state.playing) return;
    const dt = state.last === null ? 0 : (now - state.last) / 1000;
    state.last = now;
    const t = state.t + dt * state.speed;
    setTime(t, false);
    if (t >= data.t_end) { pause(); return; }
    requestAnimationFrame(tick);
  }

  function play() {
    if (state.playing) return;
    if (state.t >= data.t_end) setTime(0, false);
    state.playing = true;
    state.last = null;
    playButton.textContent = "\u23f8 pause";
    requestAnimationFrame(tick);
  }

  function pause() {
    state.playing = false;
    playButton.textContent = "\u25b6 play";
  }

  // turning one 3-D view turns all: one camera
  let syncing = false;
  function syncCamera(from, camera) {
    if (syncing) return;
    syncing = true;
    Promise.all(sceneDivs.filter((d) => d !== from).map((d) => Plotly.relayout(d, { "scene.camera": camera }))).then(() => { syncing = false; });
  }

  runs.forEach((run, r) => {
    const layout = JSON.parse(JSON.stringify(data.scene));
    Plotly.newPlot(sceneDivs[r], sceneTraces(r, 0), layout, config);
    state.frame[r] = 0;
    sceneDivs[r].on("plotly_relayout", (event) => { if (event["scene.camera"]) syncCamera(sceneDivs[r], event["scene.camera"]); });
    Plotly.newPlot(plotDivs[r], run.plots.data, run.plots.layout, config);
    plotDivs[r].on("plotly_click", (event) => { if (event.points.length) { pause(); setTime(event.points[0].x, false); } });
    plotDivs[r].on("plotly_relayout", () => placeCursor(r, framesOf(r).t[state.frame[r]]));
  });
  setTime(0, true);

  slider.addEventListener("input", () => { pause(); setTime(parseFloat(slider.value), false); });
  playButton.addEventListener("click", () => { if (state.playing) pause(); else play(); });
  speedSelect.addEventListener("change", () => { state.speed = parseFloat(speedSelect.value); });
  colourSelect.addEventListener("change", () => { state.colour = colourSelect.value; setTime(state.t, true); });

  // for scripts and tests: the clock, and whether a 3-D view is still drawing
  window.servohexReport = { state: state, setTime: setTime, play: play, pause: pause, busy: () => drawing.some((d) => d.busy) };
})();
