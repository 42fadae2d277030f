// viabd's page: kernels, an interactive slice, jobs with live progress, health. Plain JavaScript
// against the HTTP/JSON API (docs/server.md); plots drawn by hand on canvas. No cookies: the
// token lives in this page's memory only and travels in the Authorization header.
"use strict";

const page = {
  token: "",
  view: null,       // the current view's stop function (timers, event sources)
  pending: null,    // a mutating call waiting for a token
};
// What the browser tests read (tests/web/browser_test.py): the slice's geometry and data.
window.viabPage = { slice: null, geometry: null, sliceRequests: 0 };

// --- helpers ---

const $ = (sel, root = document) => root.querySelector(sel);

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v;
    // Through the CSSOM: a style attribute would be inline style, which the CSP refuses.
    else if (k === "style") Object.assign(e.style, v);
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) {
    if (c !== null && c !== undefined) e.append(c instanceof Node ? c : String(c));
  }
  return e;
}

function fmt(x, digits = 4) {
  if (x === undefined || x === null || Number.isNaN(x)) return "–";
  x = Number(x);
  if (x === 0) return "0";
  const a = Math.abs(x);
  if (a >= 1e5 || a < 1e-3) return x.toExponential(digits - 1);
  return Number(x.toPrecision(digits)).toString();
}

function bytes(n) {
  n = Number(n);
  const u = ["B", "KiB", "MiB", "GiB", "TiB"];
  let i = 0;
  while (n >= 1024 && i < u.length - 1) { n /= 1024; i++; }
  return (i ? n.toFixed(1) : n) + " " + u[i];
}

function seconds(s) {
  s = Number(s);
  if (!(s >= 0)) return "–";
  if (s < 60) return s.toFixed(s < 10 ? 1 : 0) + " s";
  if (s < 3600) return Math.floor(s / 60) + " min " + Math.round(s % 60) + " s";
  return Math.floor(s / 3600) + " h " + Math.round((s % 3600) / 60) + " min";
}

function when(unix) {
  if (!unix) return "–";
  return new Date(unix * 1000).toLocaleString();
}

function percent(f) { return (100 * Number(f)).toFixed(1) + " %"; }

class ApiError extends Error {
  constructor(status, code, message) {
    super(message);
    this.status = status;
    this.code = code;
  }
}

async function api(method, path, body) {
  const headers = {};
  if (method === "POST") headers["Content-Type"] = "application/json";
  if (page.token) headers["Authorization"] = "Bearer " + page.token;
  let res;
  try {
    res = await fetch(path, {
      method, headers, credentials: "omit", cache: "no-store",
      body: method === "POST" ? JSON.stringify(body || {}) : undefined,
    });
  } catch (e) {
    throw new ApiError(0, 14, "the server cannot be reached (" + e.message + ")");
  }
  const text = await res.text();
  let json = null;
  try { json = text ? JSON.parse(text) : {}; } catch (e) { json = null; }
  if (!res.ok) {
    throw new ApiError(res.status, json ? json.code : 2,
                       json && json.message ? json.message : "HTTP " + res.status);
  }
  return json;
}

function notice(text, bad = true) {
  const n = $("#notice");
  n.hidden = !text;
  n.textContent = text || "";
  n.className = bad ? "error" : "";
}

// --- the token ---

function showTokenPanel(message, bad) {
  $("#token-panel").hidden = false;
  const m = $("#token-message");
  m.textContent = message || "";
  m.className = bad ? "bad" : "";
  $("#token-input").focus();
}

// Runs a call that needs the token; on UNAUTHENTICATED asks for it (or says it was wrong) and
// runs the call again once one is given.
async function mutating(call) {
  try {
    return await call();
  } catch (e) {
    if (e.code !== 16) throw e;
    page.pending = call;
    if (page.token) {
      showTokenPanel("Wrong token: the server refused it (" + e.message + ").", true);
    } else {
      showTokenPanel("This server needs a token for this (" + e.message + ").", false);
    }
    return undefined;
  }
}

function setupToken() {
  $("#token-button").addEventListener("click", () => showTokenPanel(
      page.token ? "A token is set." : "No token set: submit, cancel and delete may ask.", false));
  $("#token-cancel").addEventListener("click", () => { $("#token-panel").hidden = true; });
  const use = async () => {
    page.token = $("#token-input").value.trim();
    $("#token-button").textContent = page.token ? "Token ✓" : "Token";
    const call = page.pending;
    page.pending = null;
    if (!call) {
      $("#token-panel").hidden = true;
      return;
    }
    showTokenPanel("Trying…", false);
    try {
      const r = await mutating(call);
      if (r !== undefined) $("#token-panel").hidden = true;
    } catch (e) {
      $("#token-panel").hidden = true;
      notice(e.message);
    }
  };
  $("#token-save").addEventListener("click", use);
  $("#token-input").addEventListener("keydown", (ev) => { if (ev.key === "Enter") use(); });
}

// --- routing ---

