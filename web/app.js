// Tessera's page: uploads, the job form, the job list, live previews over
// Server-Sent Events and a chart of the error estimate against time.
// No framework and no external URL: the page works offline.
"use strict";

const api = "/api/v1";
const state = {
  scene: null, probe: null,
  jobs: new Map(),        // id -> last status
  curves: new Map(),      // id -> [{t, spp, err}]
  streams: new Map(),     // id -> EventSource
  shown: [],              // job ids in the viewer (one, or three when comparing)
  pass: new Map(),        // id -> last preview pass (cache-busting key)
};
const $ = (id) => document.getElementById(id);
const strategyColor = { mis: "#7fb3ff", bsdf: "#ffb36b", light: "#8fe39a" };
const targetColor = "#f2f2f2";  // a job's target error on the chart

// ---- API helpers: a token typed in is exchanged once for the server's
// session cookie (HttpOnly, SameSite=Strict), which then goes with every
// request, EventSource and <img> included: no token in a URL or in storage.
function token() { return $("token").value.trim(); }
function authHeaders(extra = {}) {
  const t = token();
  return t ? { ...extra, Authorization: "Bearer " + t } : extra;
}
async function openSession() {
  try {
    const { scope } = await call("POST", "/session");
    $("token").value = "";
    $("token").placeholder = `(signed in: ${scope})`;
  } catch (e) {
    say("job-status", "the token was refused: " + e.message, true);
  }
}
async function call(method, path, body, headers = {}) {
  const res = await fetch(api + path, { method, body, headers: authHeaders(headers) });
  const text = await res.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch (e) { data = { error: { message: text } }; }
  if (!res.ok) throw new Error((data && data.error && data.error.message) || res.statusText);
  return data;
}
function say(id, message, isError = false) {
  const el = $(id);
  el.textContent = message;
  el.classList.toggle("error", isError);
}

// ---- Uploads
const sceneExt = /\.(glb|gltf)$/i, probeExt = /\.(hdr|exr|pfm)$/i;
async function upload(fileList) {
  const files = Array.from(fileList);
  const probes = files.filter((f) => probeExt.test(f.name));
  const sceneFiles = files.filter((f) => !probeExt.test(f.name));
  try {
    if (sceneFiles.some((f) => sceneExt.test(f.name))) {
      say("upload-status", "uploading scene…");
      let info;
      if (sceneFiles.length === 1) {
        const f = sceneFiles[0];
        info = await call("POST", "/scenes", f, { "Content-Type": /\.glb$/i.test(f.name) ? "model/gltf-binary" : "model/gltf+json" });
      } else {
        const form = new FormData();
        sceneFiles.forEach((f, i) => form.append("file" + i, f, f.name));
        info = await call("POST", "/scenes", form);
      }
      state.scene = info.id;
      $("scene-id").textContent = info.id.slice(0, 12);
      $("scene-info").textContent = `${info.triangles} triangles, ${info.emitters} emitters, ${info.cameras} camera(s)` +
        (info.warnings.length ? ` — ${info.warnings.length} warning(s): ${info.warnings.join("; ")}` : "");
    } else if (sceneFiles.length) {
      throw new Error("no .glb or .gltf among " + sceneFiles.map((f) => f.name).join(", "));
    }
    for (const f of probes) {
      say("upload-status", "uploading probe…");
      const info = await call("POST", "/probes", f, { "Content-Type": "application/octet-stream" });
      state.probe = info.id;
      $("probe-id").textContent = info.id.slice(0, 12);
      $("probe-info").textContent = `${info.width}×${info.height} ${info.mapping}`;
    }
    say("upload-status", "ready");
  } catch (e) {
    say("upload-status", "upload failed: " + e.message, true);
  }
}
$("files").addEventListener("change", (e) => upload(e.target.files));
const drop = $("drop");
drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
drop.addEventListener("dragleave", () => drop.classList.remove("over"));
drop.addEventListener("drop", (e) => { e.preventDefault(); drop.classList.remove("over"); upload(e.dataTransfer.files); });
// A real button (a label cannot take the keyboard focus) opens the file chooser.
$("choose-files").addEventListener("click", () => $("files").click());

