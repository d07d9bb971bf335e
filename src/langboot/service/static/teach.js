// langboot's teach page: the robot acts, a person says what happened, the robot relearns.
// Plain JavaScript over the JSON API under /api/teach; nothing is loaded from elsewhere.
"use strict";

const $ = (id) => document.getElementById(id);
const state = {
  overview: null, learner: null, info: null, version: 0, experience: null, objects: [], word: null,
  token: sessionStorage.getItem("langboot-token") || "",
};
const NODE_WORDS = {
  ObjVel: "the object's speed", ObjHandVel: "the object's speed against the hand", HandVel: "the hand's speed",
  Contact: "the contact", Color: "colour", Shape: "shape", Size: "size", Action: "the action",
};
const COLOR_NAMES = { yellow: "yellow", green1: "light green", green2: "dark green", blue: "blue" };

function showError(message) {
  $("error").textContent = message || "";
  $("error").hidden = !message;
}

function next(text) { $("next").textContent = text; }

function el(tag, text, attrs = {}) {
  const node = document.createElement(tag);
  if (text !== undefined && text !== null) node.textContent = text;
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  return node;
}

class ApiError extends Error {
  constructor(status, body) {
    super(body && body.error ? body.error.message : `${status}`);
    this.status = status;
    this.body = body;
  }
}

async function api(path, options = {}) {
  const headers = Object.assign({}, options.headers || {});
  if (state.token && options.method && options.method !== "GET") headers.Authorization = `Bearer ${state.token}`;
  const response = await fetch(path, Object.assign({}, options, { headers }));
  const type = response.headers.get("content-type") || "";
  const body = type.includes("application/json") ? await response.json() : await response.text();
  if (!response.ok) throw new ApiError(response.status, body);
  return body;
}

const postJSON = (path, data) =>
  api(path, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(data) });
const learnerPath = (rest = "") => `/api/teach/learners/${encodeURIComponent(state.learner)}${rest}`;

function newRequestId() {
  if (window.crypto && crypto.randomUUID) return crypto.randomUUID();
  return `${Date.now()}-${Math.random().toString(16).slice(2)}`;
}

// A write that may be retried: the same request id makes the retry harmless.
async function write(path, data, { form = null } = {}) {
  for (let attempt = 0; ; attempt++) {
    try {
      if (form) return await api(path, { method: "POST", body: form });
      return await postJSON(path, data);
    } catch (e) {
      if (e instanceof ApiError || attempt >= 2) throw e;  // only network failures are retried
      await new Promise((r) => setTimeout(r, 300 * (attempt + 1)));
    }
  }
}

async function run(fn) {
  showError("");
  try {
    await fn();
  } catch (e) {
    if (e instanceof ApiError && e.status === 409 && e.body && e.body.error && e.body.error.current !== undefined) {
      await loadLearner();
      showError(`Someone else taught ${state.learner} in the meantime (it is now at version ${e.body.error.current}). `
        + "The page is up to date again: send it once more.");
    } else if (e instanceof ApiError && e.status === 401) {
      askToken();
      showError(e.message);
    } else {
      showError(e.message);
    }
  }
}

function askToken() {
  const t = window.prompt("This server needs its teaching token (langboot serve --token ...):", state.token);
  if (t !== null) {
    state.token = t.trim();
    sessionStorage.setItem("langboot-token", state.token);
  }
}

// -- learners --------------------------------------------------------------------------
async function loadOverview(select) {
  state.overview = await api("/api/teach");
  const names = state.overview.learners.map((l) => l.name);
  $("learner").replaceChildren(...names.map((n) => el("option", n, { value: n })));
  $("new-model").replaceChildren(...state.overview.models.map((n) => el("option", n, { value: n })));
  if (!state.overview.authors) $("new-origin").querySelector("option[value=authors]").disabled = true;
  const wanted = select || new URLSearchParams(location.search).get("learner") || state.learner;
  if (names.length === 0) {
    state.learner = null;
    $("new-learner").open = true;
    next("Start by creating a learner: give it a name in 1 and press Create.");
    return;
  }
  state.learner = names.includes(wanted) ? wanted : names[0];
  $("learner").value = state.learner;
  await loadLearner();
}

function linkText(word, parents) {
  if (!parents || parents.length === 0) return "is linked to nothing yet";
  return `is linked to ${parents.map((p) => NODE_WORDS[p] || p).join(" and ")}`;
}