function route() {
  if (page.view) page.view();
  page.view = null;
  notice("");
  const hash = location.hash || "#/";
  const main = $("#main");
  main.replaceChildren();
  let m;
  let view = "kernels";
  if ((m = hash.match(/^#\/kernel\/([^/]+)$/))) {
    view = "kernels";
    page.view = kernelView(main, decodeURIComponent(m[1]));
  } else if (hash === "#/jobs") {
    view = "jobs";
    page.view = jobsView(main);
  } else if (hash === "#/health") {
    view = "health";
    page.view = healthView(main);
  } else {
    page.view = kernelsView(main);
  }
  for (const a of document.querySelectorAll("header nav a")) {
    a.classList.toggle("active", a.dataset.view === view);
  }
}

// --- kernels ---

function kernelsView(main) {
  const body = el("tbody");
  const card = el("div", { class: "card" },
    el("table", { id: "kernels" },
      el("thead", {}, el("tr", {},
        el("th", {}, "name"), el("th", {}, "model"), el("th", {}, "grid"),
        el("th", {}, "algorithm / soundness"), el("th", { class: "num" }, "viable"),
        el("th", { class: "num" }, "file"), el("th", {}, "loaded"), el("th", {}, ""))),
      body));
  main.append(el("h1", {}, "Kernels"), card);
  let stopped = false;
  const load = async () => {
    let list;
    try {
      list = (await api("GET", "/v1/kernels")).kernels;
    } catch (e) {
      notice(e.message);
      return;
    }
    if (stopped) return;
    body.replaceChildren();
    if (!list.length) {
      body.append(el("tr", {}, el("td", { colspan: 8, class: "muted" },
        "No kernels yet: submit a solve under Jobs.")));
    }
    list.sort((a, b) => a.name.localeCompare(b.name));
    for (const k of list) {
      const del = el("button", { class: "danger", type: "button" }, "Delete");
      del.addEventListener("click", async () => {
        if (del.dataset.armed !== "1") {
          del.dataset.armed = "1";
          del.textContent = "Confirm delete";
          return;
        }
        del.disabled = true;
        try {
          const r = await mutating(async () => {
            const out = await api("DELETE", "/v1/kernels/" + encodeURIComponent(k.name));
            load();
            return out;
          });
          if (r === undefined) del.disabled = false;
        } catch (e) {
          notice(e.message);
          del.disabled = false;
        }
      });
      body.append(el("tr", { "data-kernel": k.name },
        el("td", {}, el("a", { href: "#/kernel/" + encodeURIComponent(k.name) }, k.name)),
        el("td", {}, k.model),
        el("td", {}, (k.shape || []).join(" × "), el("span", { class: "muted" },
          " (" + Number(k.nodes).toLocaleString() + " nodes)")),
        el("td", {}, k.algorithm + " / " + k.soundness),
        el("td", { class: "num" }, percent(k.kernelFraction)),
        el("td", { class: "num" }, bytes(k.fileBytes)),
        el("td", {}, when(k.loadedUnix), el("span", { class: "muted" },
          " in " + seconds(k.loadSeconds))),
        el("td", {}, del)));
    }
    document.body.dataset.kernels = list.map((k) => k.name).join(",");
  };
  load();
  const timer = setInterval(load, 5000);
  return () => { stopped = true; clearInterval(timer); };
}

// --- one kernel ---

function nodeValue(axis, i) {
  const periodic = axis.boundary === "PERIODIC";
  const n = axis.nodes;
  const h = (axis.upper - axis.lower) / (periodic ? n : Math.max(1, n - 1));
  return axis.lower + i * h;
}

function withUnit(v, unit) { return unit ? fmt(v) + " " + unit : fmt(v); }

function candidates(list) {
  return list.map((c) => el("tr", {},
    el("td", {}, c.name), el("td", {}, c.unit),
    el("td", {}, c.values.map((v) => fmt(v)).join(", "))));
}

// The slice's colours: green shades where V <= 0 (the kernel), grey-blue beyond; one line, the
// V = 0 contour, along the cell edges between the two (exact at every node).
function colourOf(v, vmin, vmax) {
  if (v <= 0) {
    const t = vmin < 0 ? Math.min(1, v / vmin) : 0;
    return [Math.round(190 - 160 * t), Math.round(232 - 107 * t), Math.round(190 - 150 * t)];
  }
  const t = vmax > 0 ? Math.min(1, v / vmax) : 0;
  return [Math.round(236 - 176 * t), Math.round(238 - 168 * t), Math.round(244 - 134 * t)];
}

function kernelView(main, name) {
  let stopped = false;
  const cleanups = [];
  main.append(el("h1", {}, "Kernel ", el("span", { id: "kernel-name" }, name)));
  const root = el("div");
  main.append(root);
  (async () => {
    let info;
    try {
      info = await api("GET", "/v1/kernels/" + encodeURIComponent(name));
    } catch (e) {
      root.append(el("p", { class: "error" }, e.message));
      return;
    }
    if (stopped) return;
    const st = info.stats || {};
    const left = el("div");
    const right = el("div");
    root.append(el("div", { class: "grid2" }, left, right));
    // Facts.
    right.append(el("div", { class: "card" }, el("h2", {}, info.title || info.name),
      el("dl", { class: "kv" },
        el("dt", {}, "model"), el("dd", {}, info.model),
        ...Object.entries(info.parameters || {}).flatMap(([k, v]) =>
          [el("dt", {}, "  " + k), el("dd", {}, fmt(v))]),
        el("dt", {}, "nodes"), el("dd", {}, Number(info.nodes).toLocaleString()),
        el("dt", {}, "algorithm"), el("dd", {}, st.algorithm + " (soundness " + st.soundness +
          (st.bounds ? ", bounds " + st.bounds : "") + ")"),
        el("dt", {}, "scheme"), el("dd", {}, st.scheme + ", " + st.timeStep),
        el("dt", {}, "viable fraction"), el("dd", {}, percent(st.kernelFraction) + " (" +
          Number(st.kernelNodes).toLocaleString() + " nodes)"),
        el("dt", {}, "iterations"), el("dd", {}, st.iterations + " (" + st.stopReason + ")"),
        el("dt", {}, "residual"), el("dd", {}, fmt(st.residual) + " (tolerance " +
          fmt(st.tolerance) + ")"),
        el("dt", {}, "δ"), el("dd", {}, fmt(st.deltaMinS) + " … " + fmt(st.deltaMaxS) + " s"),
        el("dt", {}, "solve"), el("dd", {}, seconds(st.wallSeconds) + " on " + st.threads +
          " threads"),
        el("dt", {}, "V range"), el("dd", {}, fmt(info.valueMin) + " … " + fmt(info.valueMax)),
        el("dt", {}, "file"), el("dd", {}, bytes(info.fileBytes) +
          (info.complete ? "" : " (incomplete)")))));
    right.append(el("div", { class: "card" }, el("h2", {}, "Axes"),
      el("table", {}, el("thead", {}, el("tr", {}, el("th", {}, "axis"), el("th", {}, "unit"),
        el("th", { class: "num" }, "lower"), el("th", { class: "num" }, "upper"),
        el("th", { class: "num" }, "nodes"), el("th", {}, "boundary"))),
      el("tbody", {}, info.axes.map((a) => el("tr", {}, el("td", {}, a.name),
        el("td", {}, a.unit), el("td", { class: "num" }, fmt(a.lower)),
        el("td", { class: "num" }, fmt(a.upper)), el("td", { class: "num" }, a.nodes),
        el("td", {}, a.boundary)))))));
    if (info.verification) right.append(verificationCard(info.verification));
    right.append(el("div", { class: "card" }, el("h2", {}, "Controls"),
      el("table", {}, el("tbody", {}, candidates(info.controls))),
      el("h2", {}, "Disturbances"),
      el("table", {}, el("tbody", {}, candidates(info.disturbances)))));
    const slice = slicePanel(left, info);
    rolloutPanel(left, info, slice);
  })();
  return () => { stopped = true; cleanups.forEach((f) => f && f()); };
}

// The closed-loop figures of `viabsolve verify` (docs/solver.md), when the file has them.
function verificationCard(v) {
  const pctOf = (n, d) => (Number(d) ? (100 * Number(n) / Number(d)).toFixed(1) + " %" : "–");
  return el("div", { class: "card", id: "verification" }, el("h2", {}, "Verification"),
    el("p", { class: "muted" }, v.samples + " viable and " + v.samples +
      " non-viable starts, " + fmt(v.horizonS) + " s, τ " + fmt(v.tauS) + " s, seed " + v.seed +
      (v.note ? " (" + v.note + ")" : "")),
    el("table", {}, el("thead", {}, el("tr", {}, el("th", {}, "policy"), el("th", {}, "wind"),
      el("th", { class: "num" }, "leaks"), el("th", { class: "num" }, "upper 95 %"),
      el("th", { class: "num" }, "first leak"), el("th", { class: "num" }, "driven out"))),
    el("tbody", {}, v.cases.map((c) => el("tr", {}, el("td", {}, c.policy), el("td", {}, c.wind),
      el("td", { class: "num" }, c.leaks + " / " + c.viableStarts),
      el("td", { class: "num" }, (100 * c.leakUpper95).toFixed(2) + " %"),
      el("td", { class: "num" }, Number(c.leaks) ? fmt(c.firstLeakS) + " s" : "–"),
      el("td", { class: "num" }, c.tightnessDrivenOut + " / " + c.nonviableStarts + " (" +
        pctOf(c.tightnessDrivenOut, c.nonviableStarts) + ")"))))));
}

function slicePanel(root, info) {
  const axes = info.axes;
  const st = info.stats || {};
  const view = {
    x: 0, y: Math.min(1, axes.length - 1),
    // The node index of every axis (the two plotted ones' are ignored).
    at: axes.map((a) => Math.floor((a.nodes - 1) / 2)),
    slice: null, inFlight: false, again: false, cursor: null,
  };
  const card = el("div", { class: "card" });
  root.append(card);
  const pick = (id, sel) => {
    const s = el("select", { id }, axes.map((a, i) => el("option", { value: i }, a.name)));
    s.value = sel;
    return s;
  };
  const xs = pick("slice-x", view.x);
  const ys = pick("slice-y", view.y);
  const tauInput = el("input", { id: "tau", type: "number", step: "any", min: "0",
    value: st.deltaMaxS > 0 ? Number(st.deltaMaxS.toPrecision(3)) : 0.01, style: { width: "6em" } });
  card.append(el("h2", {}, "Slice"),
    el("div", { class: "controls" },
      el("label", {}, "x axis ", xs), el("label", {}, "y axis ", ys),
      el("label", { title: "eq. (12)/(13)'s step for u*, v* at the cursor" }, "τ ", tauInput,
        " s")));
  const sliders = el("div", { id: "sliders" });
  card.append(sliders);
  const canvas = el("canvas", { id: "slice", width: 640, height: 520 });
  card.append(el("div", { class: "plotwrap" }, canvas));
  card.append(el("div", { class: "legend" },
    el("span", {}, el("span", { class: "swatch", style: { background: "rgb(30,125,40)" } }), " V ≤ 0 (viable)"),
    el("span", {}, el("span", { class: "swatch", style: { background: "rgb(60,70,110)" } }), " V > 0"),
    el("span", {}, "— V = 0"), el("span", { id: "slice-status", class: "muted" }, "")));
  const readout = el("dl", { class: "kv", id: "readout" });
  card.append(el("h2", {}, "At the cursor"), readout);
  readout.append(el("dt", {}, "state"), el("dd", { class: "muted" }, "move over the slice"));

  const buildSliders = () => {
    sliders.replaceChildren();
    axes.forEach((a, j) => {
      if (j === view.x || j === view.y) return;
      const out = el("output", { id: "fixed-" + a.name });
      const input = el("input", { type: "range", min: 0, max: a.nodes - 1, step: 1,
        value: view.at[j], id: "slider-" + a.name, "data-axis": a.name });
      const show = () => { out.textContent = withUnit(nodeValue(a, view.at[j]), a.unit); };
      input.addEventListener("input", () => {
        view.at[j] = Number(input.value);
        show();
        requestSlice();
      });
      show();
      sliders.append(el("div", { class: "slider" }, el("label", { for: input.id }, a.name), input,
        out));
    });
  };
  const onAxes = () => {
    let x = Number(xs.value);
    let y = Number(ys.value);
    if (x === y) {
      // Keep two different axes: the other select moves away.
      y = (x + 1) % axes.length;
      ys.value = y;
    }
    view.x = x;
    view.y = y;
    buildSliders();
    requestSlice();
  };
  xs.addEventListener("change", onAxes);
  ys.addEventListener("change", onAxes);

  // One slice request in flight at a time; a slider moved meanwhile asks again when it returns,
  // with the newest position, so a fast drag never queues stale requests.
  async function requestSlice() {
    if (view.inFlight) {
      view.again = true;
      return;
    }
    view.inFlight = true;
    const at = {};
    axes.forEach((a, j) => {
      if (j !== view.x && j !== view.y) at[a.name] = nodeValue(a, view.at[j]);
    });
    const started = performance.now();
    try {
      window.viabPage.sliceRequests++;
      const s = await api("POST", "/v1/kernels/" + encodeURIComponent(info.name) + ":slice",
                          { xAxis: axes[view.x].name, yAxis: axes[view.y].name, at });
      view.slice = s;
      draw();
      // The fixed values the server used (nodes), shown beside their sliders.
      axes.forEach((a, j) => {
        const o = document.getElementById("fixed-" + a.name);
        if (o && j !== view.x && j !== view.y) o.textContent = withUnit(s.fixed[j], a.unit);
      });
      $("#slice-status").textContent = s.x.length + " × " + s.y.length + " nodes in " +
        Math.round(performance.now() - started) + " ms";
    } catch (e) {
      $("#slice-status").textContent = "";
      notice(e.message);
    } finally {
      view.inFlight = false;
      if (view.again) {
        view.again = false;
        requestSlice();
      }
    }
  }

  const M = { left: 64, right: 16, top: 12, bottom: 44 };
  function draw() {
    const s = view.slice;
    if (!s) return;
    const ctx = canvas.getContext("2d");
    const W = canvas.width;
    const H = canvas.height;
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, W, H);
    const nx = s.x.length;
    const ny = s.y.length;
    const pw = W - M.left - M.right;
    const ph = H - M.top - M.bottom;
    const cw = pw / nx;
    const ch = ph / ny;
    let vmin = 0;
    let vmax = 0;
    for (const v of s.values) {
      if (v < vmin) vmin = v;
      if (v > vmax) vmax = v;
    }
    // Cells: node (ix, iy) fills [left + ix cw, +cw) x [top + (ny - 1 - iy) ch, +ch). One
    // colour per node, then rows of pixels copied from it (no allocation per pixel).
    const img = ctx.createImageData(Math.round(pw), Math.round(ph));
    const iw = img.width;
    const ih = img.height;
    const colours = new Uint8Array(3 * nx * ny);
    for (let k = 0; k < nx * ny; k++) colours.set(colourOf(s.values[k], vmin, vmax), 3 * k);
    const column = new Int32Array(iw);
    for (let px = 0; px < iw; px++) column[px] = Math.min(nx - 1, Math.floor(px / (iw / nx)));
    const data = img.data;
    for (let py = 0; py < ih; py++) {
      const iy = ny - 1 - Math.min(ny - 1, Math.floor(py / (ih / ny)));
      const row = iy * nx;
      let o = 4 * py * iw;
      for (let px = 0; px < iw; px++, o += 4) {
        const c = 3 * (row + column[px]);
        data[o] = colours[c];
        data[o + 1] = colours[c + 1];
        data[o + 2] = colours[c + 2];
        data[o + 3] = 255;
      }
    }
    ctx.putImageData(img, M.left, M.top);
    // The V = 0 contour: the edges between a viable cell and a non-viable one.
    ctx.strokeStyle = "#111";
    ctx.lineWidth = Math.max(1, Math.min(2, Math.min(cw, ch) / 4));
    ctx.beginPath();
    const sx = iw / nx;
    const sy = ih / ny;
    for (let iy = 0; iy < ny; iy++) {
      for (let ix = 0; ix < nx; ix++) {
        const inside = s.values[iy * nx + ix] <= 0;
        const x0 = M.left + ix * sx;
        const y0 = M.top + (ny - 1 - iy) * sy;
        if (ix + 1 < nx && (s.values[iy * nx + ix + 1] <= 0) !== inside) {
          ctx.moveTo(x0 + sx, y0);
          ctx.lineTo(x0 + sx, y0 + sy);
        }
        if (iy + 1 < ny && (s.values[(iy + 1) * nx + ix] <= 0) !== inside) {
          ctx.moveTo(x0, y0);
          ctx.lineTo(x0 + sx, y0);
        }
      }
    }
    ctx.stroke();
    // Axes, ticks at the ends and the middle, with units.
    ctx.strokeStyle = "#555";
    ctx.lineWidth = 1;
    ctx.strokeRect(M.left - 0.5, M.top - 0.5, iw + 1, ih + 1);
    ctx.fillStyle = "#222";
    ctx.font = "12px system-ui, DejaVu Sans, sans-serif";
    const ax = axes[view.x];
    const ay = axes[view.y];
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (const i of [0, Math.floor((nx - 1) / 2), nx - 1]) {
      ctx.fillText(fmt(s.x[i]), M.left + (i + 0.5) * sx, M.top + ih + 4);
    }
    ctx.fillText(ax.name + (ax.unit ? " [" + ax.unit + "]" : ""), M.left + iw / 2, M.top + ih + 22);
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (const i of [0, Math.floor((ny - 1) / 2), ny - 1]) {
      ctx.fillText(fmt(s.y[i]), M.left - 6, M.top + (ny - 1 - i + 0.5) * sy);
    }
    ctx.save();
    ctx.translate(14, M.top + ih / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = "center";
    ctx.fillText(ay.name + (ay.unit ? " [" + ay.unit + "]" : ""), 0, 0);
    ctx.restore();
    if (view.cursor) {
      const [ix, iy] = view.cursor;
      ctx.strokeStyle = "#d81b60";
      ctx.lineWidth = 1.5;
      ctx.strokeRect(M.left + ix * sx, M.top + (ny - 1 - iy) * sy, sx, sy);
    }
    window.viabPage.slice = s;
    window.viabPage.geometry = { left: M.left, top: M.top, cellWidth: sx, cellHeight: sy, nx, ny };
    canvas.dataset.drawn = String(Number(canvas.dataset.drawn || 0) + 1);
  }

  // The cursor: the node under it, its V from the slice, u* and v* from the server.
  let feedbackBusy = false;
  let feedbackNext = null;
  async function feedbackAt(state) {
    if (feedbackBusy) {
      feedbackNext = state;
      return;
    }
    feedbackBusy = true;
    try {
      const tau = Number(tauInput.value);
      const r = await api("POST", "/v1/kernels/" + encodeURIComponent(info.name) + ":feedback",
                          { queries: [{ state: { x: state }, tau }] });
      const res = r.results[0];
      const u = $("#readout-u");
      const v = $("#readout-v");
      if (u) u.textContent = res.u.map((x, i) => info.controls[i].name + " = " +
        withUnit(x, info.controls[i].unit)).join(", ");
      if (v) v.textContent = res.v.map((x, i) => info.disturbances[i].name + " = " +
        withUnit(x, info.disturbances[i].unit)).join(", ");
    } catch (e) {
      const u = $("#readout-u");
      if (u) u.textContent = e.message;
    } finally {
      feedbackBusy = false;
      if (feedbackNext) {
        const n = feedbackNext;
        feedbackNext = null;
        feedbackAt(n);
      }
    }
  }
  const nodeUnder = (ev) => {
    const s = view.slice;
    const g = window.viabPage.geometry;
    if (!s || !g) return null;
    const r = canvas.getBoundingClientRect();
    const px = (ev.clientX - r.left) * (canvas.width / r.width) - g.left;
    const py = (ev.clientY - r.top) * (canvas.height / r.height) - g.top;
    const ix = Math.floor(px / g.cellWidth);
    const iy = g.ny - 1 - Math.floor(py / g.cellHeight);
    if (ix < 0 || iy < 0 || ix >= g.nx || iy >= g.ny) return null;
    return [ix, iy];
  };
  const stateAt = ([ix, iy]) => {
    const x = view.slice.fixed.slice();
    x[view.x] = view.slice.x[ix];
    x[view.y] = view.slice.y[iy];
    return x;
  };
  canvas.addEventListener("mousemove", (ev) => {
    const n = nodeUnder(ev);
    if (!n || (view.cursor && n[0] === view.cursor[0] && n[1] === view.cursor[1])) return;
    view.cursor = n;
    draw();
    const s = view.slice;
    const x = stateAt(n);
    const v = s.values[n[1] * s.x.length + n[0]];
    readout.replaceChildren(
      el("dt", {}, "state"), el("dd", {}, axes.map((a, j) => a.name + " = " +
        withUnit(x[j], a.unit)).join(", ")),
      el("dt", {}, "V"), el("dd", { id: "readout-value" }, fmt(v, 6) +
        (v <= 0 ? " (viable)" : " (not viable)")),
      el("dt", {}, "u*"), el("dd", { id: "readout-u" }, "…"),
      el("dt", {}, "v*"), el("dd", { id: "readout-v" }, "…"));
    feedbackAt(x);
  });
  canvas.addEventListener("click", (ev) => {
    const n = nodeUnder(ev);
    if (n && view.onPick) view.onPick(stateAt(n));
  });

  buildSliders();
  requestSlice();
  return view;
}

// --- rollout: the model flown from a state picked on the slice ---

// One time series on its own small canvas: the box [lower, upper] shaded when given, the curve,
// its name and unit, the ends of both axes.
function plotSeries(canvas, t, y, opts) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width;
  const H = canvas.height;
  const m = { left: 58, right: 8, top: 16, bottom: 16 };
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, W, H);
  let lo = Math.min(...y);
  let hi = Math.max(...y);
  if (opts.box) {
    lo = Math.min(lo, opts.box[0]);
    hi = Math.max(hi, opts.box[1]);
  }
  if (opts.zero) {
    lo = Math.min(lo, 0);
    hi = Math.max(hi, 0);
  }
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const pad = 0.06 * (hi - lo);
  lo -= pad;
  hi += pad;
  const T = t[t.length - 1] || 1;
  const X = (v) => m.left + (v / T) * (W - m.left - m.right);
  const Y = (v) => m.top + (1 - (v - lo) / (hi - lo)) * (H - m.top - m.bottom);
  if (opts.box) {
    ctx.fillStyle = "#e8f3e9";
    ctx.fillRect(m.left, Y(opts.box[1]), W - m.left - m.right, Y(opts.box[0]) - Y(opts.box[1]));
    ctx.strokeStyle = "#9ccc9f";
    ctx.strokeRect(m.left + 0.5, Y(opts.box[1]) + 0.5, W - m.left - m.right - 1,
                   Y(opts.box[0]) - Y(opts.box[1]));
  }
  if (opts.zero) {
    ctx.strokeStyle = "#999";
    ctx.setLineDash([4, 3]);
    ctx.beginPath();
    ctx.moveTo(m.left, Y(0));
    ctx.lineTo(W - m.right, Y(0));
    ctx.stroke();
    ctx.setLineDash([]);
  }
  ctx.strokeStyle = "#1f5fbf";
  ctx.lineWidth = 1.6;
  ctx.beginPath();
  for (let k = 0; k < t.length; k++) {
    const px = X(t[k]);
    const py = Y(y[k]);
    if (k === 0) {
      ctx.moveTo(px, py);
    } else if (opts.step) {
      ctx.lineTo(px, Y(y[k - 1]));
      ctx.lineTo(px, py);
    } else {
      ctx.lineTo(px, py);
    }
  }
  ctx.stroke();
  ctx.fillStyle = "#222";
  ctx.font = "11px system-ui, DejaVu Sans, sans-serif";
  ctx.textBaseline = "top";
  ctx.textAlign = "left";
  ctx.fillText(opts.label + (opts.unit ? " [" + opts.unit + "]" : ""), m.left + 4, 2);
  ctx.textAlign = "right";
  ctx.fillText(fmt(hi - pad, 3), m.left - 4, m.top - 6);
  ctx.textBaseline = "bottom";
  ctx.fillText(fmt(lo + pad, 3), m.left - 4, H - m.bottom + 6);
  ctx.fillText(fmt(T, 3) + " s", W - m.right, H);
  ctx.textAlign = "left";
  ctx.fillText("0", m.left, H);
  canvas.dataset.drawn = "1";
}

