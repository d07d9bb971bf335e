"""Load on the web service: concurrent clients sending typed and spoken instructions.

``langboot serve`` (the embedded demo world, the real pocketsphinx recognizer in its
worker process) runs on a free loopback port; the clients run in this process
(asyncio + httpx, one connection each). A client is either a *text* client (posts a
typed instruction on a table of objects, then the next one at once) or an *audio*
client (posts a spoken instruction, a WAV written by espeak-ng, then the next one).
One more client probes ``/api/health`` ten times a second: the server's floor latency
under the same load.

Phases (each bounded in time; requests still in flight at the end are awaited, never
dropped):

1. ``--goal-clients`` clients (default 20) for ``--goal-duration`` s (default 30): the
   goal is a text p95 under 50 ms;
2. ``--clients`` clients (default 50) for ``--duration`` s (default 60).

A fraction ``--audio-share`` of the clients (default 0.2) are audio clients. For every
request the benchmark checks the status (200) and the shape of the JSON answer; any
other outcome is an error, and every request sent must get an answer (``lost`` counts
the ones that did not). The exit status is 1 on any error or lost request.

Then the *voice* phase (``--voice-utterances`` > 0): the page in Debian's headless
Chromium (Playwright), its microphone Chromium's fake capture device playing a 3 s
espeak-ng utterance (``--use-file-for-fake-audio-capture``). A browser client presses
**Record**, waits 3 s, presses **Stop**; the time from the click on Stop to the result on
the page (the heard words written into ``#heard``, in the same task as the verdict) is
measured inside the page (``performance.now()``, a ``MutationObserver``), so
Playwright's own round trips are not counted. First one client, ``--voice-utterances``
times (default 20; the first utterance after start-up is reported on its own), then
``--voice-clients`` browser contexts (default 5) recording at once, in rounds that
start and stop together. Each result says whether the chosen action was the right one
(the only ball on the table).

Side by side, in the same run: the library call that the text endpoint makes
(:func:`langboot.tasks.follow_instruction`, in this process, on the same tables and
instructions) and the health probe; the report gives text latency as ratios of both.

Run: ``.venv/bin/python benchmarks/bench_web.py [--clients 50] [--duration 60] [--json]``;
``--voice-only`` runs the voice phase alone, ``--voice-utterances 0`` skips it.
"""

from __future__ import annotations

import argparse
import asyncio
import io
import json
import os
import socket
import ssl
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import numpy as np

REPO = Path(__file__).resolve().parents[1]
LANGBOOT = str(Path(sys.executable).with_name("langboot"))
INSTRUCTIONS = (
    "the robot picks the ball", "taps the blue box", "baltazar touches the small green cube",
    "grasps the big ball and it rises", "the robot pushes the yellow sphere and it rolls", "rolling",
    "he pokes the box but it is inert", "pick up the green thing please", "sliding the green", "rises the ball",
    "the robot taps the big box and it slides", "touches the medium ball",
)
SPOKEN = ("the robot picks the small ball", "baltazar taps the green box", "the robot touches the blue ball",
          "he pushes the yellow box and it slides")


def percentile(xs: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(xs), q)) if xs else float("nan")


@dataclass
class Tally:
    latencies: dict[str, list[float]] = field(default_factory=lambda: {"text": [], "audio": [], "health": []})
    sent: dict[str, int] = field(default_factory=lambda: {"text": 0, "audio": 0, "health": 0})
    errors: list[str] = field(default_factory=list)


def _tables(n: int, seed: int) -> list[list[str]]:
    from langboot.data.vocabulary import PAPER_AFFORDANCE_VALUES as V

    rng = np.random.default_rng(seed)
    def obj() -> str:
        return f"{rng.choice(V['Color'])} {rng.choice(V['Size'])} {rng.choice(V['Shape'])}"

    return [[obj() for _ in range(5)] for _ in range(n)]


