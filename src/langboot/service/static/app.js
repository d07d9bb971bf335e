// langboot's page: the table, instructions (typed and spoken), what words mean.
// Plain JavaScript over the JSON API; nothing is loaded from elsewhere.
"use strict";

const $ = (id) => document.getElementById(id);
// result: the answer on screen, with the table and instruction it was for (null: none);
// stale: the table or the instruction changed since (the answer is marked, "Do it" is off).
const state = { model: null, info: null, objects: [], limits: null, lastInstruction: "", result: null, stale: false };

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
  // ?model=NAME (the teach page's "instruct with what it has learned") preselects a served model.
  const asked = new URLSearchParams(window.location.search).get("model");
  const first = names.includes(asked) ? asked : names[0];
  fillSelect($("model"), names, first);
  fillSelect($("compare-first"), names, names[0]);
  fillSelect($("compare-second"), names, names[1] || names[0]);
  $("random-n").max = String(limits.max_random_objects);
  $("instruction").maxLength = limits.max_instruction;
  await selectModel(first);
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
  $("vocabulary-size").textContent = String(state.info.vocabulary.length);
  $("vocabulary").textContent = state.info.vocabulary.join(" ");
  clearResults();
  // Objects of another model may not exist here: keep only the ones this model knows.
  state.objects = state.objects.filter((o) => Object.entries(o).every(([k, v]) => (f[k] || []).includes(v)));
  if (state.objects.length === 0) await randomScene();
  else await tableChanged();
  $("network-figure").hidden = true;
  $("word-detail").hidden = true;
}

// -- the table ---------------------------------------------------------------------
const objectName = (o) => `${o.Color} ${o.Size} ${o.Shape}`;

// The table changed (an object added or removed, a new scene): the answer on screen no
// longer holds, and the examples are made again for the new table.
function tableChanged() {
  markStale();
  return Promise.all([renderTable(), loadExamples()]);
}

