// pickseg review page: plain JS over the JSON API of `pickseg serve`; Plotly.js draws the plot.
// State lives in `S`; every change goes through `change()` so undo/redo and the views stay in step.
"use strict";

// one colour table with the PNGs: /static/style.js is generated from pickseg.plots.style
const labelColor = (label) => PICKSEG_STYLE.labelColor(label);
const CHANNEL_COLORS = Object.fromEntries(["p_1", "p_2", "p_3", "w_1", "w_2", "w_3"].map((c, i) => [c, PICKSEG_STYLE.CHANNELS[i % 3]]));
const GRAB_PX = 7; // how near (pixels) a press must be to a boundary to drag it
const PANEL_TOP = 0.80; // the two velocity panels fill the paper below this; strips sit above

const S = {
  info: null, list: [], rec: null,
  edit: null,      // {segments: [{label,start,end,confidence}], base: run key | null}
  compare: null,   // run key shown in the compare strip
  history: [], future: [], saved: null, cursor: null, drag: null,
  colors: {},      // label → colour for the labels on screen (kept apart, as in the PNGs)
};

const $ = (id) => document.getElementById(id);
const el = (tag, props = {}, ...kids) => {
  const node = Object.assign(document.createElement(tag), props);
  for (const k of kids) node.append(k);
  return node;
};

// ---------------------------------------------------------------- server calls and messages
async function api(path, body) {
  const opts = body === undefined ? {} : {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  };
  let res;
  try { res = await fetch(path, opts); } catch (e) { throw new Error(`server unreachable (${e.message})`); }
  let data = null;
  try { data = await res.json(); } catch (_) { /* not JSON: fall through */ }
  if (!res.ok) throw new Error((data && data.error) || `${res.status} ${res.statusText}`);
  return data;
}

function showError(err) {
  $("error-text").textContent = String(err && err.message ? err.message : err);
  $("error").hidden = false;
}
function clearError() { $("error").hidden = true; }
function notice(text) {
  const n = $("notice");
  n.textContent = text; n.hidden = false;
  clearTimeout(notice.timer);
  notice.timer = setTimeout(() => { n.hidden = true; }, 6000);
}
async function guarded(fn) {
  clearError();
  try { return await fn(); } catch (e) { showError(e); return undefined; }
}

// ---------------------------------------------------------------- recordings list
async function loadList() {
  S.list = (await api("/api/recordings")).recordings;
  renderList();
}

function statusBadges(r) {
  const out = [];
  if (r.truth) out.push(el("span", { className: "badge truth", textContent: "ground truth" }));
  if (r.corrected) out.push(el("span", { className: "badge corrected", textContent: "corrected" }));
  for (const m of r.methods) out.push(el("span", { className: "badge method", textContent: m }));
  if (!r.methods.length && !r.truth) out.push(el("span", { className: "badge none", textContent: "unsegmented" }));
  return out;
}

function renderList() {
  const ul = $("recordings"), q = $("filter").value.trim().toLowerCase();
  ul.replaceChildren();
  for (const r of S.list) {
    if (q && !r.path.toLowerCase().includes(q)) continue;
    const li = el("li", { title: r.path }, el("span", { className: "rec-name", textContent: r.path }), ...statusBadges(r));
    li.dataset.path = r.path;
    if (S.rec && S.rec.path === r.path) li.classList.add("active");
    li.addEventListener("click", () => guarded(() => openRecording(r.path)));
    ul.append(li);
  }
  if (!ul.children.length) ul.append(el("li", { className: "muted", textContent: S.list.length ? "no match" : "no recordings found" }));
}

