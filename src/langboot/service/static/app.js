// langboot's page: the table, instructions (typed and spoken), what words mean.
// Plain JavaScript over the JSON API; nothing is loaded from elsewhere.
"use strict";

const $ = (id) => document.getElementById(id);
const state = { model: null, info: null, objects: [], limits: null, lastInstruction: "" };

function showError(message) {
  const box = $("error");
  box.textContent = message;
  box.hidden = !message;
}

async function api(path, options = {}) {
  const response = await fetch(path, options);
  const type = response.headers.get("content-type") || "";
  const body = type.includes("application/json") ? await response.json() : await response.text();
  if (!response.ok) {
    const message = body && body.error ? body.error.message : `${response.status} ${response.statusText}`;
    throw new Error(message);
  }
  return body;
}

function postJSON(path, data) {
  return api(path, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(data) });
}

function el(tag, text, attrs = {}) {
  const node = document.createElement(tag);
  if (text !== undefined && text !== null) node.textContent = text;
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  return node;
}

function fillSelect(select, values, selected) {
  select.replaceChildren(...values.map((v) => el("option", v, { value: v })));
  if (selected !== undefined && values.includes(selected)) select.value = selected;
}

function fmt(p) {
  if (p === 0) return "0";
  if (p < 0.001) return p.toExponential(1);
  return p.toFixed(3);
}

const modelPath = (rest) => `/api/models/${encodeURIComponent(state.model)}${rest}`;

// -- models ------------------------------------------------------------------------
async function loadModels() {
  const [models, limits, health] = await Promise.all([api("/api/models"), api("/api/limits"), api("/api/health")]);
  state.limits = limits;
  state.physics = health.physics;
  state.models = models;
  const names = models.map((m) => m.name);
  fillSelect($("model"), names);
  fillSelect($("compare-first"), names, names[0]);
  fillSelect($("compare-second"), names, names[1] || names[0]);
  $("random-n").max = String(limits.max_random_objects);
  $("instruction").maxLength = limits.max_instruction;
  await selectModel(names[0]);
}

async function selectModel(name) {
  state.model = name;
  state.info = await api(modelPath(""));
  $("model-description").textContent = state.info.description;
  const f = state.info.features;
  fillSelect($("pick-color"), f.Color, $("pick-color").value);
  fillSelect($("pick-size"), f.Size, $("pick-size").value);
  fillSelect($("pick-shape"), f.Shape, $("pick-shape").value);
  fillSelect($("word"), state.info.vocabulary, $("word").value);
  // Objects of another model may not exist here: keep only the ones this model knows.
  state.objects = state.objects.filter((o) => Object.entries(o).every(([k, v]) => (f[k] || []).includes(v)));
  if (state.objects.length === 0) await randomScene();
  else await renderTable();
  $("network-figure").hidden = true;
  $("word-detail").hidden = true;
}

// -- the table ---------------------------------------------------------------------
const objectName = (o) => `${o.Color} ${o.Size} ${o.Shape}`;

async function renderTable(highlight = null, action = null) {
  const list = $("objects");
  list.replaceChildren();
  state.objects.forEach((o, i) => {
    const item = el("li");
    item.append(el("span", objectName(o)));
    const remove = el("button", "remove", { type: "button", "aria-label": `Remove object ${i + 1}: ${objectName(o)}` });
    remove.addEventListener("click", () => { state.objects.splice(i, 1); renderTable(); });
    item.append(" ", remove);
    list.append(item);
  });
  if (state.objects.length === 0) {
    $("scene").removeAttribute("src");
    $("scene").alt = "An empty table";
    $("scene-caption").textContent = "The table is empty: add objects or draw a random scene.";
    return;
  }
  const body = { objects: state.objects };
  if (highlight !== null) { body.highlight = highlight; body.action = action; }
  const scene = await postJSON(modelPath("/scene"), body);
  $("scene").src = scene.image;
  $("scene").alt = scene.alt;
  $("scene-caption").textContent = scene.alt;
}

async function randomScene() {
  const n = Math.max(1, Math.min(Number($("random-n").value) || 5, state.limits.max_random_objects));
  const scene = await api(modelPath(`/random-scene?n=${n}`));
  state.objects = scene.objects.map((o) => o.features);
  await renderTable();
}

