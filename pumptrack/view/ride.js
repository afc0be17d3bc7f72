// ride.html: the run of pumptrack.view.scene drawn with plotly.js (bundled in the page,
// gzip-compressed; the browser's DecompressionStream unpacks it: nothing is fetched).
"use strict";

async function loadPlotly() {
  const binary = atob(document.getElementById("plotly-gz").textContent.trim());
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  const code = await new Response(stream).text();
  const script = document.createElement("script");
  script.textContent = code;
  document.head.appendChild(script);
}

const SYMBOLS = { phi: "φ" };
const LINK = 2, BIKE = 3, RIDER = 4, FORCE = 5;  // indices of the moving traces

function fixed(v, digits) {
  return v.toFixed(digits);
}

// One colour per limit (pumptrack.rideable.limit_gaps); broken limits are drawn as crosses.
const LIMIT_COLOURS = {
  ground: "#1f77b4", grip: "#2ca02c", power: "#ff7f0e", push: "#9467bd", pull: "#8c564b",
};

// Markers on the bike's line where each limit binds (circles) and where it is broken
// (crosses), after the moving traces so that their indices stay fixed.
function limitTraces(D) {
  const traces = [];
  for (const limit of D.limits) {
    for (const [key, symbol, what] of [["binds", "circle", "binds"], ["beyond", "x", "broken"]]) {
      const at = limit[key];
      if (!at.length) continue;
      traces.push({
        type: "scatter3d", mode: "markers", name: `${limit.label}: ${what}`,
        x: at.map((k) => D.line[0][k]), y: at.map((k) => D.line[1][k]),
        z: at.map((k) => D.line[2][k]),
        marker: { color: LIMIT_COLOURS[limit.name] || "#444", size: key === "beyond" ? 5 : 4,
                  symbol, opacity: 0.9 },
        customdata: at.map((k) => D.t[k]),
        hovertemplate: `${limit.label} ${what}<br>t = %{customdata:.2f} s<extra></extra>`,
      });
    }
  }
  return traces;
}

// The rider's path in the colour of the link's phase (pumptrack.guide.phases): one trace per
// phase, each through the points of its phase and the point after (null elsewhere breaks it).
function phaseTraces(D) {
  const [x, y, z] = D.rider;
  return Object.entries(D.phaseColours).map(([phase, colour]) => {
    const on = D.phase.map((p, k) => p === phase || (k > 0 && D.phase[k - 1] === phase));
    const pick = (values) => values.map((v, k) => (on[k] ? v : null));
    return {
      type: "scatter3d", mode: "lines", name: `rider's path: ${phase}`, legendgroup: "phase",
      x: pick(x), y: pick(y), z: pick(z), line: { width: 4, color: colour },
      customdata: D.t, hovertemplate: `${phase}<br>t = %{customdata:.2f} s<extra></extra>`,
    };
  });
}

// The track's features (pumptrack.tracks.features) on the bike's line where the run passes
// them: one trace per kind.
const FEATURE_SYMBOLS = {
  crest: "diamond", trough: "diamond-open", "berm entry": "square-open", apex: "square",
  "berm exit": "cross",
};
function featureTraces(D) {
  return Object.keys(D.featureColours).flatMap((kind) => {
    const at = D.features.filter((f) => f.kind === kind);
    if (!at.length) return [];
    return [{
      type: "scatter3d", mode: "markers", name: kind, legendgroup: "features",
      x: at.map((f) => f.at[0]), y: at.map((f) => f.at[1]), z: at.map((f) => f.at[2]),
      marker: { color: D.featureColours[kind], size: 6, symbol: FEATURE_SYMBOLS[kind] },
      text: at.map((f) => `${f.label}<br>${f.m.toFixed(2)} m along the line` +
                          (f.lap ? ` (lap ${f.lap})` : "")),
      hovertemplate: "%{text}<extra></extra>",
    }];
  });
}