// ---------------------------------------------------------------- one recording
async function openRecording(path) {
  if (isDirty() && !confirm("Discard the unsaved changes?")) return;
  const rec = await api(`/api/recording?path=${encodeURIComponent(path)}`);
  S.rec = rec; S.history = []; S.future = []; S.cursor = null; S.compare = null;
  const latest = rec.runs.length ? rec.runs[rec.runs.length - 1] : null;
  S.edit = latest ? fromRun(latest) : rec.truth ? { segments: copySegs(rec.truth.segments), base: null } : null;
  S.saved = snapshot();
  $("empty").hidden = true; $("view").hidden = false;
  $("rec-name").textContent = rec.path;
  if (rec.repairs.length) notice(`${rec.path}: repaired ${rec.repairs.join("; ")}`);
  const instruction = $("param-instruction");
  if (instruction) instruction.placeholder = instructionHint();  // in this recording's own names
  renderAll();
  renderList();
}

async function refreshRecording() {
  const rec = await api(`/api/recording?path=${encodeURIComponent(S.rec.path)}`);
  S.rec = rec;
  renderAll();
}

const copySegs = (segs) => segs.map((s) => ({ label: s.label, start: s.start, end: s.end, confidence: s.confidence ?? null }));
const fromRun = (run) => ({ segments: copySegs(run.segments), base: run.key });
const runByKey = (key) => S.rec.runs.find((r) => r.key === key) || null;
const snapshot = () => JSON.stringify(S.edit);
const isDirty = () => S.rec !== null && snapshot() !== S.saved;

function change(mutator) {
  // Record the state before `mutator` edits a copy of it, so Undo restores it exactly.
  const before = snapshot();
  const next = S.edit ? { segments: copySegs(S.edit.segments), base: S.edit.base } : { segments: [], base: null };
  if (mutator(next) === false) return;
  S.history.push(before); S.future = [];
  S.edit = next;
  renderAll();
}

function undo() {
  if (!S.history.length) return;
  S.future.push(snapshot()); S.edit = JSON.parse(S.history.pop()); renderAll();
}
function redo() {
  if (!S.future.length) return;
  S.history.push(snapshot()); S.edit = JSON.parse(S.future.pop()); renderAll();
}

const segText = (segs) => segs.map((s) => `${s.label} (Index ${s.start}\u2013${s.end})`).join(", ");

// ---------------------------------------------------------------- editing operations
function moveBoundary(i, index) {
  // Boundary i is the start of segment i+1; it stays strictly inside the two segments it divides.
  change((e) => {
    const a = e.segments[i], b = e.segments[i + 1];
    const idx = Math.min(Math.max(index, a.start + 1), b.end);
    if (idx === b.start) return false;
    a.end = idx - 1; b.start = idx; a.confidence = null; b.confidence = null;
  });
}

function relabel(i, label) {
  change((e) => { if (e.segments[i].label === label) return false; e.segments[i].label = label; e.segments[i].confidence = null; });
}

function split(i, at) {
  change((e) => {
    const s = e.segments[i];
    const idx = at ?? Math.floor((s.start + s.end + 1) / 2);
    if (idx <= s.start || idx > s.end) return false;
    e.segments.splice(i + 1, 0, { label: s.label, start: idx, end: s.end, confidence: null });
    s.end = idx - 1; s.confidence = null;
  });
}

function merge(i) {
  change((e) => {
    const a = e.segments[i], b = e.segments[i + 1];
    if (!b) return false;
    a.end = b.end; a.confidence = null;
    e.segments.splice(i + 1, 1);
  });
}

function splitAtCursor() {
  if (!S.edit) return showError("nothing to split: run a method or type the text form first");
  const at = S.cursor;
  const i = at === null ? 0 : S.edit.segments.findIndex((s) => at >= s.start && at <= s.end);
  if (at !== null && (i < 0 || at === S.edit.segments[i].start)) return showError("the cursor is already on a boundary");
  split(i, at);
}

async function applyText() {
  const text = $("text").value.trim();
  if (!text) {
    const [a, b] = ownNames() || ["twist", "pull"], last = S.rec.n_samples - 1, cut = Math.floor(last / 2);
    return showError(`type a segmentation, e.g. ${a} (Index 0–${cut}), ${b} (Index ${cut + 1}–${last})`);
  }
  const seg = await api("/api/parse", { path: S.rec.path, text });
  if (seg.notes && seg.notes.length) notice(`text repaired: ${seg.notes.join("; ")}`);
  change((e) => { e.segments = copySegs(seg.segments); });
}