async function loadLearner() {
  const info = await api(learnerPath());
  state.info = info;
  state.version = info.version;
  document.body.dataset.version = info.version;
  const nLinks = Object.keys(info.links).length;
  $("learner-info").textContent = `${info.n_experiences} experiences, ${info.n_descriptions} descriptions, `
    + `${nLinks} words linked (version ${info.version}; started ${info.origin === "empty" ? "knowing nothing" : "from " + info.origin})`;
  const link = $("instruct");
  if (info.model) {
    link.href = `/?model=${encodeURIComponent(info.model)}`;
    link.removeAttribute("aria-disabled");
  } else {
    link.href = "/";
    link.setAttribute("aria-disabled", "true");
  }
  $("instruct-link").href = link.href;
  fillWords(info.words);
  showDescriptions(info.descriptions);
  document.body.dataset.shown = info.version; // the list on the page is this version's (what tests wait for)
  const last = info.experiences[info.experiences.length - 1];
  if (last && (!state.experience || state.experience.learner !== info.name)) showExperience(last);
  if (!last) {
    $("experience").hidden = true;
    state.experience = null;
  }
  if (!state.overview.physics) next("This server has no physics world, so the robot cannot act here; "
    + "you can still look at what it learned.");
  else if (!last) next("Put one or more objects on the table in 2, then press Act.");
  else if (info.n_descriptions === 0) next("Watch the clip in 2, then say what happened in 3.");
  else next("Describe the clip again in other words, or let the robot act again. "
    + "When you are done, instruct it with what it has learned (4).");
}

function fillWords(words) {
  const keep = $("word").value;
  $("word").replaceChildren(el("option", "choose a word", { value: "" }), ...words.map((w) => el("option", w, { value: w })));
  if (words.includes(state.word || keep)) $("word").value = state.word || keep;
}

async function createLearner() {
  const name = $("new-name").value.trim();
  const origin = $("new-origin").value;
  const body = { name, origin };
  if (origin === "model") body.model = $("new-model").value;
  next(`Creating ${name}…`);
  await write("/api/teach/learners", body);
  state.experience = null;
  $("new-learner").open = false;
  await loadOverview(name);
}

// -- the table and acting ------------------------------------------------------------------
function objectName(o) { return `${o.size} ${o.color} ${o.shape}`; }
function spoken(o) { return `${o.size} ${COLOR_NAMES[o.color] || o.color} ${o.shape === "circle" ? "ball" : "box"}`; }

function showObjects() {
  const items = state.objects.map((o, i) => {
    const li = el("li", spoken(o) + " ");
    const remove = el("button", "remove", { type: "button", "aria-label": `Remove the ${spoken(o)}` });
    remove.addEventListener("click", () => { state.objects.splice(i, 1); showObjects(); });
    li.append(remove);
    return li;
  });
  $("objects").replaceChildren(...items);
  const keep = $("target").value;
  $("target").replaceChildren(...state.objects.map((o, i) => el("option", spoken(o), { value: String(i) })));
  if (keep && Number(keep) < state.objects.length) $("target").value = keep;
}

function addObject() {
  const o = { color: $("pick-color").value, size: $("pick-size").value, shape: $("pick-shape").value };
  if (state.objects.some((x) => objectName(x) === objectName(o))) {
    showError(`The ${spoken(o)} is on the table already: the world has one of each.`);
    return;
  }
  if (state.objects.length >= 7) { showError("At most 7 objects fit on the table."); return; }
  showError("");
  state.objects.push(o);
  showObjects();
}

function describeRecord(rec) {
  const parts = ["ObjVel", "ObjHandVel", "HandVel", "Contact"].map((n) => `${NODE_WORDS[n]} ${rec[n]}`);
  return parts.join(", ");
}

function showExperience(e) {
  state.experience = Object.assign({ learner: state.learner }, e);
  $("experience").hidden = false;
  $("experience").dataset.id = e.id;
  $("experience-heading").textContent = `Experience ${e.id}: the robot ${e.action === "grasp" ? "grasped" : e.action === "tap" ? "tapped" : "touched"} the ${e.object}`;
  if (e.has_clip) $("clip").src = learnerPath(`/experiences/${e.id}/media/clip`);
  $("clip-caption").textContent = "The clip plays over and over. This is what you describe.";
  $("perceived").textContent = `What the robot perceived: ${describeRecord(e.record)}. `
    + "It learns from this and from your words.";
  $("truth").textContent = e.truth
    ? `What the simulator measured (kept for checking, never learned from): event "${e.event}", ${describeRecord(e.truth)}.`
    : "";
}

