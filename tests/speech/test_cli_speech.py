"""`langboot speech build`, `langboot speech score` and `langboot listen`, run for real."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from langboot.cli import app
from langboot.speech import EspeakSynthesizer, write_wav

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.mark.shared
def test_build_then_score(espeak, pocketsphinx, shared_data, tmp_path):
    out = tmp_path / "out"
    r = run("speech", "build", "--data", shared_data, "-o", out, "--limit", 4, "-j", 1)
    assert r.exit_code == 0, r.output
    assert "4 utterances (4 computed, 0 from cache)" in r.stdout
    assert "word accuracy" in r.stdout
    assert (out / "data" / "sent-all_langboot_aff_bag.txt").exists()
    r = run("speech", "build", "--data", shared_data, "-o", out, "--limit", 4, "-j", 1)
    assert "(0 computed, 4 from cache)" in r.stdout
    r = run("speech", "score", "--data", shared_data, "--build", out)
    assert r.exit_code == 0, r.output
    for text in ("paper", "83.9%", "82.7%", "authors", "82.3%", "paired to the labels", "langboot", "en-us+m3"):
        assert text in r.stdout


def test_listen_prints_words_nbest_and_confidences(espeak, pocketsphinx, tmp_path):
    wav = tmp_path / "say.wav"
    write_wav(wav, EspeakSynthesizer(snr_db=30).synthesize("the robot grasps the green ball"))
    r = run("listen", wav, "--n-best", 3)
    assert r.exit_code == 0, r.output
    assert "heard:" in r.stdout and "grasps" in r.stdout
    assert "N-best" in r.stdout and "word confidences" in r.stdout


def test_listen_bad_file_is_a_clear_error_not_a_traceback(pocketsphinx, tmp_path):
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"garbage" * 10)
    r = run("listen", bad)
    assert r.exit_code == 2
    assert "not a readable WAV/FLAC" in r.output
    assert "Traceback" not in r.output


def test_build_bad_data_folder_is_a_clear_error(tmp_path):
    r = run("speech", "build", "--data", tmp_path / "nope", "-o", tmp_path / "out")
    assert r.exit_code == 2
    assert "data folder not found" in r.output


@pytest.mark.shared
def test_score_json_on_the_authors_files(shared_data):
    from tests.helpers import cli_json

    d = cli_json("speech", "score", "--data", shared_data)
    assert set(d) == {"paper", "authors"}
    assert round(d["authors"]["bag_correct"], 3) == 0.823
    assert d["authors"]["word_accuracy"] is None