async function save() {
  const res = await api("/api/save", {
    path: S.rec.path, base: S.edit.base,
    segments: S.edit.segments.map(({ label, start, end }) => ({ label, start, end })),
  });
  S.saved = snapshot();
  await loadList();
  await refreshRecording();
  notice(`saved ${res.sidecar} and feedback record #${res.feedback_id}: ${res.text}`);
}

// ---------------------------------------------------------------- methods
function renderMethods() {
  const sel = $("method");
  sel.replaceChildren(...Object.keys(S.info.methods).map((m) => el("option", { value: m, textContent: m })));
  sel.addEventListener("change", renderParams);
  renderParams();
}

// two of the recording's own primitives when its labels are not Table I's (for the examples shown)
function ownNames() {
  const own = ((S.rec && S.rec.labels) || []).filter((l) => l !== "none");
  const table1 = ["pull", "slide", "swing", "tilt", "twist"];
  if (!own.length || own.every((l) => table1.includes(l))) return null;
  return [own[0], own[1 % own.length]];
}

function instructionHint() {
  const own = ownNames();
  return own ? `e.g. ${own[0]}, then ${own[1]}` : "e.g. twist it, then pull it off";
}

function paramInputs(method, idPrefix) {
  const spec = S.info.methods[method], out = [];
  for (const [name, p] of Object.entries(spec)) {
    const id = `${idPrefix}-${name}`;
    const input = p.choices
      ? el("select", { id }, ...p.choices.map((c) => el("option", { value: c, textContent: c || "(default)", selected: c === p.default })))
      : el("input", { id, type: "text", value: p.default, placeholder: name === "instruction" ? instructionHint() : name });
    out.push(el("label", { htmlFor: id, textContent: `${name} ` }), input);
  }
  return out;
}

function readParams(method, idPrefix) {
  const params = {};
  for (const name of Object.keys(S.info.methods[method])) {
    const v = $(`${idPrefix}-${name}`).value.trim();
    if (v) params[name] = v;
  }
  return params;
}

function renderParams() { $("method-params").replaceChildren(...paramInputs($("method").value, "param")); }

async function runMethod(target) {
  const method = $("method").value, status = $("run-status");
  status.textContent = `running ${method}…`;
  try {
    const run = await api("/api/segment", { path: S.rec.path, method, params: readParams(method, "param") });
    S.rec.runs = S.rec.runs.filter((r) => r.key !== run.key).concat([run]);
    status.textContent = `${run.key}: ${run.segments.length} segments`;
    if (target === "edit") change((e) => { e.segments = copySegs(run.segments); e.base = run.key; });
    else { S.compare = run.key; renderAll(); }
    await loadList();
  } finally {
    if (status.textContent.startsWith("running")) status.textContent = "";
  }
}

// ---------------------------------------------------------------- rendering
function renderAll() {
  renderStatus(); renderPlot(); renderSegments(); renderRuns();
  $("undo").disabled = !S.history.length;
  $("redo").disabled = !S.future.length;
  $("save").disabled = !S.edit || !S.edit.segments.length;
  $("dirty").textContent = isDirty() ? "unsaved changes" : "";
  if (document.activeElement !== $("text")) $("text").value = S.edit ? segText(S.edit.segments) : "";
  $("cursor-info").textContent = S.cursor === null ? "cursor: none" : `cursor: index ${S.cursor} (${(S.cursor / S.rec.rate_hz).toFixed(2)} s)`;
}

function renderStatus() {
  const r = S.list.find((x) => x.path === S.rec.path);
  const parts = [`${S.rec.n_samples} samples at ${S.rec.rate_hz} Hz`];
  if (S.rec.truth) parts.push("has ground truth");
  if (r && r.corrected) parts.push("corrected");
  parts.push(S.rec.runs.length ? `segmented by ${S.rec.runs.map((x) => x.key).join(", ")}` : "not segmented this session");
  $("rec-status").textContent = parts.join(" · ");
}