// ---- Jobs
function jobSpec(strategy) {
  const form = new FormData($("job-form"));
  const spec = { scene: state.scene };
  for (const key of ["width", "height", "spp", "seed", "tile", "priority"]) spec[key] = Number(form.get(key));
  spec.strategy = strategy || form.get("strategy");
  // Empty: off. Sent as typed otherwise: the server says what is out of range (422).
  for (const key of ["target_error", "time_limit_s"]) {
    const v = String(form.get(key) || "").trim();
    if (v) spec[key] = Number(v);
  }
  if (state.probe) {
    spec.probe = state.probe;
    if (form.get("probe_mapping")) spec.probe_mapping = form.get("probe_mapping");
    spec.probe_rotation_deg = Number(form.get("probe_rotation_deg"));
    spec.probe_intensity = Number(form.get("probe_intensity"));
  }
  return spec;
}
async function submit(strategies) {
  if (!state.scene) { say("job-status", "upload a scene first", true); return; }
  try {
    const ids = [];
    for (const s of strategies) {
      const job = await call("POST", "/jobs", JSON.stringify(jobSpec(s)), { "Content-Type": "application/json" });
      ids.push(job.id);
      track(job);
    }
    say("job-status", "submitted " + ids.join(", "));
    show(ids);
  } catch (e) {
    say("job-status", "rejected: " + e.message, true);
  }
}
$("job-form").addEventListener("submit", (e) => { e.preventDefault(); submit([null]); });
// With a target error, the samples per pixel are the most a pixel gets.
const targetInput = document.querySelector("#job-form input[name=target_error]");
targetInput.addEventListener("input", () => {
  setText($("spp-label"), targetInput.value.trim() ? "Samples/pixel (cap)" : "Samples/pixel");
});
$("compare").addEventListener("click", () => submit(["bsdf", "light", "mis"]));

// The jobs table comes from polling GET /jobs; only the jobs in the viewer
// have an event stream. A stream per job would hold one of the browser's six
// connections to the server each: six unfinished jobs and every other
// request of the page (previews, cancel, the list) would wait.
const terminal = (job) => ["done", "failed", "canceled"].includes(job.state);
// Merges what is known of a job. An ended job stays ended: a list answer
// sent before it ended, or a stream replaying its history, says "running".
function merge(job) {
  const known = state.jobs.get(job.id);
  if (!known) state.jobs.set(job.id, { ...job });
  else if (!terminal(known) || terminal(job)) Object.assign(known, job);
}
function track(job) {
  merge(job);
  renderRows();
}

