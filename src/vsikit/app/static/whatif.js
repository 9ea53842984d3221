// VSI what-if: every change of a control predicts again and redraws the product PSD.
"use strict";
const W = {rocks: [], spec: null, busy: false, again: false};

// The rock of the request: a database rock, or explicit values by the fields of
// `vsikit predict` (an empty box is sent as null, and the answer names the field).
function rockRequest() {
  const source = document.getElementById("rock-source").value;
  const num = id => { const v = parseFloat(document.getElementById(id).value); return isNaN(v) ? null : v; };
  if (source === "material") {
    const rock = W.rocks.find(r => String(r.id) === document.getElementById("rock").value);
    return {material: rock ? String(rock.id) : null};
  }
  const progeny = document.getElementById("progeny").value;
  if (source === "eq1") return {f_mat: num("f-mat"), e0_min: num("e0-min"), alpha: num("alpha"), progeny: progeny};
  return {e50_kj_kg: num("e50"), strength_sd: num("strength-sd"), strength_size_exp: num("strength-exp"),
          progeny: progeny};
}

function showRockSource() {
  const source = document.getElementById("rock-source").value;
  document.getElementById("rock-field").hidden = source !== "material";
  document.getElementById("eq1-values").hidden = source !== "eq1";
  document.getElementById("lognormal-values").hidden = source !== "lognormal";
  document.getElementById("progeny-field").hidden = source === "material";
}

function request() {
  const rate = parseFloat(document.getElementById("feed-rate").value);
  return {feed: document.getElementById("feed").value,
    rotor_radius_m: parseFloat(document.getElementById("radius").value),
    tip_speed_m_s: parseFloat(document.getElementById("tip-speed").value),
    ...rockRequest(),
    allow_energy_mismatch: document.getElementById("allow-mismatch").checked,
    feed_rate_tph: isNaN(rate) || rate <= 0 ? null : rate};
}

function envelopeTraces(spec, against) {
  if (!spec || !spec.envelope.length) return [];
  const env = spec.envelope.slice().sort((a, b) => a.sieve_mm - b.sieve_mm);
  const x = env.map(e => e.sieve_mm);
  return [{x: x, y: env.map(e => e.max_pct), mode: "lines+markers", name: `${spec.name}, on the ${against}`,
           line: {color: "#1b7f3b", dash: "dot"}},
          {x: x, y: env.map(e => e.min_pct), mode: "lines+markers", name: `${spec.name} min`, showlegend: false,
           line: {color: "#1b7f3b", dash: "dot"}, fill: "tonexty", fillcolor: "rgba(27,127,59,0.08)"}];
}

const STAT_IDS = ["p20", "p50", "p80", "p20-band", "p50-band", "p80-band", "kwh", "power", "rpm"];

// After an error nothing of the last prediction stays on the page: figures, curve, notes.
function clearResults() {
  for (const id of STAT_IDS) document.getElementById(id).textContent = id.endsWith("band") ? "" : "–";
  for (const row of ["fig-product", "fig-screened"]) showFigures(row, null);
  document.getElementById("band-note").textContent = "";
  document.getElementById("spec-note").textContent = "";
  const plot = document.getElementById("psd-plot");
  Plotly.purge(plot);
  plot.dataset.p80 = ""; plot.dataset.band = ""; plot.dataset.specAgainst = "";
}

function showFigures(rowId, f, tph) {
  const row = document.getElementById(rowId);
  const cells = {tph: tph, "sand-pct": f && f.sand_pct, "sand-tph": f && f.sand_tph,
                 "fines-pct": f && f.fines_pct, "fines-tph": f && f.fines_tph};
  for (const [cls, v] of Object.entries(cells)) row.querySelector(`.${cls}`).textContent = f ? fmt(v, 2) : "–";
}

function screenAperture() {
  const a = parseFloat(document.getElementById("screen").value);
  return isNaN(a) || a <= 0 ? null : a;
}

function kwhPerT(s) {
  const v = s.kwh_per_t_vsi_feed !== undefined ? s.kwh_per_t_vsi_feed : s.specific_energy_kWh_t;
  return v === undefined ? "–" : fmt(v, 3);
}