const edgeTime = (index, rate) => (index - 0.5) / rate; // boundaries fall between samples

function bandShapes(segments, rate, y0, y1, opacity) {
  return segments.map((s) => ({
    type: "rect", xref: "x", yref: "paper", x0: edgeTime(s.start, rate), x1: edgeTime(s.end + 1, rate), y0, y1,
    fillcolor: S.colors[s.label] || labelColor(s.label), opacity, line: { width: 0 }, layer: "below",
  }));
}

function bandLabels(segments, rate, y, withConfidence) {
  return segments.map((s) => ({
    xref: "x", yref: "paper", x: (edgeTime(s.start, rate) + edgeTime(s.end + 1, rate)) / 2, y,
    text: withConfidence && s.confidence !== null && s.confidence !== undefined ? `${s.label} ${s.confidence.toFixed(2)}` : s.label,
    showarrow: false, font: { size: 11, color: "#111" }, yanchor: "middle",
  }));
}

function stripName(text, y) {
  return { xref: "paper", yref: "paper", x: 0, y, xanchor: "right", text: `${text} `, showarrow: false, font: { size: 11, color: "#555" } };
}

// the channels are divided by their supremum: the axis says by how much, in physical units
function scaleTitle(name, rec, key, unit) {
  const sup = rec.supremum && rec.supremum[key];
  return sup ? `${name} ÷ ${Number(sup).toPrecision(3)} ${unit}` : `${name} / sup`;
}

function screenColors() {
  const labels = [...(S.rec.labels || [])];
  if (S.rec.truth) labels.push(...S.rec.truth.segments.map((s) => s.label));
  for (const r of S.rec.runs || []) labels.push(...r.segments.map((s) => s.label));
  if (S.edit) labels.push(...S.edit.segments.map((s) => s.label));
  return PICKSEG_STYLE.labelColors(labels);
}

function renderPlot() {
  const rec = S.rec, rate = rec.rate_hz, t = rec.t;
  S.colors = screenColors();
  const traces = Object.entries(rec.channels).map(([name, y]) => ({
    x: t, y, name, type: "scatter", mode: "lines", yaxis: name.startsWith("p") ? "y" : "y2",
    line: { color: CHANNEL_COLORS[name], width: 1.6, dash: name.startsWith("w") ? "dot" : "solid" },
    hovertemplate: `${name} %{y:.3f}<extra></extra>`,
  }));
  const shapes = [], annotations = [];
  if (S.edit && S.edit.segments.length) {
    const segs = S.edit.segments;
    shapes.push(...bandShapes(segs, rate, 0, PANEL_TOP, 0.2));
    annotations.push(...bandLabels(segs, rate, PANEL_TOP - 0.03, true));
    S.boundaryShape0 = shapes.length;
    segs.slice(1).forEach((s) => shapes.push({
      type: "line", xref: "x", yref: "paper", x0: edgeTime(s.start, rate), x1: edgeTime(s.start, rate), y0: 0, y1: PANEL_TOP,
      line: { color: "#111", width: 2.5 },
    }));
  }
  const strips = [];
  if (rec.truth) strips.push(["truth", rec.truth.segments]);
  const cmp = S.compare && runByKey(S.compare);
  if (cmp) strips.push([`compare: ${cmp.key}`, cmp.segments]);
  strips.forEach(([name, segs], k) => {
    const y1 = 1 - k * 0.095, y0 = y1 - 0.08;
    shapes.push(...bandShapes(segs, rate, y0, y1, 0.55));
    annotations.push(...bandLabels(segs, rate, (y0 + y1) / 2, k > 0), stripName(name, (y0 + y1) / 2));
  });
  if (S.cursor !== null) {
    const x = S.cursor / rate;
    shapes.push({ type: "line", xref: "x", yref: "paper", x0: x, x1: x, y0: 0, y1: PANEL_TOP, line: { color: "#e11d48", width: 1, dash: "dash" } });
  }
  const layout = {
    margin: { l: 120, r: 20, t: 10, b: 70 },
    xaxis: { title: { text: "time (s)" }, anchor: "y2", range: [edgeTime(0, rate), edgeTime(rec.n_samples, rate)], zeroline: false },
    yaxis: { domain: [0.43, PANEL_TOP - 0.06], range: [-1.1, 1.1], title: { text: scaleTitle("linear", rec, "linear", "m/s") }, zeroline: true, fixedrange: true },
    yaxis2: { domain: [0, 0.39], range: [-1.1, 1.1], title: { text: scaleTitle("angular", rec, "angular", "rad/s") }, zeroline: true, fixedrange: true },
    shapes, annotations, hovermode: "x", dragmode: "zoom", showlegend: true,
    legend: { orientation: "h", x: 1, xanchor: "right", y: -0.09, yanchor: "top", font: { size: 11 } },
    plot_bgcolor: "#fff", paper_bgcolor: "#fff", uirevision: rec.path,
  };
  Plotly.react("plot", traces, layout, { displaylogo: false, responsive: true, doubleClick: "reset" })
    .then(installPlotEvents);
}