async function addObject() {
  if (state.objects.length >= state.limits.max_objects) {
    throw new Error(`at most ${state.limits.max_objects} objects fit on the table`);
  }
  state.objects.push({ Color: $("pick-color").value, Shape: $("pick-shape").value, Size: $("pick-size").value });
  await renderTable();
}

// -- instructions ------------------------------------------------------------------
// Which words were mapped onto the model's words, which were ignored, and "did you mean".
function showWords(result) {
  const mapped = Object.entries(result.mapped || {});
  $("mapped-line").hidden = mapped.length === 0;
  $("mapped-words").textContent = mapped.map(([form, words]) => `${form} \u2192 ${words.join(" | ")}`).join("; ");
  const ignored = result.ignored || [];
  $("oov-words").textContent = ignored.length ? ignored.join(" ") : "none";
  const hints = Object.entries(result.suggestions || {}).map(([w, s]) =>
    s.length ? `${w}: did you mean ${s.join(", ")}?` : `${w}: unknown`);
  $("suggested").textContent = hints.length ? `(${hints.join("; ")})` : "";
}

function showInstruction(result) {
  $("instruct-result").hidden = false;
  const verdict = $("verdict");
  if (result.impossible) {
    // The reason starts with the verdict: "impossible here: ...", "impossible: ...".
    verdict.textContent = result.refusal ? `Refused: ${result.refusal}.` :
      `${result.reason.charAt(0).toUpperCase()}${result.reason.slice(1)}.`;
    verdict.className = "verdict impossible";
  } else {
    const b = result.best;
    verdict.textContent = `The robot will ${b.action} the ${b.object} (object ${b.object_index + 1}), p = ${fmt(b.p)}.`;
    verdict.className = "verdict chosen";
  }
  $("used-words").textContent = result.words.length ? result.words.join(" ") : "none";
  showWords(result);
  const rows = result.choices.slice(0, 12).map((c) => {
    const tr = el("tr");
    if (!result.impossible && c.rank === 1) tr.className = "best";
    tr.append(el("td", String(c.rank)), el("td", c.action), el("td", `${c.object_index + 1}: ${c.object}`));
    const td = el("td");
    const bar = el("span", "", { class: "bar", "aria-hidden": "true" });
    bar.style.width = `${Math.round(100 * c.p)}px`;
    td.append(bar, el("span", fmt(c.p)));
    tr.append(td);
    return tr;
  });
  $("ranking").tBodies[0].replaceChildren(...rows);
  $("physics-controls").hidden = !state.physics || result.impossible;
  $("physics-result").hidden = true;
  const best = result.best;
  return renderTable(best ? best.object_index : null, best ? best.action : null);
}

async function follow(event) {
  event.preventDefault();
  const instruction = $("instruction").value;
  state.lastInstruction = instruction;
  const result = await postJSON(modelPath("/instruct"), { objects: state.objects, instruction });
  $("speech-result").hidden = true;
  await showInstruction(result);
}

function showSpeech(result) {
  $("speech-result").hidden = false;
  $("heard").textContent = result.recognition.words.length ? result.recognition.words.join(" ") : "(nothing)";
  $("heard-duration").textContent = `(${result.recognition.duration.toFixed(1)} s of audio)`;
  const rows = result.rescored.map((h) => {
    const tr = el("tr");
    if (h.words === result.winner) tr.className = "best";
    tr.append(el("td", String(h.rank)), el("td", h.words), el("td", fmt(h.asr_p)), el("td", fmt(h.score)),
      el("td", fmt(h.p_context)));
    return tr;
  });
  $("nbest").tBodies[0].replaceChildren(...rows);
  $("winner").textContent = result.winner || "none fits the table";
  $("winner-note").textContent = result.changed_by_context ? "(the table changed the recognizer's choice)" : "";
  if (result.instruction) {
    $("instruction").value = result.winner;
    state.lastInstruction = result.winner;
    return showInstruction(result.instruction);
  }
  $("instruct-result").hidden = true;
  return null;
}

async function sendAudio(blob, filename) {
  $("record-status").textContent = "Recognizing…";
  const result = await LangbootVoice.uploadWav(modelPath("/speech"), blob,
    { objects: JSON.stringify(state.objects) }, filename);
  $("record-status").textContent = "Done.";
  await showSpeech(result);
}