function rolloutPanel(root, info, slice) {
  const card = el("div", { class: "card", id: "rollout" });
  root.append(card);
  const policy = el("select", { id: "rollout-policy" },
    el("option", { value: "PLAIN" }, "plain (eqs. 12/13)"),
    el("option", { value: "LOOKAHEAD" }, "look-ahead (1 s)"),
    el("option", { value: "CERTIFIED" }, "certified (INNER kernels)"));
  const wind = el("select", { id: "rollout-wind" },
    el("option", { value: "WIND_ADVERSARY" }, "eq. (13)'s adversary"),
    el("option", { value: "WIND_HELD_VERTEX" }, "a held vertex"),
    el("option", { value: "WIND_RANDOM_VERTICES" }, "random vertices"),
    el("option", { value: "WIND_NONE" }, "none"));
  const vertex = el("input", { id: "rollout-vertex", type: "number", min: 0, step: 1, value: 0,
    style: { width: "5em" }, title: "vertex index, or the random generator's seed" });
  const horizon = el("input", { id: "rollout-horizon", type: "number", min: 0, step: "any",
    value: 10, style: { width: "5em" } });
  const fly = el("button", { id: "fly", class: "primary", type: "button", disabled: true }, "Fly");
  const status = el("div", { id: "rollout-status", class: "muted" },
    "Click a state on the slice to fly the model from it under the kernel's feedback.");
  const final = el("dl", { class: "kv", id: "rollout-final" });
  const plots = el("div", { id: "rollout-plots", class: "plots" });
  card.append(el("h2", {}, "Rollout"),
    el("div", { class: "controls" }, el("label", {}, "policy ", policy),
      el("label", {}, "wind ", wind), el("label", {}, "vertex / seed ", vertex),
      el("label", {}, "horizon ", horizon, " s"), fly),
    status, final, plots);
  let start = null;
  const run = async () => {
    if (!start) return;
    const w = wind.value;
    const req = {
      start: { x: start }, horizonS: Number(horizon.value),
      tauS: Number(document.getElementById("tau").value), wind: w,
      policy: policy.value === "LOOKAHEAD"
        ? { rule: "LOOKAHEAD", lookaheadS: 1, screenTolerance: 0.05, tieTolerance: 0.003 }
        : { rule: policy.value },
    };
    if (w === "WIND_HELD_VERTEX") req.vertex = String(Math.max(0, Math.floor(Number(vertex.value))));
    if (w === "WIND_RANDOM_VERTICES") req.seed = String(Math.max(0, Math.floor(Number(vertex.value))));
    window.viabPage.rolloutRequest = req;
    fly.disabled = true;
    status.textContent = "flying…";
    try {
      const r = await api("POST", "/v1/kernels/" + encodeURIComponent(info.name) + ":rollout", req);
      draw(r);
    } catch (e) {
      status.textContent = "";
      final.replaceChildren();
      plots.replaceChildren();
      notice(e.message);
    } finally {
      fly.disabled = false;
    }
  };
  function draw(r) {
    window.viabPage.rollout = r;
    const samples = r.samples;
    const t = samples.map((s) => s.timeS);
    const last = samples[samples.length - 1];
    status.textContent = samples.length - 1 + " decisions of " + fmt(r.tauS) + " s, " +
      (r.leftBox ? "left the box through " + r.exitAxis + " " + r.exitSide + " at " +
        fmt(r.exitTimeS) + " s" : "in the box for the whole " + fmt(r.horizonS) + " s");
    final.replaceChildren(
      el("dt", {}, "start"), el("dd", {}, samples[0].state.map((v, j) =>
        r.axes[j].name + " = " + withUnit(v, r.axes[j].unit)).join(", ")),
      el("dt", {}, "last state"), el("dd", { id: "rollout-last", "data-state": JSON.stringify(last.state) },
        last.state.map((v, j) => r.axes[j].name + " = " + withUnit(v, r.axes[j].unit)).join(", ") +
        " at " + fmt(last.timeS) + " s"),
      el("dt", {}, "V there"), el("dd", {}, fmt(last.value, 5)));
    plots.replaceChildren();
    const add = (y, opts, step) => {
      const c = el("canvas", { width: 440, height: 110, class: "series" });
      plots.append(c);
      plotSeries(c, step ? t.slice(0, y.length) : t, y, opts);
    };
    r.axes.forEach((a, j) => add(samples.map((s) => s.state[j]),
      { label: a.name, unit: a.unit, box: [a.lower, a.upper] }));
    // Commands and winds are held from one decision to the next: steps.
    const held = samples.filter((s) => s.command.length);
    r.controls.forEach((c, j) => add(held.map((s) => s.command[j]),
      { label: "command " + c.name, unit: c.unit, step: true }, true));
    r.disturbances.forEach((d, j) => add(held.map((s) => s.wind[j]),
      { label: "wind " + d.name, unit: d.unit, step: true }, true));
    add(samples.map((s) => s.value), { label: "V", unit: "", zero: true });
  }
  slice.onPick = (state) => {
    start = state;
    fly.disabled = false;
    run();
  };
  fly.addEventListener("click", run);
}

