"""Spoken instructions end to end: espeak-ng speaks, pocketsphinx hears, the model acts."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from langboot.cli import app
from langboot.speech import EspeakSynthesizer, write_wav
from tests.helpers import cli_json

runner = CliRunner()


@pytest.fixture(scope="module")
def model_file(shared_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("audio") / "model.json"
    r = runner.invoke(app, ["learn", "--data", str(shared_data), "-o", str(out)])
    assert r.exit_code == 0, r.output
    return out


def speak(tmp_path, text: str, voice: str = "en-us+m3"):
    audio = EspeakSynthesizer(voice=voice).synthesize(text)
    path = tmp_path / "instruction.wav"
    write_wav(path, audio)
    return path


def test_spoken_instruction_is_rescored_in_context_and_followed(espeak, pocketsphinx, model_file, tmp_path):
    wav = speak(tmp_path, "the robot rises the yellow ball")
    d = cli_json("instruct", "--model", model_file, "-O", "green2 small box", "-O", "yellow medium circle",
                 "--audio", wav)
    assert d["nbest"] and abs(sum(h["p"] for h in d["nbest"]) - 1) < 1e-9
    scores = {h["words"]: h["score"] for h in d["rescored"]["hypotheses"]}
    assert d["rescored"]["best"] == max(scores, key=scores.get)
    assert {"rises", "yellow", "ball"} <= set(d["words"])
    best = d["choices"][0]
    assert (best["action"], best["object"]) == ("grasp", "yellow medium circle")


def test_spoken_impossible_instruction_is_not_a_crash(espeak, pocketsphinx, model_file, tmp_path):
    wav = speak(tmp_path, "the robot rolls the small cube", voice="en-us+f3")
    d = cli_json("instruct", "--model", model_file, "-O", "green2 small box", "--audio", wav)
    assert d["impossible"] is True
    assert all(h["score"] == 0 for h in d["rescored"]["hypotheses"])


def test_bad_audio_is_a_clear_error(model_file, tmp_path):
    bad = tmp_path / "broken.wav"
    bad.write_bytes(b"RIFF....WAVEfmt garbage")
    r = runner.invoke(app, ["instruct", "--model", str(model_file), "-O", "green2 small box", "--audio", str(bad)])
    assert r.exit_code == 2
    assert "broken.wav" in r.output
    r = runner.invoke(app, ["instruct", "--model", str(model_file), "-O", "green2 small box",
                            "--audio", str(bad), "grasps"])
    assert r.exit_code == 2 and "not both" in r.output


def test_lattice_control_and_long_audio(espeak, pocketsphinx, model_file, tmp_path):
    """``--no-lattice`` answers from the 1-best; audio over max_lattice_seconds gets no lattice and says so,
    and a recording over max_audio_seconds is refused at once, before any decoding."""
    import numpy as np

    wav = speak(tmp_path, "the robot rises the yellow ball")
    args = ["instruct", "--model", str(model_file), "-O", "yellow medium circle", "--audio", str(wav), "--json"]
    d = json.loads(runner.invoke(app, args + ["--no-lattice"]).stdout)["result"]
    assert len(d["nbest"]) == 1 and d["note"] is None
    r = runner.invoke(app, args, env={"LANGBOOT_MAX_LATTICE_SECONDS": "0.5"})
    d = json.loads(r.stdout)["result"]
    assert len(d["nbest"]) == 1 and "max_lattice_seconds" in d["note"]
    audio = EspeakSynthesizer(voice="en-us+m3").synthesize("the robot rises the yellow ball")
    long = tmp_path / "long.wav"
    write_wav(long, np.tile(audio, int(np.ceil(180 * 16000 / audio.size)))[: 180 * 16000])
    r = runner.invoke(app, args[:-2] + [str(long)])
    assert r.exit_code == 2 and "max_audio_seconds" in r.output
