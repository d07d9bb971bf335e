"""`langboot speech say` writes real espeak-ng speech that the recognizer hears back."""

from __future__ import annotations

import soundfile as sf
from typer.testing import CliRunner

from langboot.cli import app

runner = CliRunner()


def test_say_writes_16k_mono_wav_that_listen_recognizes(espeak, pocketsphinx, tmp_path):
    out = tmp_path / "say.wav"
    # A sentence both voices get right here (measured), said with the f3 voice.
    r = runner.invoke(app, ["speech", "say", "he touched the blue sphere", "-o", str(out), "--voice", "en-us+f3"])
    assert r.exit_code == 0, r.output
    info = sf.info(out)
    assert (info.samplerate, info.channels) == (16000, 1) and info.duration > 0.5
    r = runner.invoke(app, ["listen", str(out), "--no-lattice"])
    assert r.exit_code == 0, r.output
    heard = r.stdout.split("heard:")[1].split("(")[0].split()
    assert len({"he", "touched", "blue", "sphere"} & set(heard)) >= 3, heard


def test_say_rejects_empty_text_and_unknown_voice(espeak, tmp_path):
    r = runner.invoke(app, ["speech", "say", "  ", "-o", str(tmp_path / "a.wav")])
    assert r.exit_code == 2 and "text is empty" in r.output
    r = runner.invoke(app, ["speech", "say", "hello", "-o", str(tmp_path / "b.wav"), "--voice", "en-us+zz"])
    assert r.exit_code == 2 and "no voice variant 'zz'" in r.output
    assert not (tmp_path / "a.wav").exists() and not (tmp_path / "b.wav").exists()