function stream(id) {
  if (state.streams.has(id)) return;
  // The server replays a job's events from its first, so the curve starts afresh.
  state.curves.set(id, []);
  const es = new EventSource(`${api}/jobs/${id}/events`);
  state.streams.set(id, es);
  // Refused (the server's stream limit, a token) or gone for good: try again
  // in a while if the job is still in view, rather than never.
  es.onerror = () => {
    if (es.readyState !== EventSource.CLOSED || state.streams.get(id) !== es) return;
    closeStream(id);
    setTimeout(() => { if (state.shown.includes(id) && !state.streams.has(id)) stream(id); }, 5000);
  };
  const job = () => state.jobs.get(id) || {};
  es.addEventListener("progress", (e) => {
    const p = JSON.parse(e.data);
    // error_estimate is null before the second pass: kept as null, never drawn.
    state.curves.get(id).push({ t: p.elapsed_s, spp: p.samples_per_pixel, err: p.error_estimate });
    track(known({ id, state: "running", samples_done: p.samples_per_pixel, tiles_done: p.tiles_done,
                  tiles_total: p.tiles_total, elapsed_s: p.elapsed_s, error_estimate: p.error_estimate,
                  eta_s: p.eta_s, samples_mean: p.samples_mean, tiles_active: p.tiles_active,
                  target_error: p.target_error }));
    drawChart();
  });
  es.addEventListener("preview", (e) => {
    const p = JSON.parse(e.data);
    state.pass.set(id, p.pass);
    if (state.shown.includes(id)) refreshPreview(id);
  });
  for (const end of ["done", "failed", "canceled"]) {
    es.addEventListener(end, (e) => {
      closeStream(id);
      const data = JSON.parse(e.data);
      track(known({ id, state: end, error: data.error || null, eta_s: null,
                    elapsed_s: data.elapsed_s !== undefined ? data.elapsed_s : job().elapsed_s,
                    stop_reason: data.stop_reason, error_estimate: data.error_estimate, samples_mean: data.samples_mean }));
      if (state.shown.includes(id)) refreshPreview(id);
    });
  }
}
// The fields an event carried (an older server's events lack the newer ones).
function known(fields) {
  return Object.fromEntries(Object.entries(fields).filter(([, v]) => v !== undefined));
}
function closeStream(id) {
  const es = state.streams.get(id);
  if (es) es.close();
  state.streams.delete(id);
}

// Rows are made once and then updated in place: a row rebuilt on every
// event would drop a click in progress and the keyboard focus.
const rowCells = new Map();  // id -> { tr, name, state, bar, spp, time, actions, cancel }
function rowFor(job) {
  let row = rowCells.get(job.id);
  if (row) return row;
  const tr = document.createElement("tr");
  tr.dataset.job = job.id;
  tr.tabIndex = 0;
  tr.title = "Enter or click: show this job";
  tr.addEventListener("click", () => show([job.id]));
  tr.addEventListener("keydown", (e) => {
    if (e.target === tr && (e.key === "Enter" || e.key === " ")) { e.preventDefault(); show([job.id]); }
  });
  // Each cell names its column, for the narrow layout's cards.
  const cell = (label) => {
    const td = tr.appendChild(document.createElement("td"));
    if (label) td.dataset.label = label;
    return td;
  };
  // In column order: a literal's fields are made left to right.
  row = { tr, name: cell(""), state: cell("State"), bar: cell("Progress").appendChild(document.createElement("progress")),
          spp: cell("spp"), time: cell("Time"), actions: cell(""), cancel: document.createElement("button") };
  row.cancel.textContent = "cancel";
  row.cancel.setAttribute("aria-label", "cancel job " + job.id);
  row.cancel.addEventListener("click", (e) => { e.stopPropagation(); cancel(job.id); });
  rowCells.set(job.id, row);
  return row;
}
function setText(el, text) { if (el.textContent !== text) el.textContent = text; }
function renderRows() {
  const body = $("job-rows");
  const jobs = Array.from(state.jobs.values()).reverse();  // newest first
  jobs.forEach((job, i) => {
    const row = rowFor(job);
    const shown = state.shown.includes(job.id);
    row.tr.classList.toggle("selected", shown);
    // The viewed rows, for a screen reader as for the eye.
    if (shown) row.tr.setAttribute("aria-current", "true");
    else row.tr.removeAttribute("aria-current");
    setText(row.name, job.id + " (" + job.strategy + ")");
    setText(row.state, job.state + (job.error ? ": " + job.error : ""));
    row.bar.max = job.tiles_total || 1;
    row.bar.value = job.tiles_done || 0;
    setText(row.spp, `${job.samples_done || 0}/${job.spp}`);
    setText(row.time, (job.elapsed_s || 0).toFixed(1) + " s");
    const wantCancel = !terminal(job);
    if (wantCancel !== row.cancel.isConnected) wantCancel ? row.actions.appendChild(row.cancel) : row.cancel.remove();
    if (body.children[i] !== row.tr) body.insertBefore(row.tr, body.children[i] || null);
  });
  renderStats();
}

