// langboot's recorder, shared by the pages: the microphone (WebAudio) -> the recognizer.
//
//   const rec = LangbootVoice.createRecorder({ onLevel, onStatus, maxSeconds, onAutoStop });
//   await rec.start({ streamUrl, startMessage });   // or rec.start() to record a WAV only
//   const { result, wav, streamed } = await rec.stop();
//
// While recording, the samples (16 kHz, 16-bit) are streamed over a WebSocket to the
// server, which searches them as they arrive (GET .../speech/stream, see docs/web.md),
// so that Stop leaves only the end of the search: `result` is then the server's answer.
// When streaming is not possible (a browser that cannot record at 16 kHz, no WebSocket,
// the connection refused), `result` is null and `wav` (always there) is the recording
// as a WAV Blob, to upload with LangbootVoice.uploadWav. onLevel(x) gets the
// microphone's level, 0..1, about 60 times a second; onStatus(state, detail) gets
// "recording", "sending", "queued" (detail: recordings ahead), "decoding", "done".
// LangbootVoice.bindPushToTalk(down, up) calls down() when the space bar goes down and
// up() when it comes up, except while typing in a text field.
"use strict";

(function (global) {
  const STREAM_RATE = 16000;
  const BLOCK = 1600; // samples per streamed block: 0.1 s

  function encodeWav(chunks, rate) {
    const n = chunks.reduce((s, c) => s + c.length, 0);
    const buffer = new ArrayBuffer(44 + 2 * n);
    const v = new DataView(buffer);
    const text = (o, s) => { for (let i = 0; i < s.length; i++) v.setUint8(o + i, s.charCodeAt(i)); };
    text(0, "RIFF"); v.setUint32(4, 36 + 2 * n, true); text(8, "WAVE");
    text(12, "fmt "); v.setUint32(16, 16, true); v.setUint16(20, 1, true); v.setUint16(22, 1, true);
    v.setUint32(24, rate, true); v.setUint32(28, 2 * rate, true); v.setUint16(32, 2, true); v.setUint16(34, 16, true);
    text(36, "data"); v.setUint32(40, 2 * n, true);
    let o = 44;
    for (const c of chunks) {
      for (let i = 0; i < c.length; i++, o += 2) {
        const s = Math.max(-1, Math.min(1, c[i]));
        v.setInt16(o, s < 0 ? s * 0x8000 : s * 0x7fff, true);
      }
    }
    return new Blob([buffer], { type: "audio/wav" });
  }

  function toPcm16(samples) {
    const out = new Int16Array(samples.length);
    for (let i = 0; i < samples.length; i++) {
      const s = Math.max(-1, Math.min(1, samples[i]));
      out[i] = s < 0 ? s * 0x8000 : s * 0x7fff;
    }
    return out;
  }

  // An error of the server ({"error": {status, code, message}}) as an Error with .status.
  function serverError(body, fallback) {
    const e = body && body.error ? body.error : null;
    const err = new Error(e ? e.message : fallback);
    err.status = e ? e.status : 0;
    err.code = e ? e.code : "";
    return err;
  }

  // The recording streamed to the server: resolves `ready` when the server accepted it.
  function openStream(url, startMessage, onStatus) {
    const s = { ws: null, ready: false, failed: null, result: null, pending: [] };
    const absolute = new URL(url, global.location.href);
    absolute.protocol = absolute.protocol === "https:" ? "wss:" : "ws:";
    s.done = new Promise((resolve, reject) => {
      let ws;
      try {
        ws = new WebSocket(absolute.href);
      } catch (err) {
        s.failed = err;
        resolve(null);
        return;
      }
      s.ws = ws;
      ws.binaryType = "arraybuffer";
      ws.onopen = () => ws.send(JSON.stringify(startMessage));
      ws.onmessage = (e) => {
        const m = JSON.parse(e.data);
        if (m.type === "ready") {
          s.ready = true;
          for (const block of s.pending) ws.send(block);
          s.pending = [];
        } else if (m.type === "status") {
          onStatus(m.status, m.ahead || 0);
        } else if (m.type === "result") {
          resolve(m);
        } else if (m.type === "error") {
          reject(serverError(m, "the recognizer failed"));
        }
      };
      // Closed before an answer: before "ready" the stream was not possible (the page
      // then uploads the WAV); after it, the connection was lost.
      ws.onclose = () => {
        if (!s.ready) { s.failed = new Error("the stream was not accepted"); resolve(null); }
        else reject(new Error("the connection to the recognizer was lost"));
      };
    });
    s.done.catch(() => {}); // handled by stop()
    s.send = (block) => {
      if (s.failed || !s.ws) return;
      if (s.ready && s.ws.readyState === WebSocket.OPEN) s.ws.send(block);
      else s.pending.push(block);
    };
    s.stop = () => {
      if (s.ready && s.ws.readyState === WebSocket.OPEN) s.ws.send(JSON.stringify({ type: "stop" }));
    };
    s.cancel = () => { if (s.ws) s.ws.close(); };
    return s;
  }

  // options: maxSeconds (stop by itself after this long, calling onAutoStop), onLevel(x), onStatus(state, detail).
  function createRecorder(options = {}) {
    const onLevel = options.onLevel || (() => {});
    const onStatus = options.onStatus || (() => {});
    const r = { context: null, stream: null, node: null, chunks: [], timer: null, recording: false,
                live: null, block: [], blockLength: 0 };

    function sendBlock() {
      if (!r.live || r.blockLength === 0) return;
      const all = new Float32Array(r.blockLength);
      let o = 0;
      for (const c of r.block) { all.set(c, o); o += c.length; }
      r.block = []; r.blockLength = 0;
      r.live.send(toPcm16(all).buffer);
    }

    function onSamples(samples) {
      r.chunks.push(samples);
      let sum = 0;
      for (let i = 0; i < samples.length; i++) sum += samples[i] * samples[i];
      // RMS in dB, -60..0 dB shown as 0..1.
      const db = 10 * Math.log10(sum / samples.length + 1e-12);
      onLevel(Math.max(0, Math.min(1, (db + 60) / 60)));
      if (r.live) {
        r.block.push(samples);
        r.blockLength += samples.length;
        if (r.blockLength >= BLOCK) sendBlock();
      }
    }

    // stream: {url, startMessage} to stream to the server while recording.
    r.start = async function start(stream = null) {
      const media = await navigator.mediaDevices.getUserMedia({
        audio: { channelCount: 1, echoCancellation: false, noiseSuppression: false, autoGainControl: false },
      });
      let context;
      try {
        context = new AudioContext({ sampleRate: STREAM_RATE });
      } catch (err) {
        context = new AudioContext(); // this browser records at its own rate only: no stream, a WAV
      }
      let source;
      try {
        source = context.createMediaStreamSource(media);
      } catch (err) {  // e.g. a browser that cannot resample the microphone to 16 kHz
        await context.close();
        context = new AudioContext();
        source = context.createMediaStreamSource(media);
      }
      await context.audioWorklet.addModule("/static/recorder-worklet.js");
      const node = new AudioWorkletNode(context, "recorder-processor");
      const mute = context.createGain();
      mute.gain.value = 0;
      const live = stream && context.sampleRate === STREAM_RATE && "WebSocket" in global ?
        openStream(stream.url, { ...stream.startMessage, sample_rate: STREAM_RATE }, onStatus) : null;
      Object.assign(r, { context, stream: media, node, chunks: [], recording: true, live, block: [], blockLength: 0 });
      node.port.onmessage = (e) => onSamples(e.data);
      source.connect(node).connect(mute).connect(context.destination);
      onStatus("recording", 0);
      if (options.maxSeconds) {
        r.timer = setTimeout(() => { if (options.onAutoStop) options.onAutoStop(); }, options.maxSeconds * 1000);
      }
    };

    // Resolves to {result, wav, streamed}: result is the server's answer to the stream, or null.
    r.stop = async function stop() {
      if (!r.recording) return null;
      clearTimeout(r.timer);
      const { context, stream, node, chunks, live } = r;
      node.port.onmessage = null;
      sendBlock();
      Object.assign(r, { context: null, stream: null, node: null, chunks: [], recording: false, live: null });
      if (live) live.stop();
      onLevel(0);
      onStatus("sending", 0);
      stream.getTracks().forEach((t) => t.stop());
      const rate = context.sampleRate;
      context.close();
      const wav = encodeWav(chunks, rate);
      const answer = live ? await live.done : null;
      if (answer) onStatus("done", 0);
      return { result: answer ? answer.result : null, timings: answer ? answer.timings : null, wav,
               streamed: Boolean(answer) };
    };

    // Stop without sending anything.
    r.cancel = async function cancel() {
      if (!r.recording) return;
      clearTimeout(r.timer);
      const { context, stream, node, live } = r;
      node.port.onmessage = null;
      Object.assign(r, { context: null, stream: null, node: null, chunks: [], recording: false, live: null });
      if (live) live.cancel();
      onLevel(0);
      stream.getTracks().forEach((t) => t.stop());
      await context.close();
    };

    return r;
  }

  // POST a WAV to url (multipart: the audio and the other fields); the JSON answer.
  async function uploadWav(url, blob, fields = {}, filename = "recording.wav") {
    const form = new FormData();
    form.append("audio", blob, filename);
    for (const [k, v] of Object.entries(fields)) form.append(k, v);
    const response = await fetch(url, { method: "POST", body: form });
    const body = await response.json();
    if (!response.ok) throw serverError(body, `${response.status} ${response.statusText}`);
    return body;
  }

  // Is the focus in a place where the space bar types (a text field, a select, contenteditable)?
  function typing(target) {
    if (!target || !target.tagName) return false;
    if (target.isContentEditable) return true;
    const tag = target.tagName.toLowerCase();
    if (tag === "textarea" || tag === "select") return true;
    if (tag !== "input") return false;
    return !["button", "checkbox", "radio", "range", "submit", "reset", "file", "color", "image"]
      .includes((target.type || "text").toLowerCase());
  }

  // Space bar down -> down(), up -> up(); not while typing. Returns a function that unbinds.
  function bindPushToTalk(down, up, target = global.document) {
    let held = false;
    const onDown = (e) => {
      if (e.code !== "Space" || typing(e.target) || e.ctrlKey || e.metaKey || e.altKey) return;
      e.preventDefault(); // no page scroll, no click on a focused button
      if (e.repeat || held) return;
      held = true;
      down();
    };
    const onUp = (e) => {
      if (e.code !== "Space" || !held) return;
      e.preventDefault();
      held = false;
      up();
    };
    target.addEventListener("keydown", onDown);
    target.addEventListener("keyup", onUp);
    return () => { target.removeEventListener("keydown", onDown); target.removeEventListener("keyup", onUp); };
  }

  global.LangbootVoice = { createRecorder, uploadWav, bindPushToTalk, encodeWav, STREAM_RATE };
})(window);
