// Calibrate: upload belt cuts (the user labels the feed and each cut's speed, pre-filled
// from the names), choose training speeds, fit in the background, save (or force) the rock.
"use strict";
const C = {site: null, job: null, models: null};

// The choices of --selection and --appearance, the command's defaults pre-selected.
async function loadModels() {
  C.models = await api("GET", "/api/calibrate/models");
  for (const [id, choices, chosen] of [["selection", C.models.selections, C.models.default_selection],
                                       ["appearance", C.models.appearances, C.models.default_appearance]]) {
    document.getElementById(id).innerHTML = Object.keys(choices).map(k =>
      `<option value="${esc(k)}" ${k === chosen ? "selected" : ""}>${esc(k)}</option>`).join("");
  }
}

// The fitted table's rows: the selection model's parameters, the appearance's, then any
// other fitted one (beta2, beta3 of the cubic), each with the value the fit reports.
function paramRows(r) {
  const p = r.params, det = r.determination || {}, m = C.models;
  const own = m.selections[r.selection] || [];
  const app = r.appearance === "cubic" ? [] : (m.appearances[r.appearance] || []);
  const value = k => det[k] ? det[k].value : (p[k] !== undefined ? p[k] : (r.appearance_values || {})[k]);
  return [...new Set([...own, ...app, ...Object.keys(det)])].filter(k => typeof value(k) === "number")
    .map(k => ({name: k, value: value(k), unit: m.units[k] || "", det: det[k],
                held: (p.param_sources || {})[k] || "held"}));
}

// The roles of the picked files: a guess from their names, shown for the user to check.
async function guessRoles() {
  const box = document.getElementById("roles");
  box.innerHTML = "";
  const all = [...document.getElementById("files").files];
  if (!all.length || all.some(f => f.name.toLowerCase().endsWith(".toml"))) return;
  try {
    const g = await api("POST", "/api/calibrate/guess", {files: all.map(f => f.name)});
    const safe = g.files;  // the names as the upload stores them
    const rows = all.map((f, i) => {
      const n = safe[i], isFeed = n === g.feed, v = g.tip_speeds_m_s[n];
      return `<tr data-file="${esc(n)}"><td class="text">${esc(n)}</td>
        <td><input type="radio" name="feed-choice" class="feed-choice" value="${esc(n)}" ${isFeed ? "checked" : ""}></td>
        <td><input class="cut-speed" data-file="${esc(n)}" size="5" value="${v === null || v === undefined || isFeed ? "" : v}" ${isFeed ? "disabled" : ""}></td></tr>`;
    }).join("");
    box.innerHTML = `<p class="meta" id="roles-note">${g.feed ? `Guessed from the names: the feed is <b>${esc(g.feed)}</b>` :
      "<b>Which file is the feed?</b> No name says so"}; check the feed and every product's tip speed.</p>
      <table class="data" id="roles-table"><tr><th class="text">file</th><th>feed</th><th>tip speed (m/s)</th></tr>${rows}</table>`;
    for (const r of box.querySelectorAll("input.feed-choice")) r.addEventListener("change", () => {
      for (const s of box.querySelectorAll("input.cut-speed")) s.disabled = s.dataset.file === r.value;
    });
  } catch (e) { status(e.message, true); }
}

// A new site: the fit of the last one is no longer shown or saved.
function clearFit() {
  C.job = null;
  localStorage.removeItem("vsikit-calibrate-job");
  for (const id of ["fit-summary", "validation", "saved"]) document.getElementById(id).innerHTML = "";
  for (const id of ["psd-plot", "parity-plot"]) Plotly.purge(id);
  document.getElementById("save-btn").disabled = true;
  document.getElementById("save-refused").hidden = true;
  document.getElementById("fit-state").textContent = "";
  document.getElementById("fit-progress").style.width = "0";
}