// The viewer's figures for its (first) job: spp, elapsed time, samples per
// second and the last error estimate its event stream reported.
function renderStats() {
  const id = state.shown[0];
  const job = (id && state.jobs.get(id)) || null;
  const curve = (id && state.curves.get(id)) || [];
  const last = curve.length ? curve[curve.length - 1] : null;
  const done = job ? job.samples_done || 0 : 0, elapsed = job ? job.elapsed_s || 0 : 0;
  setText($("stat-spp"), job ? `${done} / ${job.spp}` : "–");
  setText($("stat-elapsed"), job ? elapsed.toFixed(2) + " s" : "–");
  const rate = job && elapsed > 0 && job.width ? job.width * job.height * done / elapsed : 0;
  setText($("stat-rate"), rate ? formatRate(rate) : "–");
  const err = last && last.err > 0 ? last.err : job && job.error_estimate > 0 ? job.error_estimate : 0;
  setText($("stat-error"), err ? err.toExponential(2) : "–");
  const ended = job && terminal(job);
  setText($("stat-mean"), job && job.samples_mean > 0 ? formatMean(job.samples_mean) : "–");
  const tiles = job && job.width && job.tile ? Math.ceil(job.width / job.tile) * Math.ceil(job.height / job.tile) : 0;
  setText($("stat-active"), job && typeof job.tiles_active === "number" && !ended
    ? job.tiles_active + (tiles ? ` of ${tiles}` : "") : "–");
  setText($("stat-eta"), job && !ended && typeof job.eta_s === "number" ? formatEta(job.eta_s) : "–");
  setText($("stat-stop"), job && job.state === "done" && job.stop_reason ? stopWords(job.stop_reason) : "–");
  // While it runs: the tiles and the time left; once ended: why it stopped.
  $("stat-active").parentElement.hidden = $("stat-eta").parentElement.hidden = Boolean(ended);
  $("stat-stop").parentElement.hidden = !ended;
}
// Why a job ended, in words (GET /jobs/{id} and the done event's stop_reason).
function stopWords(reason) {
  return { spp: "reached the spp cap", target_error: "reached the target error", time_limit: "time limit" }[reason] || reason;
}
function formatEta(s) {
  if (s < 1) return "less than 1 s left";
  if (s < 90) return `about ${Math.round(s)} s left`;
  if (s < 5400) return `about ${Math.round(s / 60)} min left`;
  return `about ${(s / 3600).toFixed(1)} h left`;
}
function formatMean(m) { return m >= 100 ? m.toFixed(0) : m.toFixed(1); }
function formatRate(r) {
  if (r >= 1e9) return (r / 1e9).toFixed(2) + " G";
  if (r >= 1e6) return (r / 1e6).toFixed(2) + " M";
  if (r >= 1e3) return (r / 1e3).toFixed(1) + " k";
  return r.toFixed(0);
}

async function cancel(id) {
  try { track(await call("DELETE", "/jobs/" + id)); } catch (e) { say("job-status", e.message, true); }
}
$("cancel").addEventListener("click", () => {
  const running = state.shown.filter((id) => !terminal(state.jobs.get(id) || {}));
  if (!running.length) say("job-status", state.shown.length ? "nothing to cancel: the job has ended" : "no job in the viewer");
  running.forEach(cancel);
});