async function act() {
  if (!state.learner) { showError("Create a learner first (1)."); return; }
  if (state.objects.length === 0) { showError("Put at least one object on the table first."); return; }
  const body = { objects: state.objects.map(objectName), seed: (state.info ? state.info.n_experiences : 0) };
  if ($("action").value) { body.action = $("action").value; body.object = Number($("target").value || 0); }
  $("act").disabled = true;
  $("act-status").textContent = "The robot is acting… (a few seconds)";
  try {
    const r = await write(learnerPath("/act"), body);
    await loadLearner();
    showExperience(r.experience);
    $("act-status").textContent = r.chosen_by === "robot"
      ? `The robot chose to ${r.experience.action} the ${r.experience.object}: the trial it was least sure about.`
      : `Done: experience ${r.experience.id}.`;
    next("Watch the clip, then say what happened in 3.");
    $("description").focus();
  } finally {
    $("act").disabled = false;
  }
}

// -- what changed ------------------------------------------------------------------------
function table(side, title) {
  const box = el("div", null, { class: "side" });
  box.append(el("h4", title));
  if (!side) { box.append(el("p", "The word was not known then.", { class: "muted" })); return box; }
  if (side.parents.length === 0) {
    const p = side.rows.length ? side.rows[0].p : 0;
    box.append(el("p", `Linked to nothing: "${side.word}" is said in ${(100 * p).toFixed(0)} % of descriptions, whatever happened.`));
    return box;
  }
  const t = el("table", null, { class: "ranking" });
  t.append(el("caption", `How likely a person says "${side.word}", given ${side.parents.map((p) => NODE_WORDS[p] || p).join(" and ")}`));
  const head = el("tr");
  side.parents.forEach((p) => head.append(el("th", p, { scope: "col" })));
  head.append(el("th", `p("${side.word}")`, { scope: "col" }));
  t.append(head);
  for (const row of side.rows) {
    const tr = el("tr");
    row.values.forEach((v) => tr.append(el("td", v)));
    const td = el("td");
    const bar = el("span", null, { class: "pbar" });
    bar.style.width = `${Math.round(60 * row.p)}px`; // a property set from script: allowed by the CSP (no style attribute)
    td.append(bar, document.createTextNode(row.p.toFixed(2)));
    tr.append(td);
    t.append(tr);
  }
  box.append(t);
  return box;
}

function showTables(word, before, after) {
  state.word = word;
  if (!word) { $("tables").replaceChildren(); return; }
  if ([...$("word").options].some((o) => o.value === word)) $("word").value = word;
  $("tables").replaceChildren(table(before, `"${word}" before`), table(after, `"${word}" now`));
}

function showResult(r, what) {
  state.version = r.learner.version;
  document.body.dataset.version = r.learner.version;
  const items = r.changes.map((c) => {
    const li = el("li");
    const now = c.after && c.after.length ? `now linked to ${c.after.join(" and ")}` : "now linked to nothing";
    const was = c.before === null ? "a new word" : c.before.length ? `was linked to ${c.before.join(" and ")}` : "was linked to nothing";
    li.append(el("strong", `"${c.word}"`), document.createTextNode(` ${now} (${was})`));
    return li;
  });
  $("changes").replaceChildren(...items);
  const ms = (1000 * r.seconds).toFixed(0);
  $("changes-summary").textContent = `${what} Relearned in ${ms} ms (version ${r.learner.version}). `
    + (r.changes.length ? `${r.changes.length} word${r.changes.length > 1 ? "s" : ""} changed:` : "No word changed its links this time.");
  showTables(r.word, r.before, r.after);
}

async function teach() {
  const text = $("description").value.trim();
  if (!text) { showError("Type what happened first."); return; }
  if (!state.experience) { showError("Let the robot act first (2): there is nothing to describe yet."); return; }
  $("teach").disabled = true;
  try {
    const r = await write(learnerPath(`/experiences/${state.experience.id}/describe`),
      { text, version: state.version, request_id: newRequestId() });
    $("description").value = "";
    showResult(r, `Learned from "${r.description.text}".`);
    await loadLearner();
  } finally {
    $("teach").disabled = false;
  }
}

async function undo() {
  const r = await write(learnerPath("/undo"), { version: state.version });
  showResult(r, `Undone: "${r.description.text}".`);
  await loadLearner();
}

function showDescriptions(list) {
  const shown = 10;
  const items = list.map((d, i) => [d, i + 1]).reverse().slice(0, shown).map(([d, number]) => {
    const li = el("li", null, { "data-id": d.id, value: String(number) });
    li.append(el("span", d.text), el("span", `experience ${d.experience_id}, ${d.source}`, { class: "source" }), document.createTextNode(" "));
    const fix = el("button", "Correct", { type: "button", "aria-label": `Correct "${d.text}"` });
    fix.addEventListener("click", () => {
      const input = el("input", null, { type: "text", maxlength: "500", "aria-label": "Corrected text" });
      input.value = d.text;
      const save = el("button", "Save", { type: "button" });
      save.addEventListener("click", () => run(async () => {
        const r = await write(learnerPath(`/descriptions/${d.id}/correct`), { text: input.value, version: state.version });
        showResult(r, `Corrected to "${r.description.text}".`);
        await loadLearner();
      }));
      li.replaceChildren(input, document.createTextNode(" "), save);
      input.focus();
    });
    li.append(fix);
    return li;
  });
  $("descriptions").replaceChildren(...items);
  $("descriptions-more").textContent = list.length > shown
    ? `The newest ${shown} of ${list.length}, newest first.` : list.length ? "Newest first." : "None yet.";
  $("undo").disabled = list.length === 0;
}