async function predict() {
  if (W.busy) { W.again = true; return; }
  W.busy = true;
  const req = request();
  document.getElementById("tip-speed-value").textContent = req.tip_speed_m_s;
  const t0 = performance.now();
  try {
    const s = await api("POST", "/api/vsi/predict", req);
    const aperture = screenAperture();
    const f = await api("POST", "/api/whatif/figures", {sieves_mm: s.sieves_mm, passing_pct: s.passing_pct,
      feed_rate_tph: req.feed_rate_tph, screen_aperture_mm: aperture});
    const dt = performance.now() - t0;
    document.getElementById("rt").textContent = fmt(dt, 0);
    document.getElementById("rpm").textContent = fmt(s.rpm, 0);
    for (const x of [20, 50, 80]) {
      document.getElementById(`p${x}`).textContent = fmt(s[`P${x}_mm`], 3);
      const band = s[`P${x}_band_mm`];
      document.getElementById(`p${x}-band`).textContent = band ? ` (${fmt(band[0], 3)} – ${fmt(band[1], 3)})` : "";
    }
    document.getElementById("band-note").textContent = s.passing_band_pct ? s.band_method : "no prediction band: " + s.band_method.replace(/^none: /, "");
    document.getElementById("kwh").textContent = kwhPerT(s);
    document.getElementById("power").textContent = s.power_kW === undefined ? "–" : fmt(s.power_kW, 0);
    showFigures("fig-product", f.product, req.feed_rate_tph);
    showFigures("fig-screened", f.screened, f.screened ? f.screened.tph : null);
    document.getElementById("whatif-error").textContent = "";
    document.getElementById("whatif-warnings").textContent =
      (s.rock_warnings || []).concat((s.warnings || []).map(w => w.message))
        .map(w => `warning: ${w}`).join("\n");
    const band = s.passing_band_pct ? [
      {x: s.sieves_mm, y: s.passing_band_pct.low, mode: "lines", name: "90 % band low",
       line: {color: "rgba(192,57,43,0.35)", width: 1}, showlegend: false},
      {x: s.sieves_mm, y: s.passing_band_pct.high, mode: "lines", name: "90 % band",
       line: {color: "rgba(192,57,43,0.35)", width: 1}, fill: "tonexty", fillcolor: "rgba(192,57,43,0.15)"}] : [];
    const sc = f.screened;
    const screened = sc ? [{x: sc.sieves_mm, y: sc.passing_pct, mode: "lines+markers",
      name: `screened < ${sc.aperture_mm} mm (${fmt(sc.share_pct, 1)} % of product)`, line: {color: "#1f5fa8", width: 3}}] : [];
    const against = sc ? `the screened product (undersize of a ${sc.aperture_mm} mm deck, d50 ${fmt(sc.d50_mm, 2)} mm)` : "the VSI product (no screen)";
    document.getElementById("spec-note").textContent = W.spec ? `spec ${W.spec.name} drawn against ${against}` : "";
    const traces = [
      {x: s.sieves_mm, y: s.feed_passing_pct, mode: "lines+markers", name: "feed", line: {color: "#888"}},
      ...band,
      {x: s.sieves_mm, y: s.passing_pct, mode: "lines+markers", name: `VSI product ${req.tip_speed_m_s} m/s`,
       line: {color: "#c0392b", width: sc ? 2 : 3}},
      ...screened,
      ...envelopeTraces(W.spec, sc ? "screened" : "VSI product")];
    const layout = psdLayout("VSI product PSD");
    // the legend below the plot, never over the curves
    layout.legend = {orientation: "h", x: 0, xanchor: "left", y: -0.18, yanchor: "top"};
    layout.margin.b = 120; layout.height = 500;
    Plotly.react("psd-plot", traces, layout, {responsive: true});
    const plot = document.getElementById("psd-plot");
    plot.dataset.p80 = s.P80_mm;
    plot.dataset.band = s.passing_band_pct ? "yes" : "no";
    plot.dataset.specAgainst = W.spec ? (sc ? "screened" : "product") : "";
    status(`predicted at ${req.tip_speed_m_s} m/s in ${fmt(dt, 0)} ms`);
  } catch (e) {
    clearResults();
    document.getElementById("whatif-error").textContent = e.message; status(e.message, true);
    document.getElementById("whatif-warnings").textContent = "";
  } finally {
    W.busy = false;
    if (W.again) { W.again = false; predict(); }
  }
}

async function loadSpec() {
  const path = document.getElementById("spec").value;
  W.spec = path ? await api("GET", `/api/spec?path=${encodeURIComponent(path)}`) : null;
}

document.addEventListener("DOMContentLoaded", async () => {
  const [mats, feeds, specs] = await Promise.all([api("GET", "/api/materials"),
    api("GET", "/api/feeds"), api("GET", "/api/specs")]);
  W.rocks = mats.rocks;
  document.getElementById("rock").innerHTML = W.rocks.map(r =>
    `<option value="${r.id}" ${r.name.startsWith("Granite, Källered (16") ? "selected" : ""}>${esc(r.name)}</option>`).join("");
  document.getElementById("feed").innerHTML = feeds.feeds.map(f => `<option>${esc(f)}</option>`).join("");
  document.getElementById("spec").innerHTML = `<option value="">none</option>` +
    specs.specs.map(f => `<option ${f.endsWith("sand_0_4.toml") ? "selected" : ""}>${esc(f)}</option>`).join("");
  await loadSpec();
  for (const id of ["tip-speed", "radius", "feed-rate", "screen", "f-mat", "e0-min", "alpha", "e50",
                    "strength-sd", "strength-exp"]) {
    document.getElementById(id).addEventListener("input", predict);
  }
  for (const id of ["rock", "feed", "allow-mismatch", "progeny"]) document.getElementById(id).addEventListener("change", predict);
  document.getElementById("rock-source").addEventListener("change", () => { showRockSource(); predict(); });
  document.getElementById("spec").addEventListener("change", async () => { await loadSpec(); predict(); });
  predict();
});