// ---- Viewer
function show(ids) {
  for (const id of state.streams.keys()) if (!ids.includes(id)) closeStream(id);
  ids.forEach(stream);
  state.shown = ids;
  const box = $("previews");
  box.textContent = "";
  for (const id of ids) {
    const fig = document.createElement("figure");
    const img = document.createElement("img");
    img.id = "preview-" + id;
    img.alt = "preview of " + id;
    const cap = document.createElement("figcaption");
    cap.id = "caption-" + id;
    fig.append(img, cap);
    box.appendChild(fig);
    refreshPreview(id);
  }
  $("viewer-job").textContent = ids.join(", ");
  renderRows();
  drawChart();
}
function refreshPreview(id) {
  const img = $("preview-" + id);
  if (!img) return;
  img.onload = () => sizePreview(img);
  const ev = $("exposure").value;
  const pass = state.pass.get(id) || 0;
  const job = state.jobs.get(id) || {};
  const samples = $("show-samples").checked;
  // The spp in the URL too: with the job's stream down, the pass stays put
  // while the job list reports progress, and an unchanged URL loads nothing.
  // The heat map of samples per pixel, asked for again at each pass like the image.
  const key = `pass=${pass}&spp=${job.samples_done || 0}`;
  img.src = samples ? `${api}/jobs/${id}/samples.png?${key}` : `${api}/jobs/${id}/image.png?exposure=${ev}&${key}`;
  img.alt = (samples ? "samples per pixel of " : "preview of ") + id;
  const ended = job.state === "done" && job.stop_reason ? ` (${stopWords(job.stop_reason)})` : "";
  $("caption-" + id).textContent = `${job.strategy || ""} — ${job.samples_done || 0} spp, ${job.state || ""}${ended}` +
    (samples ? ` — samples per pixel: dark blue few, yellow ${job.spp || "the cap"} (log2)` : "");
  img.dataset.pass = String(pass);
  img.dataset.view = samples ? "samples" : "image";
  if (state.shown[0] === id) {
    $("download-exr").href = `${api}/jobs/${id}/image.exr`;
    $("download-exr").download = id + ".exr";
    $("download-png").href = `${api}/jobs/${id}/image.png?exposure=${ev}`;
    $("download-png").download = id + ".png";
  }
}
// Small renders are scaled up so that their longer side is at least 320 px,
// by the same factor both ways: a 3x200 image stays thin instead of being
// stretched to 320 px wide and 21000 tall.
function sizePreview(img) {
  const w = img.naturalWidth, h = img.naturalHeight;
  if (!w || !h) return;
  const scale = Math.max(1, 320 / Math.max(w, h));
  img.style.width = w * scale + "px";
}
$("show-samples").addEventListener("change", () => state.shown.forEach(refreshPreview));
$("exposure").addEventListener("input", () => {
  $("exposure-value").textContent = $("exposure").value;
  state.shown.forEach(refreshPreview);
});