def _cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of a process so far (Linux /proc); 0 if it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _children(pid: int) -> list[int]:
    """Every descendant process (each thread has its own list of the children it started)."""
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids = [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            continue
        for k in kids:
            out += [k, *_children(k)]
    return out


def _cpu(server_pid: int) -> dict[str, float]:
    """CPU seconds of the web process and of its worker processes (the recognizer)."""
    return {"server": _cpu_seconds(server_pid), "workers": sum(_cpu_seconds(c) for c in _children(server_pid))}


def _check(kind: str, response: httpx.Response) -> str | None:
    if response.status_code != 200:
        return f"{kind}: HTTP {response.status_code} {response.text[:200]}"
    body = response.json()
    ok = {"text": lambda b: "choices" in b and "impossible" in b,
          "audio": lambda b: "recognition" in b and "rescored" in b,
          "health": lambda b: b.get("status") == "ok"}[kind](body)
    return None if ok else f"{kind}: unexpected answer {str(body)[:200]}"


# One TLS context for every client (the URLs are plain http://): httpx would otherwise
# load the system's CA certificates once per client, 30 ms of CPU each, on the event
# loop that is timing the other clients' requests at the start of a phase.
_TLS = ssl.create_default_context()


async def _client(kind: str, url: str, until: float, tally: Tally, rng: np.random.Generator,
                  tables: list[list[str]], audio: list[tuple[bytes, list[str]]], pause: float = 0.0) -> None:
    async with httpx.AsyncClient(base_url=url, timeout=180.0, limits=httpx.Limits(max_connections=1),
                                 verify=_TLS) as client:
        while time.monotonic() < until:
            t0 = time.perf_counter()
            tally.sent[kind] += 1
            try:
                if kind == "text":
                    body = {"objects": tables[rng.integers(len(tables))],
                            "instruction": INSTRUCTIONS[rng.integers(len(INSTRUCTIONS))]}
                    r = await client.post("/api/models/demo/instruct", json=body)
                elif kind == "audio":
                    wav, table = audio[rng.integers(len(audio))]
                    r = await client.post("/api/models/demo/speech", files={"audio": ("i.wav", wav, "audio/wav")},
                                          data={"objects": json.dumps(table)})
                else:
                    r = await client.get("/api/health")
            except httpx.HTTPError as exc:
                tally.errors.append(f"{kind}: {type(exc).__name__}: {exc}")
                continue
            dt = time.perf_counter() - t0
            problem = _check(kind, r)
            if problem:
                tally.errors.append(problem)
            else:
                tally.latencies[kind].append(dt)
            if pause:
                await asyncio.sleep(pause)


async def _phase(url: str, server_pid: int, n_clients: int, audio_share: float, duration: float, seed: int,
                 tables: list[list[str]], audio: list[tuple[bytes, list[str]]]) -> dict:
    n_audio = round(n_clients * audio_share)
    tally = Tally()
    rngs = np.random.default_rng(seed).spawn(n_clients + 1)
    t0 = time.perf_counter()
    until = time.monotonic() + duration
    load0 = os.getloadavg()
    cpu0, client0 = _cpu(server_pid), time.process_time()
    tasks = [_client("audio" if k < n_audio else "text", url, until, tally, rngs[k], tables, audio)
             for k in range(n_clients)]
    tasks.append(_client("health", url, until, tally, rngs[-1], tables, audio, pause=0.1))
    await asyncio.gather(*tasks)
    elapsed = time.perf_counter() - t0
    cpu1, client1 = _cpu(server_pid), time.process_time()
    answered = {k: len(v) for k, v in tally.latencies.items()}
    out = {
        "clients": n_clients, "text_clients": n_clients - n_audio, "audio_clients": n_audio,
        "seconds": elapsed, "loadavg_before": load0, "loadavg_after": os.getloadavg(),
        "errors": len(tally.errors), "error_examples": tally.errors[:5],
        "lost": sum(tally.sent.values()) - sum(answered.values()) - len(tally.errors),
        "sent": dict(tally.sent), "answered": answered,
        "requests_per_s": (answered["text"] + answered["audio"]) / elapsed,
        # CPU time does not depend on how busy the machine is (wall-clock latency does).
        "server_cpu_ms_per_request": 1000 * (cpu1["server"] - cpu0["server"]) / max(1, sum(answered.values())),
        "worker_cpu_ms_per_audio": 1000 * (cpu1["workers"] - cpu0["workers"]) / max(1, answered["audio"]),
        "client_cpu_ms_per_request": 1000 * (client1 - client0) / max(1, sum(answered.values())),
    }
    for kind in ("text", "audio", "health"):
        lat = tally.latencies[kind]
        out[kind] = {"n": len(lat), "per_s": len(lat) / elapsed, "p50_ms": 1000 * percentile(lat, 50),
                     "p95_ms": 1000 * percentile(lat, 95), "max_ms": 1000 * max(lat, default=float("nan"))}
    return out


def _library_ms(tables: list[list[str]], seed: int, n: int = 600) -> dict:
    """The text endpoint's library call, in this process, on the same inputs (median, p95)."""
    from langboot.service.registry import demo_models
    from langboot.tasks import follow_instruction

    model = next(m for m in demo_models(seed=0) if m.name == "demo").model
    rng = np.random.default_rng(seed)
    times = []
    for _ in range(n):
        table, text = tables[rng.integers(len(tables))], INSTRUCTIONS[rng.integers(len(INSTRUCTIONS))]
        t0 = time.perf_counter()
        follow_instruction(model, table, text)
        times.append(time.perf_counter() - t0)
    return {"p50_ms": 1000 * percentile(times, 50), "p95_ms": 1000 * percentile(times, 95)}


def _spoken(tables: list[list[str]]) -> list[tuple[bytes, list[str]]]:
    """A WAV (bytes) of each spoken instruction, two espeak-ng voices taking turns, with a table."""
    import soundfile as sf

    from langboot.speech import EspeakSynthesizer

    out = []
    for k, text in enumerate(SPOKEN):
        samples = EspeakSynthesizer(voice=("en-us+m3", "en-us+f3")[k % 2]).synthesize(text)
        buf = io.BytesIO()
        sf.write(buf, np.clip(samples, -1, 1), 16000, format="WAV", subtype="PCM_16")
        out.append((buf.getvalue(), tables[k]))
    return out


# -- the voice phase: Chromium, the fake microphone, Stop -> result on the page ---------
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--autoplay-policy=no-user-gesture-required",
                  "--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream"]