function renderSegments() {
  const body = $("segments").querySelector("tbody");
  body.replaceChildren();
  if (!S.edit) {
    body.append(el("tr", {}, el("td", { colSpan: 7, className: "muted", textContent: "No segmentation yet: run a method below or type the text form." })));
    return;
  }
  const rate = S.rec.rate_hz, segs = S.edit.segments;
  segs.forEach((s, i) => {
    const label = el("select", { "aria-label": `label of segment ${i + 1}` },
      ...S.rec.labels.map((l) => el("option", { value: l, textContent: l, selected: l === s.label })));
    label.className = "seg-label";
    label.addEventListener("change", () => relabel(i, label.value));
    const start = el("input", { type: "number", value: s.start, min: 0, max: S.rec.n_samples - 1, disabled: i === 0 });
    start.className = "seg-start";
    start.addEventListener("change", () => moveBoundary(i - 1, parseInt(start.value, 10)));
    const splitBtn = el("button", { type: "button", className: "small", textContent: "split", disabled: s.end === s.start });
    splitBtn.addEventListener("click", () => split(i));
    const mergeBtn = el("button", { type: "button", className: "small", textContent: "merge →", disabled: i === segs.length - 1 });
    mergeBtn.addEventListener("click", () => merge(i));
    const tr = el("tr", {},
      el("td", { textContent: String(i + 1) }),
      el("td", {}, el("span", { className: "swatch", style: `background:${S.colors[s.label] || labelColor(s.label)}` }), label),
      el("td", {}, start),
      el("td", { className: "seg-end", textContent: String(s.end) }),
      el("td", { textContent: `${(s.start / rate).toFixed(2)}–${(s.end / rate).toFixed(2)}` }),
      el("td", { className: "seg-conf", textContent: s.confidence === null || s.confidence === undefined ? "—" : s.confidence.toFixed(2) }),
      el("td", {}, splitBtn, " ", mergeBtn));
    body.append(tr);
  });
}

function renderRuns() {
  const body = $("runs").querySelector("tbody");
  body.replaceChildren();
  if (!S.rec.runs.length) {
    body.append(el("tr", {}, el("td", { colSpan: 3, className: "muted", textContent: "No method run on this recording yet." })));
    return;
  }
  for (const run of S.rec.runs) {
    const edit = el("button", { type: "button", className: "small", textContent: "edit" });
    edit.addEventListener("click", () => change((e) => { e.segments = copySegs(run.segments); e.base = run.key; }));
    const cmp = el("button", { type: "button", className: "small", textContent: S.compare === run.key ? "hide" : "compare" });
    cmp.addEventListener("click", () => { S.compare = S.compare === run.key ? null : run.key; renderAll(); });
    const tr = el("tr", {}, el("td", { textContent: run.key + (S.edit && S.edit.base === run.key ? " (editing)" : "") }),
      el("td", { className: "text", textContent: run.text }), el("td", {}, edit, " ", cmp));
    tr.dataset.key = run.key;
    body.append(tr);
  }
}

