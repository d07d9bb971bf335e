"""`langboot speech say` writes real espeak-ng speech that the recognizer hears back."""

from __future__ import annotations

import soundfile as sf
from typer.testing import CliRunner

from langboot.cli import app

runner = CliRunner()


def test_say_writes_16k_mono_wav_that_listen_recognizes(espeak, pocketsphinx, tmp_path):
    out = tmp_path / "say.wav"
    r = runner.invoke(app, ["speech", "say", "the robot grasps the ball", "-o", str(out), "--voice", "en-us+m3"])
    assert r.exit_code == 0, r.output
    info = sf.info(out)
    assert (info.samplerate, info.channels) == (16000, 1) and info.duration > 0.5
    r = runner.invoke(app, ["listen", str(out), "--no-lattice"])
    assert r.exit_code == 0, r.output
    assert "grasps" in r.stdout and "ball" in r.stdout


def test_say_rejects_empty_text_and_unknown_voice(espeak, tmp_path):
    r = runner.invoke(app, ["speech", "say", "  ", "-o", str(tmp_path / "a.wav")])
    assert r.exit_code == 2 and "text is empty" in r.output
    r = runner.invoke(app, ["speech", "say", "hello", "-o", str(tmp_path / "b.wav"), "--voice", "en-us+zz"])
    assert r.exit_code == 2 and "no voice variant 'zz'" in r.output
    assert not (tmp_path / "a.wav").exists() and not (tmp_path / "b.wav").exists()