async function upload() {
  const fd = new FormData();
  for (const f of document.getElementById("files").files) fd.append("files", f);
  fd.append("site_name", document.getElementById("site-name").value);
  fd.append("rock_type", document.getElementById("rock-type").value);
  fd.append("rotor_radius_m", document.getElementById("rotor-radius").value);
  const feed = document.querySelector("input.feed-choice:checked");
  if (document.querySelector("#roles-table")) {
    if (!feed) { status("say which file is the feed", true); return; }
    fd.append("feed", feed.value);
    const speeds = {};
    for (const s of document.querySelectorAll("input.cut-speed")) {
      if (s.dataset.file !== feed.value) speeds[s.dataset.file] = s.value.trim() === "" ? null : Number(s.value);
    }
    fd.append("tip_speeds_m_s", JSON.stringify(speeds));
  }
  try {
    const s = await api("POST", "/api/calibrate/upload", fd);
    C.site = s;
    clearFit();
    const cuts = s.cuts.map(c => `<tr><td>${c.tip_speed_m_s}</td><td class="text">${esc(c.product)}</td><td class="text">${esc(c.feed)}</td></tr>`).join("");
    const coarse = s.coarser_products.map(c => `<div class="err coarser">cut ${esc(c.label)}: product coarser than its feed at
      ${c.sieves_mm.map(v => fmt(v, 3)).join(", ")} mm (by up to ${fmt(c.max_shortfall_pct, 1)} %-points): check the feed and the speeds</div>`).join("");
    document.getElementById("site-info").innerHTML = `<p><b>${esc(s.name)}</b> (${esc(s.rock_type)},
      ${esc(s.feed_source)}${s.synthetic ? ", SYNTHETIC data" : ""}), rotor radius ${s.rotor_radius_m} m; stored as ${esc(s.site_file)}</p>
      <table class="data" id="site-cuts"><tr><th>m/s</th><th class="text">product</th><th class="text">feed</th></tr>${cuts}</table>${coarse}`;
    document.getElementById("force-fit-box").hidden = !s.coarser_products.length;
    document.getElementById("force-fit").checked = false;
    document.getElementById("train-speeds").innerHTML = "Train on: " + s.tip_speeds_m_s.map(v =>
      `<label><input type="checkbox" class="train" value="${v}" ${s.train_tip_speeds_m_s.includes(v) ? "checked" : ""}> ${v} m/s</label>`).join(" ");
    document.getElementById("fit-btn").disabled = false;
    document.getElementById("record-name").value = `${s.rock_type[0].toUpperCase() + s.rock_type.slice(1)}, ${s.name} (calibrated)`;
    status(`uploaded ${s.site_file}`);
  } catch (e) { status(e.message, true); }
}

function showResult(r) {
  const p = r.params;
  const interval = d => d ? `${d.interval_90[0].toPrecision(3)} – ${d.interval_90[1].toPrecision(3)}` : "–";
  const source = q => q.det ? `${esc(q.det.source)}${q.det.shrinkage == null ? "" : ` (${fmt(q.det.shrinkage, 2)})`}` : esc(q.held);
  const beta = r.appearance === "cubic" ?
    `<tr><td class="text">beta</td><td colspan="4">${p.beta.map(b => fmt(b, 3)).join(", ")}</td></tr>` : "";
  document.getElementById("fit-summary").innerHTML = `<h2>Fit of ${esc(r.site)}${r.synthetic ? " (SYNTHETIC data)" : ""}</h2>
    <p id="fit-models">selection <b>${esc(r.selection)}</b>, appearance <b>${esc(r.appearance)}</b></p>
    <table class="data" id="params-table"><tr><th class="text">parameter</th><th>value</th><th class="text">unit</th>
    <th>90 % interval</th><th class="text">from (posterior SD / prior SD)</th></tr>
    ${paramRows(r).map(q => `<tr><td class="text">${esc(q.name)}</td><td class="param" data-param="${esc(q.name)}">${q.value.toPrecision(4)}</td>
      <td class="text unit" data-param="${esc(q.name)}">${esc(q.unit)}</td><td>${interval(q.det)}</td>
      <td class="text source" data-param="${esc(q.name)}">${source(q)}</td></tr>`).join("")}${beta}</table>
    <p id="prior">${esc(r.prior === "none" ? "no prior (plain least squares)" : r.prior)}</p>
    <p>trained on ${r.train_tip_speeds_m_s.join(", ")} m/s; training RMS ${fmt(r.rms_total_pct, 3)} %-points;
    ${fmt(r.elapsed_s, 2)} s; energy: ${esc(r.energy_source)}. Saved, the rock keeps the fit's selection and
    progeny models and its parameter uncertainty: the VSI what-if page then shows 90 % prediction bands for it.</p>` +
    r.messages.map(m => `<div class="err">${esc(m)}</div>`).join("");
  const colors = ["#c0392b", "#2471a3", "#1e8449", "#af601a", "#7d3c98", "#17a589"];
  const traces = [];
  r.curves.forEach((c, i) => {
    const col = colors[i % colors.length];
    traces.push({x: c.sieves_mm, y: c.measured_pct, mode: "markers", name: `${c.label} measured (${c.role})`, marker: {color: col}});
    traces.push({x: c.sieves_mm, y: c.predicted_pct, mode: "lines", name: `${c.label} predicted`,
      line: {color: col, dash: c.role === "train" ? "solid" : "dash"}});
  });
  const layout = psdLayout("Measured and predicted products");
  layout.legend = {orientation: "h", x: 0, y: -0.25};
  layout.height = 500;
  Plotly.react("psd-plot", traces, layout);
  const px = [], py = [], txt = [];
  for (const v of r.validation) for (const k of ["P20", "P50", "P80"]) {
    px.push(v[`${k}_measured_mm`]); py.push(v[`${k}_predicted_mm`]); txt.push(`${k} ${v.tip_speed_m_s} m/s ${v.role}`);
  }
  const hi = Math.max(...px, ...py) * 1.1;
  Plotly.react("parity-plot", [{x: px, y: py, text: txt, mode: "markers", name: "Pxx", marker: {size: 9}},
    {x: [0, hi], y: [0, hi], mode: "lines", name: "parity", line: {color: "#888", dash: "dot"}}],
    {title: {text: "Parity: predicted vs measured Pxx (mm)", font: {size: 14}}, height: 420,
     xaxis: {title: {text: "measured (mm)"}, range: [0, hi]}, yaxis: {title: {text: "predicted (mm)"}, range: [0, hi]},
     margin: {l: 55, r: 15, t: 35, b: 45}});
  document.getElementById("validation").innerHTML = "<h2>Validation (held-out cuts are the check)</h2>" + tableHTML({
    columns: ["m/s", "role", "P20 meas", "P20 pred", "P50 meas", "P50 pred", "P80 meas", "P80 pred",
      "fines < 0.063 mm meas %", "fines pred %", "fines err %-pt", "RMS %-pt"],
    data: r.validation.map(v => [v.tip_speed_m_s, v.role, v.P20_measured_mm, v.P20_predicted_mm, v.P50_measured_mm,
      v.P50_predicted_mm, v.P80_measured_mm, v.P80_predicted_mm, v.filler_pct_meas, v.filler_pct_pred,
      v.filler_error_pct_pt, v.rms_pct])}, "validation-table", 3);
}