async function main() {
  const D = JSON.parse(document.getElementById("ride-data").textContent);
  const timings = { start: performance.now() };
  await loadPlotly();
  timings.plotly = performance.now();
  const n = D.t.length;
  const [bx, by, bz] = D.bike, [rx, ry, rz] = D.rider;
  const plot = document.getElementById("plot");
  const slider = document.getElementById("time");
  const readout = document.getElementById("readout");
  const playButton = document.getElementById("play");
  const scaleButton = document.getElementById("scale");
  const rate = document.getElementById("rate");
  slider.max = String(n - 1);
  const symbol = SYMBOLS[D.coordinate] || D.coordinate;

  const arrowAt = (k) => {
    const a = D.arrow[k];  // tip, head end 1, head end 2
    return {
      x: [bx[k], a[0], null, a[3], a[0], a[6]],
      y: [by[k], a[1], null, a[4], a[1], a[7]],
      z: [bz[k], a[2], null, a[5], a[2], a[8]],
    };
  };
  const moving = (k) => {
    const f = arrowAt(k);
    return {
      x: [[bx[k], rx[k]], [bx[k]], [rx[k]], f.x],
      y: [[by[k], ry[k]], [by[k]], [ry[k]], f.y],
      z: [[bz[k], rz[k]], [bz[k]], [rz[k]], f.z],
      "line.color": [D.phaseColours[D.phase[k]], "#222", "#222",
                     D.normal[k] < 0 ? "#d62728" : "#e6550d"],
    };
  };
  const still = (k) => {
    const m = moving(k);
    return [
      { x: m.x[0], y: m.y[0], z: m.z[0], mode: "lines", hoverinfo: "skip",
        line: { color: m["line.color"][0], width: 7 }, name: "link (colour: its phase)" },
      { x: m.x[1], y: m.y[1], z: m.z[1], mode: "markers", name: "bike",
        marker: { color: "#222", size: 7, symbol: "square" }, hoverinfo: "skip" },
      { x: m.x[2], y: m.y[2], z: m.z[2], mode: "markers", name: "rider",
        marker: { color: "#b2182b", size: 8, opacity: 0.85 }, hoverinfo: "skip" },
      { x: m.x[3], y: m.y[3], z: m.z[3], mode: "lines", hoverinfo: "skip",
        name: `ground force on the bike (1 m = ${Math.round(D.newtonPerMetre)} N)`,
        line: { color: "#e6550d", width: 8 } },
    ].map((trace) => ({ type: "scatter3d", ...trace }));
  };
  const traces = [
    { type: "surface", x: D.surface.x, y: D.surface.y, z: D.surface.z, name: "track surface",
      showscale: false, colorscale: [[0, "#c9c9c9"], [1, "#c9c9c9"]], opacity: 0.9,
      hoverinfo: "skip", showlegend: true, lighting: { ambient: 0.8, diffuse: 0.4 } },
    { type: "scatter3d", mode: "lines", x: D.line[0], y: D.line[1], z: D.line[2],
      name: "bike's line", showlegend: false,  // a legend cannot draw a colour-scaled line
      line: { width: 6, color: D.speed, colorscale: "Viridis",
              colorbar: { title: { text: "bike's line:<br>speed [m/s]" }, len: 0.6,
                          thickness: 14 } },
      customdata: D.t, hovertemplate: "t = %{customdata:.2f} s<br>speed %{line.color:.2f} m/s" },
    ...(D.path ? [{ type: "scatter3d", mode: "lines", x: D.path[0], y: D.path[1], z: D.path[2],
                    name: "the track file's path (the line is free)", hoverinfo: "skip",
                    line: { color: "#444", width: 3, dash: "dash" } }] : []),
    ...still(0),
    ...phaseTraces(D),
    ...featureTraces(D),
    ...limitTraces(D),
  ];
  const [b0, b1, b2] = D.bounds;
  const horizontal = Math.max(b0[1] - b0[0], b1[1] - b1[0]);
  const aspect = (zScale) => ({
    x: (b0[1] - b0[0]) / horizontal,
    y: (b1[1] - b1[0]) / horizontal,
    z: (zScale * (b2[1] - b2[0])) / horizontal,
  });
  let zScale = D.zExaggeration;
  const layout = {
    margin: { l: 0, r: 0, t: 0, b: 0 },
    legend: { x: 0.01, y: 0.99, bgcolor: "rgba(255,255,255,0.8)" },
    uirevision: "keep",
    scene: {
      aspectmode: "manual",
      aspectratio: aspect(zScale),
      xaxis: { title: { text: "x [m]" }, range: b0 },
      yaxis: { title: { text: "y [m]" }, range: b1 },
      zaxis: { title: { text: "z [m]" }, range: b2 },
      camera: { eye: { x: 0.8, y: -1.1, z: 0.65 } },
    },
  };
  await Plotly.newPlot(plot, traces, layout, { displaylogo: false, responsive: true });
  timings.plotted = performance.now();

  // One redraw per call; playing calls it once per animation frame, so the page stays
  // responsive however long a frame takes to draw.
  let shown = -1;
  function show(k) {
    if (k === shown) return Promise.resolve();
    shown = k;
    slider.value = String(k);
    readout.textContent =
      `t = ${fixed(D.t[k], 2)} s   ${symbol} = ${fixed(D.s[k], 3)} ${D.unit}   ` +
      `speed = ${fixed(D.speed[k], 2)} m/s   l = ${fixed(D.l[k], 3)} m   ` +
      `N = ${Math.round(D.normal[k])} N${D.normal[k] < 0 ? " (lift-off)" : ""}   ` +
      `P_link = ${Math.round(D.power[k])} W   push = ${Math.round(D.push[k])} N   ` +
      `phase: ${D.phase[k]}`;
    return Plotly.restyle(plot, moving(k), [LINK, BIKE, RIDER, FORCE]);
  }

  let playing = false, startClock = 0, startTime = 0;
  const T = D.t[n - 1];
  const indexAt = (time) => Math.min(n - 1, Math.max(0, Math.round(time / D.h)));
  function frame(now) {
    if (!playing) return;
    let time = startTime + ((now - startClock) / 1000) * Number(rate.value);
    if (time > T) {  // loop
      startTime = 0;
      startClock = now;
      time = 0;
    }
    show(indexAt(time));
    requestAnimationFrame(frame);
  }
  function setPlaying(on) {
    playing = on;
    playButton.textContent = on ? "❚❚ pause" : "▶ play";
    if (on) {
      startTime = shown >= n - 1 ? 0 : D.t[Math.max(shown, 0)];
      startClock = performance.now();
      requestAnimationFrame(frame);
    }
  }
  playButton.addEventListener("click", () => setPlaying(!playing));
  slider.addEventListener("input", () => {
    setPlaying(false);
    show(Number(slider.value));
  });
  const scaleLabel = () =>
    zScale === 1 ? `heights ×${D.zExaggeration}` : "true scale";
  scaleButton.textContent = scaleLabel();
  scaleButton.hidden = D.zExaggeration === 1;
  const note = document.getElementById("note");
  const noteScale = () => {
    note.textContent = zScale === 1 ? "true scale" : `heights ×${D.zExaggeration}`;
  };
  scaleButton.addEventListener("click", () => {
    zScale = zScale === 1 ? D.zExaggeration : 1;
    scaleButton.textContent = scaleLabel();
    noteScale();
    Plotly.relayout(plot, { "scene.aspectratio": aspect(zScale) });
  });
  noteScale();
  await show(0);
  window.pumptrackViewer = { ready: true, frames: n, show, setPlaying, timings };
}

main().catch((err) => {
  document.getElementById("readout").textContent = `viewer error: ${err}`;
  throw err;
});