// ---------------------------------------------------------------- dragging boundaries on the plot
function plotGeometry(evt) {
  const gd = $("plot"), fl = gd._fullLayout;
  if (!fl || !fl.xaxis) return null;
  const box = gd.getBoundingClientRect(), xa = fl.xaxis, size = fl._size;
  const px = evt.clientX - box.left - xa._offset, py = evt.clientY - box.top;
  const inPanels = py >= size.t + (1 - PANEL_TOP) * size.h && py <= size.t + size.h && px >= 0 && px <= xa._length;
  return { xa, px, inPanels };
}

function boundaryNear(evt) {
  if (!S.edit || S.edit.segments.length < 2) return null;
  const g = plotGeometry(evt);
  if (!g || !g.inPanels) return null;
  let best = null, bestDist = GRAB_PX;
  S.edit.segments.slice(1).forEach((s, i) => {
    const d = Math.abs(g.xa.l2p(edgeTime(s.start, S.rec.rate_hz)) - g.px);
    if (d <= bestDist) { best = i; bestDist = d; }
  });
  return best;
}

function indexAt(evt) {
  const g = plotGeometry(evt);
  return Math.round(g.xa.p2l(g.px) * S.rec.rate_hz + 0.5);
}

function installDrag() {
  const gd = $("plot");
  const press = (evt) => {
    if (evt.button !== 0) return;
    const i = boundaryNear(evt);
    if (i === null) return;
    evt.stopPropagation(); evt.preventDefault(); // keep Plotly's zoom from starting
    S.drag = { i, index: S.edit.segments[i + 1].start };
    gd.classList.add("dragging");
  };
  gd.addEventListener("mousedown", press, true);
  gd.addEventListener("pointerdown", (evt) => { if (boundaryNear(evt) !== null) evt.stopPropagation(); }, true);
  window.addEventListener("mousemove", (evt) => {
    if (!S.drag) {
      if (S.rec && !$("view").hidden) gd.classList.toggle("near-boundary", boundaryNear(evt) !== null);
      return;
    }
    const { i } = S.drag, segs = S.edit.segments;
    S.drag.index = Math.min(Math.max(indexAt(evt), segs[i].start + 1), segs[i + 1].end);
    const x = edgeTime(S.drag.index, S.rec.rate_hz), k = S.boundaryShape0 + i;
    Plotly.relayout(gd, { [`shapes[${k}].x0`]: x, [`shapes[${k}].x1`]: x });
  }, true);
  window.addEventListener("mouseup", () => {
    if (!S.drag) return;
    const { i, index } = S.drag;
    S.drag = null; gd.classList.remove("dragging");
    moveBoundary(i, index);
    renderAll();
  }, true);
}

function installPlotEvents() {
  // Plotly gives a div its .on() only once it holds a plot, so this runs after the first one.
  const gd = $("plot");
  if (S.plotEvents) return;
  S.plotEvents = true;
  gd.on("plotly_click", (ev) => {
    if (!ev.points || !ev.points.length) return;
    S.cursor = Math.max(0, Math.min(S.rec.n_samples - 1, Math.round(ev.points[0].x * S.rec.rate_hz)));
    renderAll();
  });
}

// ---------------------------------------------------------------- evaluation tab
function renderEvalMethods() {
  const box = $("eval-methods");
  box.replaceChildren();
  for (const m of Object.keys(S.info.methods)) {
    if (m === "guided") continue; // one sentence does not describe every test recording
    const cb = el("input", { type: "checkbox", id: `eval-${m}`, value: m, checked: m === "rules" });
    box.append(el("label", {}, cb, ` ${m}`), ...paramInputs(m, `evalparam-${m}`));
  }
}