VOICE_SENTENCE = "the robot picks the small ball"
# The table of every voice client: the only ball is object 1.
VOICE_TABLE = ("yellow small circle", "green1 medium box", "blue big box")
RECORD_SECONDS = 3.0

# In the page: press Stop (the record button), resolve when the result is written into
# #heard; the time is taken by the page's own clock.
_STOP_TO_RESULT = """async (timeoutMs) => {
  const heard = document.getElementById('heard');
  heard.textContent = '';
  const done = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error('no result in ' + timeoutMs + ' ms')), timeoutMs);
    const observer = new MutationObserver(() => {
      if (heard.textContent) { observer.disconnect(); clearTimeout(timer); resolve(performance.now()); }
    });
    observer.observe(heard, { childList: true, characterData: true, subtree: true });
  });
  const t0 = performance.now();
  document.getElementById('record').click();
  const t1 = await done;
  return { ms: t1 - t0, heard: heard.textContent,
           verdict: (document.getElementById('verdict') || {}).textContent || '' };
}"""


def _voice_wav(path: Path) -> None:
    """A 3 s WAV of VOICE_SENTENCE (espeak-ng), 0.3 s of silence before it, silence after."""
    import soundfile as sf

    from langboot.speech import EspeakSynthesizer

    speech = np.clip(EspeakSynthesizer(voice="en-us+m3").synthesize(VOICE_SENTENCE), -1, 1)
    n = int(RECORD_SECONDS * 16000)
    lead = int(0.3 * 16000)
    if lead + speech.size > n:
        raise SystemExit(f"the utterance {VOICE_SENTENCE!r} is longer than {RECORD_SECONDS} s")
    samples = np.zeros(n)
    samples[lead:lead + speech.size] = speech
    sf.write(str(path), samples, 16000, subtype="PCM_16")


async def _voice_page(browser, url: str):
    context = await browser.new_context(viewport={"width": 1200, "height": 900})
    page = await context.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    await page.goto(url, wait_until="load")
    await page.wait_for_selector("body[data-ready=true]", timeout=60000)
    # The table, through the page's own controls.
    await page.get_by_role("button", name="Clear table").click()
    for name in VOICE_TABLE:
        color, size, shape = name.split()
        await page.get_by_label("Colour").select_option(color)
        await page.get_by_label("Size").select_option(size)
        await page.get_by_label("Shape").select_option(shape)
        await page.get_by_role("button", name="Add object").click()
    await page.wait_for_function(f"document.querySelectorAll('#objects li').length === {len(VOICE_TABLE)}")
    return context, page, problems


async def _utterance(page, start_at: float) -> dict:
    """Record from ``start_at`` (loop time) for RECORD_SECONDS, press Stop, wait for the result."""
    loop = asyncio.get_running_loop()
    await asyncio.sleep(max(0.0, start_at - loop.time()))
    await page.evaluate("document.getElementById('record').click()")
    await page.wait_for_function("document.getElementById('record').getAttribute('aria-pressed') === 'true'")
    await asyncio.sleep(max(0.0, start_at + RECORD_SECONDS - loop.time()))
    try:
        r = await page.evaluate(_STOP_TO_RESULT, 60000)
    except Exception as exc:  # noqa: BLE001 - a page error is this utterance's outcome, reported
        return {"error": f"{type(exc).__name__}: {str(exc)[:200]}"}
    right = "ball" in r["heard"].split() and "yellow small circle" in r["verdict"]
    # Wait for the page to settle (the table's picture) before the next recording.
    await page.wait_for_function("document.getElementById('record').getAttribute('aria-pressed') !== 'true'")
    await asyncio.sleep(0.3)
    return {"ms": r["ms"], "right": right, "heard": r["heard"]}