// --- jobs ---

const FINAL = new Set(["SUCCEEDED", "FAILED", "CANCELLED"]);

function jobsView(main) {
  let stopped = false;
  const sources = new Map();  // job id -> EventSource of its watch
  const rows = new Map();     // job id -> tr
  const body = el("tbody");
  const examples = el("select", { id: "example" }, el("option", { value: "" }, "— a shipped example —"));
  const text = el("textarea", { id: "spec", spellcheck: "false",
    placeholder: "a ProblemSpec as JSON (the format of examples/*.json)" });
  const nameInput = el("input", { id: "job-name", type: "text", placeholder: "kernel name (optional)" });
  const submit = el("button", { id: "submit", class: "primary", type: "button" }, "Submit");
  const error = el("div", { id: "submit-error", class: "error" });
  main.append(el("h1", {}, "Jobs"),
    el("div", { class: "card" }, el("table", { id: "jobs" }, el("thead", {}, el("tr", {},
      el("th", {}, "id"), el("th", {}, "kernel"), el("th", {}, "state"), el("th", {}, "progress"),
      el("th", { class: "num" }, "iteration"), el("th", { class: "num" }, "residual"),
      el("th", { class: "num" }, "viable"), el("th", { class: "num" }, "elapsed"),
      el("th", { class: "num" }, "ETA"), el("th", {}, ""))), body)),
    el("div", { class: "card" }, el("h2", {}, "Submit a solve"),
      el("div", { class: "controls" }, examples, nameInput, submit), text, error));

  api("GET", "/web/examples/index.json").then((names) => {
    for (const n of names) examples.append(el("option", { value: n }, n));
  }).catch((e) => notice(e.message));
  examples.addEventListener("change", async () => {
    if (!examples.value) return;
    const spec = await api("GET", "/web/examples/" + examples.value);
    text.value = JSON.stringify(spec, null, 2);
    nameInput.value = examples.value.replace(/\.json$/, "");
  });
  submit.addEventListener("click", async () => {
    error.textContent = "";
    let spec;
    try {
      spec = JSON.parse(text.value);
    } catch (e) {
      error.textContent = "spec: not JSON: " + e.message;
      return;
    }
    submit.disabled = true;
    try {
      const job = await mutating(() => api("POST", "/v1/jobs", { spec, name: nameInput.value.trim() }));
      if (job) {
        update(job);
        watch(job);
      }
    } catch (e) {
      error.textContent = e.message;
    } finally {
      submit.disabled = false;
    }
  });

  function update(j) {
    const p = j.progress || {};
    const done = j.state === "SUCCEEDED" ? 1 : Number(p.fractionDone);
    const pct = done >= 0 ? Math.round(100 * done) : null;
    const cancel = el("button", { class: "danger", type: "button" }, "Cancel");
    cancel.addEventListener("click", async () => {
      cancel.disabled = true;
      try {
        const r = await mutating(() => api("POST", "/v1/jobs/" + j.id + ":cancel"));
        if (r) update(r);
        else cancel.disabled = false;
      } catch (e) {
        notice(e.message);
        cancel.disabled = false;
      }
    });
    // A finished job's row and database entry (its kernel stays in the store).
    const remove = el("button", { class: "danger", type: "button", title: "delete the job (not its kernel)" }, "Delete");
    remove.addEventListener("click", async () => {
      remove.disabled = true;
      try {
        const r = await mutating(() => api("DELETE", "/v1/jobs/" + j.id));
        if (r) {
          rows.get(j.id)?.remove();
          rows.delete(j.id);
        } else {
          remove.disabled = false;
        }
      } catch (e) {
        notice(e.message);
        remove.disabled = false;
      }
    });
    const tr = el("tr", { "data-job": j.id, "data-state": j.state },
      el("td", {}, j.id),
      el("td", {}, j.state === "SUCCEEDED"
        ? el("a", { href: "#/kernel/" + encodeURIComponent(j.name) }, j.name) : j.name),
      el("td", { class: "state-" + j.state, title: j.error || "" }, j.state,
        j.error ? el("div", { class: "error" }, j.error) : null),
      el("td", {}, el("div", { class: "bar" }, el("div", { style: { width: (pct ?? 0) + "%" } })),
        el("span", { class: "pct" }, pct === null ? "–" : pct + " %")),
      el("td", { class: "num" }, p.iteration + (Number(p.maxIterations) ? " / " + p.maxIterations : "")),
      el("td", { class: "num" }, fmt(p.residual) + (p.tolerance ? " / " + fmt(p.tolerance) : "")),
      el("td", { class: "num" }, percent(p.kernelFraction || 0)),
      el("td", { class: "num" }, seconds(p.elapsedSeconds)),
      el("td", { class: "num" }, FINAL.has(j.state) ? "–" : seconds(p.etaSeconds)),
      el("td", {}, FINAL.has(j.state) ? remove : cancel));
    const old = rows.get(j.id);
    if (old) {
      old.replaceWith(tr);
    } else {
      body.prepend(tr);
    }
    rows.set(j.id, tr);
  }

  // Live progress: the job's watch as Server-Sent Events (no token needed), until it ends.
  function watch(j) {
    if (FINAL.has(j.state) || sources.has(j.id) || stopped) return;
    const es = new EventSource("/v1/jobs/" + j.id + ":watch");
    sources.set(j.id, es);
    es.addEventListener("job", (ev) => {
      const job = JSON.parse(ev.data);
      update(job);
      if (FINAL.has(job.state)) {
        es.close();
        sources.delete(j.id);
      }
    });
    es.addEventListener("error", (ev) => {
      if (ev.data) notice("job " + j.id + ": " + JSON.parse(ev.data).message);
      es.close();
      sources.delete(j.id);
    });
  }

  const load = async () => {
    try {
      // Every page of the list (ListJobs pages it; 100 jobs per page by default).
      const jobs = [];
      let token = "";
      for (let pages = 0; pages < 50; pages++) {
        const page = await api("GET", "/v1/jobs" + (token ? "?pageToken=" + encodeURIComponent(token) : ""));
        jobs.push(...page.jobs);
        token = page.nextPageToken;
        if (!token) break;
      }
      if (stopped) return;
      jobs.sort((a, b) => Number(a.id) - Number(b.id));
      for (const j of jobs) {
        if (!sources.has(j.id)) update(j);
        watch(j);
      }
    } catch (e) {
      notice(e.message);
    }
  };
  load();
  const timer = setInterval(load, 5000);
  return () => {
    stopped = true;
    clearInterval(timer);
    for (const es of sources.values()) es.close();
  };
}