// -- the physics world ----------------------------------------------------------------
async function execute() {
  $("execute-status").textContent = "The robot is acting…";
  $("execute").disabled = true;
  try {
    const r = await postJSON(modelPath("/act"), { objects: state.objects, instruction: state.lastInstruction });
    $("physics-result").hidden = false;
    const verdict = $("physics-verdict");
    if (r.refused) {
      verdict.textContent = r.refusal ? `Nothing was done: ${r.refusal}.` :
        `Nothing was done (${r.verdict}): ${r.reason || "the request is impossible on this table"}.`;
      verdict.className = "verdict impossible";
    } else {
      const asked = r.requested.length ? `asked for: ${r.requested.join(" or ")}; ` : "";
      const outcome = r.achieved === null ? "" : r.achieved ? " The requested effect happened." :
        " The requested effect did not happen.";
      verdict.textContent = `The robot did ${r.action} the ${r.object}: ${asked}what happened: ` +
        `${r.true_effect} (${r.event}).${outcome}`;
      verdict.className = r.achieved === false ? "verdict impossible" : "verdict chosen";
    }
    if (r.animation) {
      $("animation").src = r.animation;
      $("animation").alt = `The robot doing ${r.action} on the ${r.object} in the physics world`;
    }
  } finally {
    $("execute-status").textContent = "";
    $("execute").disabled = false;
  }
}

// -- recording: static/voice.js records and streams; the page shows what it says ----------
const STATUS_TEXT = {
  recording: () => "Recording… speak now (release the space bar, or press Stop, when done).",
  sending: () => "Sending…",
  queued: (ahead) => `Queued: ${ahead} recording${ahead === 1 ? "" : "s"} ahead of yours…`,
  decoding: () => "Decoding…",
  done: () => "Done.",
};
let recorder = null;
let starting = null; // the start of a recording, while getUserMedia and the worklet load

function showLevel(x) {
  const meter = $("record-level");
  meter.value = x;
  meter.hidden = false;
}

async function startRecording() {
  if (recorder && recorder.recording) return;
  recorder = LangbootVoice.createRecorder({
    maxSeconds: state.limits.max_audio_seconds - 0.5,
    onAutoStop: () => run(stopRecording),
    onLevel: showLevel,
    onStatus: (status, detail) => { $("record-status").textContent = STATUS_TEXT[status](detail); },
  });
  $("record").setAttribute("aria-pressed", "true");
  $("record").textContent = "Stop and send";
  starting = recorder.start({ url: modelPath("/speech/stream"), startMessage: { objects: state.objects } });
  try {
    await starting;
    showLevel(0);
  } catch (err) {
    recorder = null;
    $("record").setAttribute("aria-pressed", "false");
    $("record").textContent = "Record instruction";
    throw err;
  } finally {
    starting = null;
  }
}

async function stopRecording() {
  if (starting) await starting.catch(() => {});
  if (!recorder || !recorder.recording) return;
  const active = recorder;
  recorder = null;
  $("record").setAttribute("aria-pressed", "false");
  $("record").textContent = "Record instruction";
  const { result, wav } = await active.stop();
  $("record-level").hidden = true;
  if (result) await showSpeech(result);
  else await sendAudio(wav, "recording.wav"); // no stream (browser or server): upload the WAV
}

function toggleRecording() {
  return (recorder && recorder.recording) || starting ? stopRecording() : startRecording();
}

// -- what words mean ---------------------------------------------------------------
async function exploreWord() {
  const word = $("word").value;
  const info = await api(modelPath(`/words/${encodeURIComponent(word)}`));
  $("word-detail").hidden = false;
  $("word-name").textContent = info.word;
  $("word-parents").textContent = info.parents.length ? info.parents.join(", ") : "none";
  $("word-usage").textContent = `${(100 * info.usage).toFixed(1)}%`;
  const head = el("tr");
  head.append(el("th", info.parents.length > 1 ? info.parents.slice(0, -1).join(", ") : "", { scope: "col" }));
  info.columns.forEach((c) => head.append(el("th", info.parents.length ? `${info.parents.at(-1)}=${c}` : c,
    { scope: "col" })));
  $("heatmap").tHead.replaceChildren(head);
  const rows = info.matrix.map((row, i) => {
    const tr = el("tr");
    tr.append(el("th", info.rows[i], { scope: "row" }));
    row.forEach((p) => {
      const td = el("td", p === null ? "unseen" : p.toFixed(2));
      if (p === null) td.className = "unseen";
      else {
        td.style.backgroundColor = `rgba(31, 95, 191, ${p.toFixed(3)})`;
        td.style.color = p > 0.55 ? "white" : "black";
      }
      tr.append(td);
    });
    return tr;
  });
  $("heatmap").tBodies[0].replaceChildren(...rows);
}