def _voice_summary(results: list[dict]) -> dict:
    ok = [r for r in results if "ms" in r]
    ms = [r["ms"] for r in ok]
    return {"n": len(ms), "errors": len(results) - len(ok), "right": sum(r["right"] for r in ok),
            "p50_ms": percentile(ms, 50), "p95_ms": percentile(ms, 95), "max_ms": max(ms, default=float("nan")),
            "error_examples": [r["error"] for r in results if "error" in r][:3],
            "heard_examples": sorted({r["heard"] for r in ok})[:3]}


async def _voice(url: str, wav: Path, utterances: int, n_clients: int, rounds: int) -> dict:
    from playwright.async_api import async_playwright

    chromium = CHROMIUM if Path(CHROMIUM).exists() else None
    async with async_playwright() as p:
        browser = await p.chromium.launch(executable_path=chromium, headless=True,
                                          args=[*CHROMIUM_FLAGS, f"--use-file-for-fake-audio-capture={wav}"])
        try:
            loop = asyncio.get_running_loop()
            context, page, problems = await _voice_page(browser, url)
            first = await _utterance(page, loop.time())
            load0 = os.getloadavg()
            one = [await _utterance(page, loop.time()) for _ in range(utterances)]
            load1 = os.getloadavg()
            await context.close()
            pages = [await _voice_page(browser, url) for _ in range(n_clients)]
            load2 = os.getloadavg()
            many: list[dict] = []
            for _ in range(rounds):
                start = loop.time() + 0.5
                many += await asyncio.gather(*(_utterance(pg, start) for _, pg, _ in pages))
            load3 = os.getloadavg()
            for ctx, _, more in pages:
                problems += more
                await ctx.close()
        finally:
            await browser.close()
    return {"first": first, "one_client": {**_voice_summary(one), "loadavg": [load0, load1]},
            "clients": n_clients, "many_clients": {**_voice_summary(many), "loadavg": [load2, load3]},
            "page_errors": problems[:5], "record_seconds": RECORD_SECONDS, "sentence": VOICE_SENTENCE}


def _print_voice(v: dict) -> None:
    print(f"\nvoice (Chromium, fake microphone, {v['record_seconds']:.0f} s of {v['sentence']!r}); "
          "Stop -> result on the page")
    f = v["first"]
    print(f"  first utterance after start-up: {f.get('ms', float('nan')):.0f} ms {f.get('error', '')}")
    for name, s in (("1 client", v["one_client"]), (f"{v['clients']} clients at once", v["many_clients"])):
        print(f"  {name:<18} n={s['n']:<4} p50 {s['p50_ms']:7.0f} ms   p95 {s['p95_ms']:7.0f} ms   max "
              f"{s['max_ms']:7.0f} ms   right action {s['right']}/{s['n']}   errors {s['errors']}   load average "
              f"{s['loadavg'][0][0]:.2f} -> {s['loadavg'][1][0]:.2f}")
        for e in s["error_examples"]:
            print(f"    error: {e}")
    for e in v["page_errors"]:
        print(f"  {e}")


