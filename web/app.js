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

// ---- API helpers: the token travels as a header, or as ?token= where a
// header cannot be set (EventSource, <img>).
function token() { return $("token").value.trim(); }
function authHeaders(extra = {}) {
  const t = token();
  return t ? { ...extra, Authorization: "Bearer " + t } : extra;
}
function withToken(url) {
  const t = token();
  return t ? url + (url.includes("?") ? "&" : "?") + "token=" + encodeURIComponent(t) : url;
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

// ---- Jobs
function jobSpec(strategy) {
  const form = new FormData($("job-form"));
  const spec = { scene: state.scene };
  for (const key of ["width", "height", "spp", "seed", "tile", "priority"]) spec[key] = Number(form.get(key));
  spec.strategy = strategy || form.get("strategy");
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
$("compare").addEventListener("click", () => submit(["bsdf", "light", "mis"]));

function track(job) {
  state.jobs.set(job.id, job);
  if (!state.curves.has(job.id)) state.curves.set(job.id, []);
  renderRows();
  // Finished jobs too: the server replays their events, then closes the stream.
  if (state.streams.has(job.id)) return;
  const es = new EventSource(withToken(`${api}/jobs/${job.id}/events`));
  state.streams.set(job.id, es);
  es.addEventListener("progress", (e) => {
    const p = JSON.parse(e.data);
    state.curves.get(job.id).push({ t: p.elapsed_s, spp: p.samples_per_pixel, err: p.error_estimate });
    Object.assign(state.jobs.get(job.id), { state: "running", samples_done: p.samples_per_pixel,
      tiles_done: p.tiles_done, tiles_total: p.tiles_total, elapsed_s: p.elapsed_s });
    renderRows();
    drawChart();
  });
  es.addEventListener("preview", (e) => {
    const p = JSON.parse(e.data);
    state.pass.set(job.id, p.pass);
    if (state.shown.includes(job.id)) refreshPreview(job.id);
  });
  for (const end of ["done", "failed", "canceled"]) {
    es.addEventListener(end, async (e) => {
      es.close();
      state.streams.delete(job.id);
      const data = JSON.parse(e.data);
      Object.assign(state.jobs.get(job.id), { state: end, error: data.error || null,
        elapsed_s: data.elapsed_s !== undefined ? data.elapsed_s : state.jobs.get(job.id).elapsed_s });
      renderRows();
      if (state.shown.includes(job.id)) refreshPreview(job.id);
    });
  }
}

function renderRows() {
  const rows = $("job-rows");
  rows.textContent = "";
  for (const job of Array.from(state.jobs.values()).reverse()) {
    const tr = document.createElement("tr");
    tr.dataset.job = job.id;
    if (state.shown.includes(job.id)) tr.classList.add("selected");
    const cells = [job.id + " (" + job.strategy + ")", job.state + (job.error ? ": " + job.error : "")];
    for (const text of cells) { const td = document.createElement("td"); td.textContent = text; tr.appendChild(td); }
    const bar = document.createElement("progress");
    bar.max = job.tiles_total || 1;
    bar.value = job.tiles_done || 0;
    const td = document.createElement("td"); td.appendChild(bar); tr.appendChild(td);
    for (const text of [`${job.samples_done || 0}/${job.spp}`, (job.elapsed_s || 0).toFixed(1) + " s"]) {
      const c = document.createElement("td"); c.textContent = text; tr.appendChild(c);
    }
    const actions = document.createElement("td");
    if (!["done", "failed", "canceled"].includes(job.state)) {
      const b = document.createElement("button");
      b.textContent = "cancel";
      b.addEventListener("click", (e) => { e.stopPropagation(); cancel(job.id); });
      actions.appendChild(b);
    }
    tr.appendChild(actions);
    tr.addEventListener("click", () => show([job.id]));
    rows.appendChild(tr);
  }
}

async function cancel(id) {
  try { track(await call("DELETE", "/jobs/" + id)); } catch (e) { say("job-status", e.message, true); }
}
$("cancel").addEventListener("click", () => state.shown.forEach(cancel));

// ---- Viewer
function show(ids) {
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
  const ev = $("exposure").value;
  const pass = state.pass.get(id) || 0;
  img.src = withToken(`${api}/jobs/${id}/image.png?exposure=${ev}&pass=${pass}`);
  const job = state.jobs.get(id) || {};
  $("caption-" + id).textContent = `${job.strategy || ""} — ${job.samples_done || 0} spp, ${job.state || ""}`;
  img.dataset.pass = String(pass);
  if (state.shown[0] === id) {
    $("download-exr").href = withToken(`${api}/jobs/${id}/image.exr`);
    $("download-exr").download = id + ".exr";
    $("download-png").href = withToken(`${api}/jobs/${id}/image.png?exposure=${ev}`);
    $("download-png").download = id + ".png";
  }
}
$("exposure").addEventListener("input", () => {
  $("exposure-value").textContent = $("exposure").value;
  state.shown.forEach(refreshPreview);
});

// ---- Chart: log error estimate (solid) and log spp (dashed) against time.
function drawChart() {
  const c = $("chart"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const series = state.shown.map((id) => ({ id, pts: state.curves.get(id) || [], color: strategyColor[(state.jobs.get(id) || {}).strategy] || "#ccc" }));
  // The first pass has one sample per pixel: no variance estimate yet.
  for (const s of series) s.pts = s.pts.filter((p) => p.err > 0);
  const all = series.flatMap((s) => s.pts);
  if (!all.length) return;
  const pad = 36, w = c.width - 2 * pad, h = c.height - 2 * pad;
  const tMax = Math.max(...all.map((p) => p.t), 1e-3);
  const logs = all.flatMap((p) => [Math.log10(p.err), Math.log10(Math.max(p.spp, 1))]);
  const lo = Math.floor(Math.min(...logs)), hi = Math.ceil(Math.max(...logs)) || lo + 1;
  const x = (t) => pad + (t / tMax) * w, y = (v) => pad + h - ((v - lo) / (hi - lo || 1)) * h;
  g.strokeStyle = "#444"; g.fillStyle = "#888"; g.font = "11px sans-serif";
  g.strokeRect(pad, pad, w, h);
  for (let v = lo; v <= hi; ++v) { g.fillText("1e" + v, 2, y(v) + 4); }
  g.fillText(tMax.toFixed(2) + " s", pad + w - 30, pad + h + 14);
  for (const s of series) {
    for (const [key, dash] of [["err", []], ["spp", [4, 4]]]) {
      g.setLineDash(dash);
      g.strokeStyle = s.color;
      g.beginPath();
      s.pts.forEach((p, i) => {
        const v = Math.log10(key === "err" ? p.err : Math.max(p.spp, 1));
        i ? g.lineTo(x(p.t), y(v)) : g.moveTo(x(p.t), y(v));
      });
      g.stroke();
    }
  }
  g.setLineDash([]);
}

// ---- Start: remember the token, list existing jobs.
$("token").value = localStorage.getItem("tessera-token") || "";
$("token").addEventListener("change", () => { localStorage.setItem("tessera-token", token()); loadJobs(); });
async function loadJobs() {
  try {
    const { jobs } = await call("GET", "/jobs");
    jobs.forEach(track);
  } catch (e) {
    say("job-status", "cannot list jobs: " + e.message, true);
  }
}
loadJobs();
