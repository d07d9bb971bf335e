// langboot's recorder: the microphone's samples (WebAudio) -> a 16-bit PCM WAV.
// A small module shared by the pages: LangbootVoice.createRecorder(options) gives an
// object with start() and stop() (stop resolves to the WAV as a Blob).
"use strict";

(function (global) {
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

  // options: maxSeconds (stop by itself after this long), onAutoStop (called then).
  function createRecorder(options = {}) {
    const r = { context: null, stream: null, node: null, chunks: [], timer: null, recording: false };

    r.start = async function start() {
      const stream = await navigator.mediaDevices.getUserMedia({
        audio: { channelCount: 1, echoCancellation: false, noiseSuppression: false, autoGainControl: false },
      });
      const context = new AudioContext();
      await context.audioWorklet.addModule("/static/recorder-worklet.js");
      const source = context.createMediaStreamSource(stream);
      const node = new AudioWorkletNode(context, "recorder-processor");
      const mute = context.createGain();
      mute.gain.value = 0;
      Object.assign(r, { context, stream, node, chunks: [], recording: true });
      node.port.onmessage = (e) => r.chunks.push(e.data);
      source.connect(node).connect(mute).connect(context.destination);
      if (options.maxSeconds) {
        r.timer = setTimeout(() => { if (options.onAutoStop) options.onAutoStop(); }, options.maxSeconds * 1000);
      }
    };

    r.stop = async function stop() {
      if (!r.recording) return null;
      clearTimeout(r.timer);
      const { context, stream, node, chunks } = r;
      Object.assign(r, { context: null, stream: null, node: null, chunks: [], recording: false });
      node.port.onmessage = null;
      stream.getTracks().forEach((t) => t.stop());
      const rate = context.sampleRate;
      await context.close();
      return encodeWav(chunks, rate);
    };

    return r;
  }

  global.LangbootVoice = { createRecorder, encodeWav };
})(window);
