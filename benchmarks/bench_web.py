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

Side by side, in the same run: the library call that the text endpoint makes
(:func:`langboot.tasks.follow_instruction`, in this process, on the same tables and
instructions) and the health probe; the report gives text latency as ratios of both.

Run: ``.venv/bin/python benchmarks/bench_web.py [--clients 50] [--duration 60] [--json]``.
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


def _start_server(asr_workers: int) -> tuple[subprocess.Popen, str, Path]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = Path(tempfile.mkstemp(prefix="bench-web-", suffix=".log")[1])
    with open(log, "wb") as fh:
        proc = subprocess.Popen([LANGBOOT, "serve", "--port", str(port), "--asr-workers", str(asr_workers)],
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
    ap.add_argument("--json", action="store_true", help="Print one JSON object.")
    args = ap.parse_args(argv)

    tables = _tables(64, args.seed)
    audio = _spoken(tables)
    library = _library_ms(tables, args.seed)
    proc, url, log = _start_server(args.asr_workers)
    try:
        # Warm-up: every kind of request once (the recognizer is warmed at start-up).
        asyncio.run(_phase(url, proc.pid, 2, 0.5, 3.0, args.seed, tables, audio))
        phases = [asyncio.run(_phase(url, proc.pid, n, args.audio_share, duration, args.seed + k, tables, audio))
                  for k, (n, duration) in enumerate(((args.goal_clients, args.goal_duration),
                                                     (args.clients, args.duration)), start=1)]
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    result = {"library_follow_instruction": library, "phases": phases, "cpus": os.cpu_count(),
              "asr_workers": args.asr_workers, "audio_share": args.audio_share}
    failed = any(p["errors"] or p["lost"] for p in phases)
    if args.json:
        print(json.dumps(result, indent=1))
        return int(failed)
    print(f"machine: {os.cpu_count()} CPUs; library follow_instruction in-process: "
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