// ---- Chart: the estimated relative error (solid, left log axis) and the
// samples per pixel (dashed, right log axis) against elapsed seconds, and a
// job's target error as a long-dashed level. The texts drawn are also kept in
// the canvas's data-labels, and each target line (its value and pixel row) in
// data-targets (for tests and tools).
function niceStep(range, count) {
  const raw = range / count, mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const n = raw / mag;
  return (n <= 1 ? 1 : n <= 2 ? 2 : n <= 5 ? 5 : 10) * mag;
}
function drawChart() {
  const c = $("chart"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const labels = [];
  const text = (s, x, y, align = "left", angle = 0) => {
    labels.push(s);
    g.save(); g.translate(x, y); g.rotate(angle); g.textAlign = align; g.fillText(s, 0, 0); g.restore();
  };
  const series = state.shown.map((id) => ({ id, pts: state.curves.get(id) || [], color: strategyColor[(state.jobs.get(id) || {}).strategy] || "#ccc" }));
  // The first pass has one sample per pixel: no variance estimate yet (null),
  // skipped rather than drawn as 0.
  for (const s of series) s.pts = s.pts.filter((p) => typeof p.err === "number" && p.err > 0);
  const all = series.flatMap((s) => s.pts);
  // The targets of the jobs shown, each once (a comparison's three jobs share theirs).
  const targets = [...new Set(state.shown.map((id) => (state.jobs.get(id) || {}).target_error).filter((v) => v > 0))];
  c.dataset.labels = "[]";
  c.dataset.targets = "[]";
  if (!all.length) return;
  const left = 64, right = 52, top = 12, bottom = 42;
  const w = c.width - left - right, h = c.height - top - bottom;
  const tMax = Math.max(...all.map((p) => p.t), 1e-3);
  const errLogs = all.map((p) => Math.log10(p.err)).concat(targets.map((v) => Math.log10(v)));
  const eLo = Math.floor(Math.min(...errLogs)), eHi = Math.max(Math.ceil(Math.max(...errLogs)), eLo + 1);
  const sHi = Math.max(1, Math.ceil(Math.log10(Math.max(...all.map((p) => Math.max(p.spp, 1))))));
  const x = (t) => left + (t / tMax) * w;
  const yErr = (v) => top + h - ((v - eLo) / (eHi - eLo)) * h;
  const ySpp = (v) => top + h - (v / sHi) * h;
  g.strokeStyle = "#444"; g.fillStyle = "#9aa0a8"; g.font = "11px sans-serif"; g.lineWidth = 1;
  g.strokeRect(left, top, w, h);
  // x: seconds
  const step = niceStep(tMax, 5);
  for (let t = 0; t <= tMax + 1e-9; t += step) {
    g.beginPath(); g.moveTo(x(t), top + h); g.lineTo(x(t), top + h + 4); g.stroke();
    text((step < 1 ? t.toFixed(Math.min(3, Math.ceil(-Math.log10(step)))) : t.toFixed(0)), x(t), top + h + 15, "center");
  }
  text("elapsed time (s)", left + w / 2, c.height - 6, "center");
  // left y: relative error, one label per decade
  for (let v = eLo; v <= eHi; ++v) {
    g.beginPath(); g.moveTo(left - 4, yErr(v)); g.lineTo(left, yErr(v)); g.stroke();
    text("1e" + v, left - 6, yErr(v) + 4, "right");
  }
  text("relative error (est.)", 12, top + h / 2, "center", -Math.PI / 2);
  // right y: samples per pixel, one label per decade
  for (let v = 0; v <= sHi; ++v) {
    g.beginPath(); g.moveTo(left + w, ySpp(v)); g.lineTo(left + w + 4, ySpp(v)); g.stroke();
    text(String(Math.pow(10, v)), left + w + 6, ySpp(v) + 4, "left");
  }
  text("samples per pixel", c.width - 8, top + h / 2, "center", Math.PI / 2);
  // The targets: a long-dashed level across the plot on a whole pixel row, labelled.
  const drawnTargets = [];
  for (const v of targets) {
    const row = Math.round(yErr(Math.log10(v)));
    g.strokeStyle = targetColor; g.lineWidth = 1; g.setLineDash([8, 4]);
    g.beginPath(); g.moveTo(left, row + 0.5); g.lineTo(left + w, row + 0.5); g.stroke();
    g.fillStyle = targetColor;
    text("target " + Number(v.toPrecision(3)).toExponential(), left + 6, row > top + 14 ? row - 4 : row + 13);
    g.fillStyle = "#9aa0a8";
    drawnTargets.push({ target: v, row });
  }
  g.setLineDash([]);
  g.lineWidth = 2;
  for (const s of series) {
    for (const [key, dash] of [["err", []], ["spp", [4, 4]]]) {
      g.setLineDash(dash);
      g.strokeStyle = s.color;
      g.beginPath();
      s.pts.forEach((p, i) => {
        const yy = key === "err" ? yErr(Math.log10(p.err)) : ySpp(Math.log10(Math.max(p.spp, 1)));
        i ? g.lineTo(x(p.t), yy) : g.moveTo(x(p.t), yy);
      });
      g.stroke();
    }
  }
  g.setLineDash([]);
  c.dataset.labels = JSON.stringify(labels);
  c.dataset.targets = JSON.stringify(drawnTargets);
}

// ---- Workers: GET /workers, every few seconds while the page is visible.
async function loadWorkers() {
  try {
    const answer = await call("GET", "/workers");
    setText($("queue-info"), `queue: ${answer.queue}` + (answer.queue_url ? ` (${answer.queue_url})` : "") +
            ` — ${answer.workers.filter((w) => w.alive).length} of ${answer.workers.length} alive`);
    const body = $("worker-rows");
    body.textContent = "";
    for (const w of answer.workers) {
      const tr = body.appendChild(document.createElement("tr"));
      tr.dataset.worker = w.id;
      for (const [v, cls] of [[`${w.id} (${w.host}, pid ${w.pid})`, ""], [w.alive ? `yes, ${w.seconds_since_heartbeat.toFixed(1)} s ago` : "no", ""],
                              [String(w.threads), ""], [String(w.tasks_done), ""], [w.busy_task || "idle", "task"]]) {
        const td = tr.appendChild(document.createElement("td"));
        td.textContent = v;
        if (cls) td.className = cls;
      }
    }
  } catch (e) {
    setText($("queue-info"), "cannot list workers: " + e.message);
  }
}
async function pollWorkers() {
  if (!document.hidden) await loadWorkers();
  setTimeout(pollWorkers, 3000);
}

// ---- Start: a token typed in opens a session (the cookie outlives the
// page); list the jobs now and every second and a half while the page is
// visible (the table's only source besides the viewer's streams).
localStorage.removeItem("tessera-token");  // kept there by pages before sessions
$("token").addEventListener("change", async () => { if (token()) await openSession(); loadJobs(); });
call("GET", "/session").then(({ scope, token_required }) => {
  if (token_required && scope !== "none") $("token").placeholder = `(signed in: ${scope})`;
}).catch(() => {});
let listFailure = "";  // the message shown while listing fails
let listsAsked = 0, listApplied = 0;
async function loadJobs() {
  const asked = ++listsAsked;
  try {
    const { jobs } = await call("GET", "/jobs");
    // A token change asks while a poll is out: an older answer that comes
    // last would step running jobs back.
    if (asked < listApplied) return;
    listApplied = asked;
    for (const job of jobs) {
      const before = (state.jobs.get(job.id) || {}).samples_done;
      merge(job);
      // A job in view whose stream is down still gets its newer image.
      if (state.shown.includes(job.id) && !state.streams.has(job.id) && job.samples_done !== before) refreshPreview(job.id);
    }
    renderRows();
    if (!state.shown.length && !wantedJob) showNewest(jobs);
    // Cleared only if nothing else (a submit's answer) has been said since.
    if (listFailure && $("job-status").textContent === listFailure) say("job-status", "");
    listFailure = "";
  } catch (e) {
    // Said once, not every poll: a status region is read out on each change.
    const message = "cannot list jobs: " + e.message;
    if (message !== listFailure) say("job-status", message, true);
    listFailure = message;
  }
}
// The next poll after the last one answered: a slow server never has a queue of them.
async function pollJobs() {
  if (!document.hidden) await loadJobs();
  setTimeout(pollJobs, 1500);
}
// Until the viewer shows something: the newest running job, else the newest one.
function showNewest(jobs) {
  const newest = (list) => list.length ? list[list.length - 1] : null;  // GET /jobs is oldest first
  const pick = newest(jobs.filter((j) => j.state === "running")) || newest(jobs);
  if (pick) show([pick.id]);
}
// /?job=ID opens that job (make demo prints such a URL).
let wantedJob = new URLSearchParams(location.search).get("job");
async function openWanted() {
  try {
    track(await call("GET", "/jobs/" + encodeURIComponent(wantedJob)));
    show([wantedJob]);
  } catch (e) {
    say("job-status", `cannot open job ${wantedJob}: ${e.message}`, true);
    wantedJob = null;  // the newest job instead, as without ?job=
  }
}
if (wantedJob) openWanted();
pollJobs();
pollWorkers();