function showNetwork() {
  $("network-figure").hidden = false;
  $("network").src = modelPath("/network.svg");
  $("network").alt = `The network learned by model ${state.model}`;
}

async function sideRanking(model, container) {
  container.replaceChildren();
  if (!state.lastInstruction.trim()) {
    container.append(el("p", "Type an instruction above to see both models follow it.", { class: "muted" }));
    return;
  }
  const r = await postJSON(`/api/models/${encodeURIComponent(model)}/instruct`,
    { objects: state.objects, instruction: state.lastInstruction });
  container.append(el("p", r.impossible ? `impossible: ${r.reason}` :
    `${r.best.action} the ${r.best.object} (p = ${fmt(r.best.p)})`, { class: r.impossible ? "impossible" : "" }));
  const list = el("ol");
  r.choices.slice(0, 5).forEach((c) => list.append(el("li", `${c.action} ${c.object}: ${fmt(c.p)}`)));
  container.append(list);
}

async function compare() {
  const first = $("compare-first").value;
  const second = $("compare-second").value;
  const q = `first=${encodeURIComponent(first)}&second=${encodeURIComponent(second)}`;
  const r = await api(`/api/compare?${q}`);
  $("compare-result").hidden = false;
  $("compare-summary").textContent = `${r.arcs_both.length} arcs in both, ${r.arcs_only_first.length} only in ` +
    `${first}, ${r.arcs_only_second.length} only in ${second}.`;
  $("cw-first").textContent = first;
  $("cw-second").textContent = second;
  $("side-first-title").textContent = first;
  $("side-second-title").textContent = second;
  const differ = r.words.filter((w) => !w.same);
  const rows = differ.map((w) => {
    const tr = el("tr");
    tr.append(el("td", w.word), el("td", w.first.join(", ") || "none"), el("td", w.second.join(", ") || "none"));
    return tr;
  });
  if (!rows.length) {
    const tr = el("tr");
    tr.append(el("td", "every word has the same parents", { colspan: "3" }));
    rows.push(tr);
  }
  $("compare-words").tBodies[0].replaceChildren(...rows);
  $("compare-graph").src = `/api/compare.svg?${q}`;
  $("compare-graph").alt = `Arcs of ${first} and ${second}`;
  await Promise.all([sideRanking(first, $("side-first")), sideRanking(second, $("side-second"))]);
}

// -- wiring ------------------------------------------------------------------------
async function run(fn, ...args) {
  try {
    showError("");
    await fn(...args);
  } catch (err) {
    showError(err.message || String(err));
    if (!recorder || !recorder.recording) {
      $("record-status").textContent = "";
      $("record-level").hidden = true;
    }
  }
}

document.addEventListener("DOMContentLoaded", () => {
  $("model").addEventListener("change", (e) => run(selectModel, e.target.value));
  $("add-object").addEventListener("click", () => run(addObject));
  $("random-scene").addEventListener("click", () => run(randomScene));
  $("clear-table").addEventListener("click", () => { state.objects = []; run(renderTable); });
  $("instruct-form").addEventListener("submit", (e) => run(follow, e));
  $("record").addEventListener("click", () => run(toggleRecording));
  // Push-to-talk: hold the space bar to speak (not while typing in a field).
  LangbootVoice.bindPushToTalk(() => run(startRecording), () => run(stopRecording));
  $("upload").addEventListener("change", (e) => {
    const file = e.target.files[0];
    if (file) run(sendAudio, file, file.name);
    e.target.value = "";
  });
  $("explore").addEventListener("click", () => run(exploreWord));
  $("show-network").addEventListener("click", showNetwork);
  $("compare").addEventListener("click", () => run(compare));
  $("execute").addEventListener("click", () => run(execute));
  run(loadModels).then(() => document.body.setAttribute("data-ready", "true"));
});