async function showWord() {
  const word = $("word").value;
  if (!word || !state.learner) return;
  const d = await api(learnerPath(`/words/${encodeURIComponent(word)}`));
  showTables(word, d.before, d.after);
}

// -- speaking: the shared recorder (static/voice.js) records a WAV, uploaded with the write ----
const recorder = LangbootVoice.createRecorder({ maxSeconds: 14, onAutoStop: () => run(stopRecording) });

async function startRecording() {
  if (!state.experience) { showError("Let the robot act first (2): there is nothing to describe yet."); return; }
  await recorder.start();
  $("record").setAttribute("aria-pressed", "true");
  $("record").textContent = "Stop and send";
  $("record-status").textContent = "Recording… say what happened, then press Stop and send.";
}

async function stopRecording() {
  const recording = await recorder.stop();
  if (!recording) return;
  $("record").setAttribute("aria-pressed", "false");
  $("record").textContent = "Say it instead";
  $("record-status").textContent = "Recognizing…";
  const form = new FormData();
  form.append("audio", recording.wav, "description.wav");
  form.append("version", String(state.version));
  form.append("request_id", newRequestId());
  try {
    const r = await write(learnerPath(`/experiences/${state.experience.id}/speech`), null, { form });
    showHeard(r);
    showResult(r, `Learned from what you said: "${r.description.text}".`);
    await loadLearner();
  } finally {
    $("record-status").textContent = "";
  }
}

function showHeard(r) {
  $("heard-box").hidden = false;
  const first = r.nbest.length ? r.nbest[0].text : "";
  const chosen = r.description.text;
  $("heard-explain").textContent = chosen === first
    ? `The recognizer's best guess, "${chosen}", also fits what the robot saw best: that is what it learned from.`
    : `The recognizer's best guess was "${first}", but "${chosen}" fits what the robot saw better `
      + "(its words so far, for this object), so that is what it learned from. If it is wrong, correct it in 4.";
  const total = r.rescored.reduce((s, h) => s + h.score, 0);
  const rows = (r.rescored.length ? r.rescored : r.nbest.map((h) => ({ text: h.text, asr_p: h.p, score: 0 })))
    .map((h, i) => {
      const tr = el("tr", null, h.text === chosen ? { class: "best" } : {});
      tr.append(el("td", String(i + 1)), el("td", h.text), el("td", h.asr_p.toFixed(3)),
        el("td", total > 0 ? (h.score / total).toFixed(3) : "no known word"));
      return tr;
    });
  $("nbest").querySelector("tbody").replaceChildren(...rows);
}

function toggleRecording() { return recorder.recording ? stopRecording() : startRecording(); }

// -- start ---------------------------------------------------------------------------------
document.addEventListener("DOMContentLoaded", () => {
  $("create-form").addEventListener("submit", (e) => { e.preventDefault(); run(createLearner); });
  $("new-origin").addEventListener("change", () => { $("new-model").hidden = $("new-origin").value !== "model"; });
  $("learner").addEventListener("change", () => run(async () => {
    state.learner = $("learner").value;
    state.experience = null;
    await loadLearner();
  }));
  $("add-object").addEventListener("click", addObject);
  $("clear-table").addEventListener("click", () => { state.objects = []; showObjects(); });
  $("act-form").addEventListener("submit", (e) => { e.preventDefault(); run(act); });
  $("action").addEventListener("change", () => { $("target").disabled = !$("action").value; });
  $("target").disabled = true;
  $("describe-form").addEventListener("submit", (e) => { e.preventDefault(); run(teach); });
  $("undo").addEventListener("click", () => run(undo));
  $("word").addEventListener("change", () => run(showWord));
  $("record").addEventListener("click", () => run(toggleRecording));
  run(async () => {
    await loadOverview();
    if (!state.overview.speech) {
      $("record").disabled = true;
      $("record-status").textContent = "Speech is not available on this server: type the description.";
    }
    if (!state.overview.writable) {
      if (state.overview.policy === "token" && state.token) return;
      const why = state.overview.policy === "token" ? "this server needs its teaching token (you will be asked for it)"
        : "this server is read-only (bound beyond this machine without --token)";
      next(`You can look around, but ${why}.`);
    }
  });
});