async function fit() {
  const speeds = [...document.querySelectorAll("input.train:checked")].map(c => Number(c.value));
  try {
    const job = await api("POST", "/api/calibrate/run", {site_file: C.site.site_file, train_tip_speeds_m_s: speeds,
      prior: document.getElementById("use-prior").checked, force: document.getElementById("force-fit").checked,
      selection: document.getElementById("selection").value, appearance: document.getElementById("appearance").value,
      record_name: document.getElementById("record-name").value || null});
    document.getElementById("save-refused").hidden = true;
    document.getElementById("saved").innerHTML = "";
    C.job = job.id;
    localStorage.setItem("vsikit-calibrate-job", job.id);
    await follow(job.id);
  } catch (e) { status(e.message, true); }
}

async function follow(id) {
  document.getElementById("fit-state").textContent = "running";
  const done = await pollJob(id, j => {
    document.getElementById("fit-progress").style.width = `${100 * j.fraction}%`;
    document.getElementById("fit-state").textContent = `${j.state} ${j.message}`;
  });
  if (done.state === "failed") { status(done.error, true); return; }
  C.job = id;
  showResult(done.result);
  document.getElementById("save-btn").disabled = false;
  status("fitted");
}

async function save(force) {
  try {
    const r = await api("POST", "/api/calibrate/save", {job_id: C.job, force: force === true,
      name: document.getElementById("record-name").value, replace: document.getElementById("replace").checked});
    document.getElementById("save-refused").hidden = true;
    document.getElementById("saved").innerHTML = `<p>saved as #${r.id} '${esc(r.name)}' in ${esc(r.db)}${r.flags.length ?
      `, flagged <span id="saved-flags">${esc(r.flags.join(", "))}</span>` : ""}</p>`;
    status(`saved #${r.id}`);
  } catch (e) {
    if (e.data && e.data.message && e.data.message.startsWith("not saved:")) {
      document.getElementById("save-refusal").textContent = e.data.message;
      document.getElementById("save-refused").hidden = false;
    }
    status(e.message, true);
  }
}

document.addEventListener("DOMContentLoaded", async () => {
  document.getElementById("upload-btn").addEventListener("click", upload);
  document.getElementById("fit-btn").addEventListener("click", fit);
  document.getElementById("save-btn").addEventListener("click", () => save(false));
  document.getElementById("force-save-btn").addEventListener("click", () => save(true));
  document.getElementById("files").addEventListener("change", guessRoles);
  try { await loadModels(); } catch (e) { status(e.message, true); return; }
  const last = localStorage.getItem("vsikit-calibrate-job");
  if (last) {  // a reload finds the job again
    try { await api("GET", `/api/jobs/${last}`); await follow(last); } catch (e) { localStorage.removeItem("vsikit-calibrate-job"); }
  }
});