// --- health and metrics ---

// Prometheus text into {name: [{labels, value}]}.
function parseMetrics(text) {
  const out = {};
  for (const line of text.split("\n")) {
    if (!line || line[0] === "#") continue;
    const m = line.match(/^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{([^}]*)\})?\s+(\S+)/);
    if (!m) continue;
    const labels = {};
    if (m[3]) {
      for (const p of m[3].matchAll(/([a-zA-Z_]+)="((?:[^"\\]|\\.)*)"/g)) labels[p[1]] = p[2];
    }
    (out[m[1]] = out[m[1]] || []).push({ labels, value: Number(m[4]) });
  }
  return out;
}

// A quantile from a cumulative histogram's buckets (the upper bound of the bucket reaching it).
function quantile(buckets, q) {
  buckets = buckets.filter((b) => b.labels.le !== undefined)
    .map((b) => ({ le: b.labels.le === "+Inf" ? Infinity : Number(b.labels.le), n: b.value }))
    .sort((a, b) => a.le - b.le);
  const total = buckets.length ? buckets[buckets.length - 1].n : 0;
  if (!total) return null;
  for (const b of buckets) if (b.n >= q * total) return b.le;
  return Infinity;
}

function healthView(main) {
  const tiles = el("div", { class: "tiles", id: "tiles" });
  const methods = el("tbody");
  main.append(el("h1", {}, "Health"), tiles,
    el("div", { class: "card" }, el("h2", {}, "Calls since start (both transports)"),
      el("table", {}, el("thead", {}, el("tr", {}, el("th", {}, "method"), el("th", {}, "code"),
        el("th", { class: "num" }, "calls"), el("th", { class: "num" }, "per second now"))),
      methods)));
  let last = null;
  const tile = (k, v, id) => el("div", { class: "tile" }, el("div", { class: "v", id }, v),
    el("div", { class: "k" }, k));
  const load = async () => {
    let health;
    let metrics;
    try {
      health = (await api("GET", "/v1/health")).status;
      const res = await fetch("/metrics", { cache: "no-store", credentials: "omit" });
      metrics = parseMetrics(await res.text());
    } catch (e) {
      notice(e.message);
      return;
    }
    const now = performance.now() / 1000;
    const calls = metrics.viabd_grpc_requests_total || [];
    const key = (s) => s.labels.method + " " + s.labels.code;
    const rate = {};
    let qps = null;
    if (last) {
      const dt = now - last.t;
      let queries = 0;
      for (const s of calls) {
        const before = last.calls.get(key(s)) || 0;
        rate[key(s)] = (s.value - before) / dt;
        if (["Value", "Feedback", "FeedbackStream", "GetSlice"].includes(s.labels.method)) {
          queries += s.value - before;
        }
      }
      qps = queries / dt;
    }
    last = { t: now, calls: new Map(calls.map((s) => [key(s), s.value])) };
    const hist = metrics.viabd_grpc_request_duration_seconds_bucket || [];
    const lat = (method, q) => {
      const v = quantile(hist.filter((b) => b.labels.method === method), q);
      return v === null ? "–" : v === Infinity ? "> 10 s" : "≤ " + fmt(v * 1000, 3) + " ms";
    };
    const g = (n) => (metrics[n] && metrics[n][0] ? metrics[n][0].value : 0);
    const jobs = (metrics.viabd_jobs || []).filter((s) => s.value > 0)
      .map((s) => s.value + " " + s.labels.state.toLowerCase()).join(", ") || "none";
    tiles.replaceChildren(
      tile("health", health, "health-status"),
      tile("kernels loaded", g("viabd_kernels_loaded")),
      tile("kernel files", bytes(g("viabd_kernel_bytes"))),
      tile("resident memory", bytes(g("viabd_resident_memory_bytes"))),
      tile("queries / s (Value, Feedback, slices)", qps === null ? "…" : fmt(qps, 3)),
      tile("Value latency p50 / p99", lat("Value", 0.5) + " / " + lat("Value", 0.99)),
      tile("Feedback latency p50 / p99", lat("Feedback", 0.5) + " / " + lat("Feedback", 0.99)),
      tile("jobs", jobs));
    methods.replaceChildren(...calls
      .sort((a, b) => b.value - a.value)
      .map((s) => el("tr", {}, el("td", {}, s.labels.method), el("td", {}, s.labels.code),
        el("td", { class: "num" }, s.value),
        el("td", { class: "num" }, rate[key(s)] === undefined ? "…" : fmt(rate[key(s)], 3)))));
  };
  load();
  const timer = setInterval(load, 2000);
  return () => clearInterval(timer);
}

// The header's dot: health every 5 s, on every view.
async function pollHealth() {
  const dot = $("#health-dot");
  try {
    const h = await api("GET", "/v1/health");
    dot.className = "dot " + (h.status === "SERVING" ? "ok" : "bad");
    dot.title = h.status;
  } catch (e) {
    dot.className = "dot bad";
    dot.title = e.message;
  }
}

setupToken();
window.addEventListener("hashchange", route);
route();
pollHealth();
setInterval(pollHealth, 5000);