function renderMarkdown(md) {
  // A small, safe renderer for the report: headings, pipe tables and paragraphs, text only.
  const out = [], lines = md.split("\n");
  const plain = (text) => text.replace(/\*\*/g, "").replace(/`/g, "");
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i];
    if (line.startsWith("```")) {
      const code = [];
      while (++i < lines.length && !lines[i].startsWith("```")) code.push(lines[i]);
      out.push(el("pre", { textContent: code.join("\n") }));
    } else if (line.startsWith("|")) {
      const rows = [];
      while (i < lines.length && lines[i].startsWith("|")) rows.push(lines[i++]);
      i--;
      const cells = (r) => r.replace(/^\||\|$/g, "").split("|").map((c) => c.trim());
      const body = rows.filter((r) => !/^\|[\s:|-]+\|$/.test(r));
      const table = el("table");
      body.forEach((r, k) => table.append(el("tr", {}, ...cells(r).map((c) => el(k === 0 ? "th" : "td", { textContent: plain(c) })))));
      out.push(table);
    } else if (/^#{1,6} /.test(line)) {
      out.push(el("h3", { textContent: plain(line.replace(/^#+ /, "")) }));
    } else if (line.trim() && !line.startsWith("![")) {
      out.push(el("p", { textContent: plain(line) }));
    }
  }
  return out;
}

async function runEvaluation() {
  const methods = Object.keys(S.info.methods).filter((m) => $(`eval-${m}`) && $(`eval-${m}`).checked)
    .map((m) => ({ method: m, params: readParams(m, `evalparam-${m}`) }));
  if (!methods.length) return showError("tick at least one method to evaluate");
  $("eval-status").textContent = `evaluating ${methods.map((m) => m.method).join(", ")}…`;
  $("run-eval").disabled = true;
  try {
    const res = await api("/api/evaluate", { methods });
    $("eval-report").replaceChildren(...renderMarkdown(res.report_md));
    const img = $("boxplot");
    if (res.boxplot_png) { img.src = res.boxplot_png; img.hidden = false; } else img.hidden = true;
    $("eval-status").textContent = `done: ${res.methods.join(", ")}`;
    if (res.failures.length) showError(`some recordings failed:\n${res.failures.join("\n")}`);
  } catch (e) {
    $("eval-status").textContent = "";
    throw e;
  } finally {
    $("run-eval").disabled = false;
  }
}

function showTab(name) {
  $("review-pane").hidden = name !== "review";
  $("eval-pane").hidden = name !== "eval";
  $("tab-review").classList.toggle("active", name === "review");
  $("tab-eval").classList.toggle("active", name === "eval");
  if (name === "review" && S.rec) Plotly.Plots.resize("plot");
}

// ---------------------------------------------------------------- wiring
async function init() {
  $("error-close").addEventListener("click", clearError);
  $("filter").addEventListener("input", renderList);
  $("undo").addEventListener("click", undo);
  $("redo").addEventListener("click", redo);
  $("split").addEventListener("click", splitAtCursor);
  $("apply-text").addEventListener("click", () => guarded(applyText));
  $("save").addEventListener("click", () => guarded(save));
  $("run-edit").addEventListener("click", () => guarded(() => runMethod("edit")));
  $("run-compare").addEventListener("click", () => guarded(() => runMethod("compare")));
  $("run-eval").addEventListener("click", () => guarded(runEvaluation));
  $("tab-review").addEventListener("click", () => showTab("review"));
  $("tab-eval").addEventListener("click", () => showTab("eval"));
  document.addEventListener("keydown", (e) => {
    if (!(e.ctrlKey || e.metaKey) || e.key.toLowerCase() !== "z" || !S.rec) return;
    if (["TEXTAREA", "INPUT"].includes(document.activeElement.tagName)) return;
    e.preventDefault();
    if (e.shiftKey) redo(); else undo();
  });
  window.addEventListener("beforeunload", (e) => { if (isDirty()) { e.preventDefault(); e.returnValue = ""; } });
  await guarded(async () => {
    S.info = await api("/api/info");
    $("root-name").textContent = S.info.root;
    renderMethods();
    renderEvalMethods();
    await loadList();
  });
  installDrag();
  document.body.dataset.ready = "1";
}

document.addEventListener("DOMContentLoaded", init);