async function renderTable(highlight = null, action = null) {
  const list = $("objects");
  list.replaceChildren();
  state.objects.forEach((o, i) => {
    const item = el("li");
    item.append(el("span", objectName(o)));
    const remove = el("button", "remove", { type: "button", "aria-label": `Remove object ${i + 1}: ${objectName(o)}` });
    remove.addEventListener("click", () => { state.objects.splice(i, 1); run(tableChanged); });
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
  await tableChanged();
}

async function addObject() {
  if (state.objects.length >= state.limits.max_objects) {
    throw new Error(`at most ${state.limits.max_objects} objects fit on the table`);
  }
  state.objects.push({ Color: $("pick-color").value, Shape: $("pick-shape").value, Size: $("pick-size").value });
  await tableChanged();
}

// -- instructions ------------------------------------------------------------------
// Example instructions for the table, made of words the model knows (POST .../examples).
async function loadExamples() {
  const box = $("examples");
  if (state.objects.length === 0) {
    box.replaceChildren();
    $("examples-line").hidden = true;
    return;
  }
  const r = await postJSON(modelPath("/examples"), { objects: state.objects });
  box.replaceChildren(...r.examples.map((e) => {
    const b = el("button", e.instruction, { type: "button", class: "example",
      title: `The robot would ${e.action} object ${e.object_index + 1} (${e.object})` });
    b.addEventListener("click", () => {
      $("instruction").value = e.instruction;
      run(follow);
    });
    return b;
  }));
  $("examples-line").hidden = r.examples.length === 0;
}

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

const percent = (x) => `${Math.round(100 * x)}%`;

// How many (action, kind of object) pairs the model's p is a share of: every action on
// every combination of feature values it knows, not only the objects on the table.
function pairsKnown() {
  const kinds = Object.values(state.info.features).reduce((n, values) => n * values.length, 1);
  return { actions: state.info.actions.length, kinds, pairs: kinds * state.info.actions.length };
}

// Every probability in plain words, as a few sentences: what the best pair's p is a share
// of, its share among the pairs on this table, and the chosen object's other actions.
function explanation(result) {
  const total = result.choices.reduce((sum, c) => sum + c.p, 0);
  if (result.impossible) {
    if (result.refusal) return ["Nothing to rank: the robot found nothing to act on in these words."];
    const lines = [total > 0 ?
      "Some pairs on this table have a probability above 0 (see the table), but the words fit them too badly " +
      "to act on, so the robot does nothing rather than guess." :
      "Every (action, object) pair on this table has probability 0 for these words, so the robot does nothing " +
      "rather than guess."];
    if ((result.reason || "").includes("threshold")) {
      lines.push("The score says how well the words fit the best object here: about 0 when every word fits, " +
        "lower by the log of how much less likely each word is for it than for the thing it fits best. Below " +
        "the threshold (set from requests that could be carried out) the robot refuses.");
    }
    return lines;
  }
  const b = result.best;
  const k = pairsKnown();
  const same = result.choices.filter((c) => c.object_index === b.object_index);
  const fitting = new Set(result.choices.filter((c) => c.p > 0).map((c) => c.object_index));
  const lines = [`Of all actions on these objects, this is the most likely: ${percent(b.p / total)} of what the ` +
    "words point to on this table (the column \u201cshare on this table\u201d adds up to 100%)."];
  let p = `p = ${fmt(b.p)} is the model's own number: a share of every action on every kind of object it knows ` +
    `(${k.actions} actions \u00d7 ${k.kinds} kinds = ${k.pairs} pairs), not only of the pairs on this table.`;
  if (total < 0.9) {
    p += ` The pairs on this table get ${fmt(total)} of it in all; the rest goes to objects that the words fit ` +
      "as well but that are not here (another colour or size, say)";
    p += fitting.size === 1 ? ", which is why even the only object that fits shows a small p." : ".";
  }
  lines.push(p);
  if (same.length > 1) {
    lines.push(`Object ${b.object_index + 1}'s actions: ${same.map((c) => `${c.action} ${fmt(c.p)}`).join(", ")}` +
      ` (together ${fmt(same.reduce((sum, c) => sum + c.p, 0))}).`);
  }
  return lines;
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
  $("explain").replaceChildren(...explanation(result).map((t) => el("li", t)));
  $("used-words").textContent = result.words.length ? result.words.join(" ") : "none";
  showWords(result);
  const total = result.choices.reduce((sum, c) => sum + c.p, 0);
  const rows = result.choices.slice(0, 12).map((c) => {
    const tr = el("tr");
    if (!result.impossible && c.rank === 1) tr.className = "best";
    tr.append(el("td", String(c.rank)), el("td", c.action), el("td", `${c.object_index + 1}: ${c.object}`));
    const share = total > 0 ? c.p / total : 0;
    const td = el("td");
    const bar = el("span", "", { class: "bar", "aria-hidden": "true" });
    bar.style.width = `${Math.round(60 * share)}px`;
    td.append(bar, el("span", percent(share)));
    tr.append(td, el("td", fmt(c.p)));
    return tr;
  });
  $("ranking").tBodies[0].replaceChildren(...rows);
  state.result = { objects: JSON.parse(JSON.stringify(state.objects)), instruction: result.instruction,
    impossible: result.impossible };
  setStale(false);
  $("physics-controls").hidden = !state.physics || result.impossible;
  $("physics-result").hidden = true;
  announce(verdict.textContent);
  const best = result.best;
  return renderTable(best ? best.object_index : null, best ? best.action : null);
}

// The answer on screen no longer fits the table or the instruction: say so, and "Do it" is off.
function markStale() {
  if (state.result && !state.stale) setStale(true);
}

function setStale(stale) {
  state.stale = stale;
  $("stale-note").hidden = !stale;
  for (const id of ["instruct-result", "speech-result"]) $(id).classList.toggle("stale", stale);
  $("execute").disabled = stale;
  if (stale) {
    $("physics-controls").hidden = true;
    announce("The table or the instruction changed: the answer shown is out of date.");
  }
}

function clearResults() {
  state.result = null;
  setStale(false);
  for (const id of ["instruct-result", "speech-result", "physics-controls"]) $(id).hidden = true;
}

// One sentence for screen readers (an aria-live region) for every new result.
function announce(text) {
  $("announce").textContent = "";
  // A new text node, even for the same sentence, so that it is read again.
  setTimeout(() => { $("announce").textContent = text; }, 50);
}

function instructionEdited() {
  if (state.result && $("instruction").value.trim() !== state.result.instruction.trim()) markStale();
}

async function follow(event) {
  if (event) event.preventDefault();
  const instruction = $("instruction").value;
  state.lastInstruction = instruction;
  const result = await postJSON(modelPath("/instruct"), { objects: state.objects, instruction });
  $("speech-result").hidden = true;
  await showInstruction(result);
}

// The voice path in plain words: what was heard, the candidates, which one the table chose and why.
function voiceSteps(result) {
  const steps = [];
  const heard = result.recognition.words.join(" ");
  const first = result.rescored.length ? result.rescored[0] : null;
  steps.push(heard ? `Heard: \u201c${heard}\u201d. This is the recognizer's single best guess (its 1-best), ` +
    "from the sound alone." : "Heard: nothing the recognizer could turn into words.");
  if (first) {
    let text = `Candidates: the recognizer also wrote down its ${result.rescored.length} most likely word ` +
      `strings (its N-best list), first \u201c${first.words}\u201d (p from the sound = ${fmt(first.asr_p)}).`;
    if (first.words !== heard) {
      text += " The list is computed from all the paths the recognizer considered, the 1-best from a single " +
        "path, so the two can begin differently.";
    }
    steps.push(text);
  }
  const chosen = result.rescored.find((h) => h.words === result.winner);
  if (!chosen) {
    steps.push("Chosen: none. No candidate's words fit any object on this table (every score is 0), " +
      "so the robot does nothing.");
  } else if (chosen.rank === 1) {
    steps.push(`Chosen with the table: \u201c${chosen.words}\u201d, the recognizer's first candidate: its words ` +
      `also fit the objects here best (${percent(chosen.p_context)} of the candidates' scores).`);
  } else {
    const notHere = (h) => h.verdict && h.verdict !== "possible";
    const higher = result.rescored.filter((h) => h.score > chosen.score);
    let why;
    if (higher.length === 0) {
      why = `its score with the table, ${fmt(chosen.score)}, is the highest`;
      why += first.score === 0 ? `; “${first.words}” fits no object on this table (score 0)` :
        `; “${first.words}” fits the objects here less (score ${fmt(first.score)})`;
    } else {
      why = `${higher.map((h) => `“${h.words}”`).join(", ")} ${higher.length > 1 ? "score" : "scores"} ` +
        `higher (${higher.map((h) => fmt(h.score)).join(", ")}), but the robot could not carry ` +
        `${higher.length > 1 ? "them" : "it"} out on this table (${higher.filter(notHere).map((h) => h.verdict)
          .join(", ") || "not possible"}); ` + `“${chosen.words}” is the best candidate it can carry out ` +
        `(score ${fmt(chosen.score)})`;
    }
    if (first.out_of_vocabulary.length) {
      why += `; the first candidate's words ${first.out_of_vocabulary.join(", ")} are not words the robot knows`;
    }
    steps.push(`Chosen with the table: \u201c${chosen.words}\u201d (candidate ${chosen.rank}), not the ` +
      `recognizer's first: ${why}. A candidate's score is its p from the sound times how well its words fit ` +
      "the objects on the table, added up over the objects (eq. 3).");
  }
  return steps;
}

// Show the answer to a recording (the JSON of POST .../speech). The voice module calls it
// as window.langboot.showSpokenResult(json).
function showSpokenResult(result) {
  $("speech-result").hidden = false;
  $("heard").textContent = result.recognition.words.length ? result.recognition.words.join(" ") : "(nothing)";
  $("heard-duration").textContent = `(${result.recognition.duration.toFixed(1)} s of audio)`;
  $("voice-steps").replaceChildren(...voiceSteps(result).map((t) => el("li", t)));
  const rows = result.rescored.map((h) => {
    const tr = el("tr");
    if (h.words === result.winner) tr.className = "best";
    const words = el("td", h.words);
    if (h.verdict && h.verdict !== "possible") words.append(" ", el("span", `(${h.verdict})`, { class: "muted" }));
    tr.append(el("td", String(h.rank)), words, el("td", fmt(h.asr_p)), el("td", fmt(h.score)),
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
  state.result = { objects: JSON.parse(JSON.stringify(state.objects)), instruction: "", impossible: true };
  setStale(false);
  announce(`Heard ${result.recognition.words.join(" ") || "nothing"}; no candidate fits the table.`);
  return null;
}
// The recording path (sendAudio) calls it by its former name.
const showSpeech = showSpokenResult;

// A line of status for the recording path ("Recording…", "Recognizing…", "queued", "decoding").
function showStatus(text) {
  $("record-status").textContent = text;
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
  // Only under the verdict on screen, for the table and the instruction it was given for.
  if (!state.result || state.stale || state.result.impossible) return;
  $("execute-status").textContent = "The robot is acting…";
  $("execute").disabled = true;
  try {
    const r = await postJSON(modelPath("/act"), { objects: state.result.objects,
      instruction: state.result.instruction });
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
    announce(verdict.textContent);
    if (r.animation) {
      $("animation").src = r.animation;
      $("animation").alt = `The robot doing ${r.action} on the ${r.object} in the physics world`;
    }
  } finally {
    $("execute-status").textContent = "";
    $("execute").disabled = state.stale;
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
// Black or white text, whichever contrasts more with the cell's colour (blue at opacity p on white).
function heatmapInk(p) {
  const channel = (c) => { const v = c / 255; return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; };
  const mix = [31, 95, 191].map((c) => 255 + p * (c - 255));
  const L = 0.2126 * channel(mix[0]) + 0.7152 * channel(mix[1]) + 0.0722 * channel(mix[2]);
  return (L + 0.05) / 0.05 >= 1.05 / (L + 0.05) ? "black" : "white";
}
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
        td.style.color = heatmapInk(p);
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
  $("clear-table").addEventListener("click", () => { state.objects = []; run(tableChanged); });
  $("instruction").addEventListener("input", instructionEdited);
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

// What other scripts of the page (the recording path, static/voice.js) call: show the
// JSON answer of POST .../speech (explained, as a typed result is), a status line, an error.
window.langboot = {
  showSpokenResult: (json) => run(showSpokenResult, json),
  showStatus,
  showError,
  state,
  modelPath,
};