def _start_server(asr_workers: int, extra: list[str] | None = None) -> tuple[subprocess.Popen, str, Path]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = Path(tempfile.mkstemp(prefix="bench-web-", suffix=".log")[1])
    with open(log, "wb") as fh:
        proc = subprocess.Popen([LANGBOOT, "serve", "--port", str(port), "--asr-workers", str(asr_workers),
                                 *(extra or [])],
                                stdout=fh, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"langboot serve exited with {proc.returncode}:\n{log.read_text()}")
        try:
            if httpx.get(f"{url}/api/health", timeout=2).status_code == 200:
                return proc, url, log
        except httpx.TransportError:
            pass
        time.sleep(0.3)
    proc.terminate()
    raise SystemExit(f"langboot serve did not start in 120 s:\n{log.read_text()}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--goal-clients", type=int, default=20)
    ap.add_argument("--goal-duration", type=float, default=30.0)
    ap.add_argument("--audio-share", type=float, default=0.2)
    ap.add_argument("--asr-workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--voice-utterances", type=int, default=20, help="Utterances of the one voice client (0: none).")
    ap.add_argument("--voice-clients", type=int, default=5)
    ap.add_argument("--voice-rounds", type=int, default=4, help="Rounds of the voice clients recording at once.")
    ap.add_argument("--voice-only", action="store_true", help="Only the voice phase.")
    ap.add_argument("--serve-args", default="", help="More options of langboot serve, e.g. '--asr-nice 0'.")
    ap.add_argument("--json", action="store_true", help="Print one JSON object.")
    args = ap.parse_args(argv)

    tables = _tables(64, args.seed)
    voice = None
    if args.voice_utterances > 0:
        # The voice phase first, on a server that has answered nothing yet: its first
        # utterance is a user's first.
        proc, url, log = _start_server(args.asr_workers, args.serve_args.split())
        try:
            with tempfile.TemporaryDirectory(prefix="bench-voice-") as tmp:
                wav = Path(tmp, "utterance.wav")
                _voice_wav(wav)
                voice = asyncio.run(_voice(url, wav, args.voice_utterances, args.voice_clients, args.voice_rounds))
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    phases: list[dict] = []
    library = None
    if not args.voice_only:
        audio = _spoken(tables)
        library = _library_ms(tables, args.seed)
        proc, url, log = _start_server(args.asr_workers, args.serve_args.split())
        try:
            # Warm-up: every kind of request once (the recognizer is warmed at start-up).
            asyncio.run(_phase(url, proc.pid, 2, 0.5, 3.0, args.seed, tables, audio))
            phases = [asyncio.run(_phase(url, proc.pid, n, args.audio_share, duration, args.seed + k, tables,
                                         audio))
                      for k, (n, duration) in enumerate(((args.goal_clients, args.goal_duration),
                                                         (args.clients, args.duration)), start=1)]
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    result = {"serve_args": args.serve_args, "library_follow_instruction": library, "phases": phases, "voice": voice,
              "cpus": os.cpu_count(),
              "asr_workers": args.asr_workers, "audio_share": args.audio_share}
    failed = any(p["errors"] or p["lost"] for p in phases) or bool(
        voice and (voice["one_client"]["errors"] or voice["many_clients"]["errors"] or "error" in voice["first"]))
    if args.json:
        print(json.dumps(result, indent=1))
        return int(failed)
    print(f"machine: {os.cpu_count()} CPUs; load average now {os.getloadavg()[0]:.2f}")
    if voice is not None:
        _print_voice(voice)
    if library is None:
        return int(failed)
    print(f"\nlibrary follow_instruction in-process: "
          f"p50 {library['p50_ms']:.2f} ms, p95 {library['p95_ms']:.2f} ms")
    for p in phases:
        t, a, h = p["text"], p["audio"], p["health"]
        print(f"\n{p['clients']} clients ({p['text_clients']} text, {p['audio_clients']} audio) for "
              f"{p['seconds']:.1f} s; load average {p['loadavg_before'][0]:.2f} -> {p['loadavg_after'][0]:.2f}")
        print(f"  requests/s {p['requests_per_s']:.1f}   errors {p['errors']}   lost {p['lost']}   "
              f"sent {sum(p['sent'].values())}")
        for name, s in (("text", t), ("audio", a), ("health", h)):
            print(f"  {name:<7} n={s['n']:<6} {s['per_s']:7.1f}/s   p50 {s['p50_ms']:8.1f} ms   "
                  f"p95 {s['p95_ms']:8.1f} ms   max {s['max_ms']:8.1f} ms")
        print(f"  CPU per request: web process {p['server_cpu_ms_per_request']:.2f} ms, client "
              f"{p['client_cpu_ms_per_request']:.2f} ms; recognizer worker per recording "
              f"{p['worker_cpu_ms_per_audio']:.0f} ms")
        print(f"  text p50 / library p50 = {t['p50_ms'] / library['p50_ms']:.1f}x;  "
              f"text p50 / health p50 = {t['p50_ms'] / h['p50_ms']:.2f}x")
        for e in p["error_examples"]:
            print(f"  error: {e}")
    goal = phases[0]["text"]["p95_ms"]
    print(f"\ngoal: text p95 < 50 ms with {args.goal_clients} clients: {goal:.1f} ms -> "
          f"{'met' if goal < 50 else 'NOT met'}")
    return int(failed)


if __name__ == "__main__":
    sys.exit(main())
