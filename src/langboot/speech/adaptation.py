"""Unsupervised MLLR speaker adaptation, as in the paper (docs/method.md#recognizer).

One transform per speaker, estimated from the recognizer's own first-pass hypotheses
(no transcripts), then used for re-decoding (pocketsphinx's ``mllr`` setting); iterate
by re-estimating from the new hypotheses.

PyPI has no tool to estimate a transform; Debian has them:

* ``sphinx_fe`` (package ``sphinxbase-utils``): MFCC features with the acoustic model's
  own front-end parameters (``feat.params``);
* ``bw`` and ``mllr_solve`` (package ``sphinxtrain``): Baum-Welch statistics over the
  hypotheses, and the MLLR mean transform;
* ``pocketsphinx_mdef_convert`` (package ``pocketsphinx``): the model definition as
  text, which ``bw`` needs.

``bw`` also needs the model's mixture weights, but the PyPI model ships only the
quantised ``sendump``: :func:`mixture_weights_from_sendump` rebuilds them (8-bit
negative log values, 3 streams x 128 codewords x 5126 senones; rows renormalised).

Each iteration re-estimates the transform from the base model's statistics over the
newest hypotheses (``bw`` without a prior transform). Measured here on the authors'
1270 descriptions (voices en-us+m3 / en-us+f3, 150 words/min, pink noise at 25 dB):
word accuracy 84.0% without adaptation, 85.5% after one iteration, 85.5% after two;
on 150 clean en-us+m3 utterances 61.2% -> 86.0% -> 89.6% -> 90.5% (three iterations).
"""

from __future__ import annotations

import hashlib
import shutil
import struct
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from langboot._io import atomic_directory, read_input_bytes, read_input_text, write_bytes_atomic
from langboot.errors import DataFormatError, ExternalToolError
from langboot.speech.audio import write_wav

SPHINXTRAIN_DIR = Path("/usr/lib/sphinxtrain")
ADAPTATION_INSTALL = "apt-get install sphinxtrain sphinxbase-utils pocketsphinx"
#: pocketsphinx's log base, and the shift of its 8-bit mixture weights (SENSCR_SHIFT).
LOG_BASE = 1.0001
SENDUMP_SHIFT = 10


def _tool(name: str) -> str:
    for candidate in (shutil.which(name), SPHINXTRAIN_DIR / name):
        if candidate and Path(candidate).is_file():
            return str(candidate)
    raise ExternalToolError(
        f"{name} is not installed; MLLR adaptation needs it: `{ADAPTATION_INSTALL}`"
    )


def tools_available() -> bool:
    """Whether every Debian tool of the adaptation is installed."""
    try:
        for name in ("sphinx_fe", "bw", "mllr_solve", "pocketsphinx_mdef_convert"):
            _tool(name)
    except ExternalToolError:
        return False
    return True


def _run(cmd: Sequence[str], what: str) -> str:
    proc = subprocess.run(list(cmd), capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        tail = "\n".join((proc.stderr or proc.stdout).strip().splitlines()[-8:])
        raise ExternalToolError(f"{what} failed (exit code {proc.returncode}):\n{tail}")
    return proc.stdout + proc.stderr


def read_sendump(path: str | Path) -> np.ndarray:
    """The quantised mixture weights of a ``sendump`` file.

    Returns
    -------
    ndarray of shape (n_streams, n_codewords, n_senones), uint8
        Negative log values: p = LOG_BASE ** (-q * 2**SENDUMP_SHIFT).
    """
    path = Path(path)
    raw = read_input_bytes(path, what="senone dump")
    pos = 0
    header: list[str] = []

    def int32() -> int:
        nonlocal pos
        (v,) = struct.unpack_from("<i", raw, pos)
        pos += 4
        return v

    while True:
        n = int32()
        if n == 0:
            break
        if not 0 < n < 10_000:
            raise DataFormatError(f"bad header string length {n} at byte {pos - 4}", path=path)
        header.append(raw[pos : pos + n].rstrip(b"\0").decode("ascii", "replace"))
        pos += n
    fields = dict(h.split(" ", 1) for h in header if " " in h)
    if int(fields.get("cluster_count", "0")) != 0:
        raise DataFormatError("clustered sendump files are not supported", path=path)
    n_streams = int(fields.get("feature_count", "3"))
    rows, cols = int32(), int32()
    size = n_streams * rows * cols
    if len(raw) - pos < size:
        raise DataFormatError(
            f"sendump holds {len(raw) - pos} bytes of weights; {n_streams}x{rows}x{cols} needs {size}",
            path=path,
        )
    return np.frombuffer(raw, dtype=np.uint8, count=size, offset=pos).reshape(n_streams, rows, cols)


def mixture_weights_from_sendump(sendump: str | Path, out: str | Path) -> Path:
    """Write a sphinxtrain ``mixture_weights`` file rebuilt from ``sendump``.

    Each senone's weights per stream are dequantised and renormalised to sum to 1. The
    file has the s3 layout that ``bw`` reads: a text header, a byte-order word, the
    dimensions (senones, streams, codewords), the value count, then float32 values.
    """
    q = read_sendump(sendump).astype(np.float64)
    p = np.power(LOG_BASE, -q * 2**SENDUMP_SHIFT)  # (streams, codewords, senones)
    w = np.transpose(p, (2, 0, 1))  # (senones, streams, codewords)
    w /= w.sum(axis=2, keepdims=True)
    n_sen, n_str, n_cw = w.shape
    head = b"s3\nversion 1.0\nendhdr\n" + struct.pack("<I", 0x11223344)
    body = struct.pack("<IIII", n_sen, n_str, n_cw, w.size) + w.astype("<f4").tobytes()
    out = Path(out)
    write_bytes_atomic(out, head + body)
    return out


def prepare_model(model_dir: str | Path, out: str | Path) -> Path:
    """A copy of the acoustic model that ``bw`` can read (text mdef, mixture weights).

    Written once into ``out`` (atomically); reused when it already exists.
    """
    model_dir, out = Path(model_dir), Path(out)
    if (out / "mixture_weights").exists() and (out / "mdef.txt").exists():
        return out
    with atomic_directory(out, kind="acoustic-model") as tmp:
        for name in ("means", "variances", "transition_matrices", "noisedict", "feat.params"):
            shutil.copyfile(model_dir / name, tmp / name)
        _run([_tool("pocketsphinx_mdef_convert"), "-text", str(model_dir / "mdef"), str(tmp / "mdef.txt")],
             "pocketsphinx_mdef_convert")
        mixture_weights_from_sendump(model_dir / "sendump", tmp / "mixture_weights")
    return out


def _front_end_args(feat_params: Path) -> list[str]:
    """sphinx_fe arguments from the model's ``feat.params`` (front-end options only)."""
    keep = {"-lowerf", "-upperf", "-nfilt", "-transform", "-lifter", "-remove_noise",
            "-alpha", "-wlen", "-nfft", "-dither", "-samprate"}
    args = []
    for line in read_input_text(feat_params, what="feat.params").splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] in keep:
            args += parts
    return args


def _feat_option(feat_params: Path, name: str, default: str) -> str:
    for line in read_input_text(feat_params, what="feat.params").splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == name:
            return parts[1]
    return default


def estimate_mllr(
    audio: Sequence[np.ndarray],
    hypotheses: Sequence[Sequence[str]],
    dictionary: str,
    model: str | Path,
    workdir: str | Path,
    out: str | Path,
) -> Path:
    """Estimate one MLLR mean transform from utterances and their hypotheses.

    Parameters
    ----------
    audio : sequence of ndarray
        16 kHz mono samples of one speaker's utterances.
    hypotheses : sequence of word sequences
        What the recognizer heard (unsupervised: no transcripts); empty ones are skipped.
    dictionary : str
        The recognizer's pronunciation dictionary text.
    model : path
        A folder from :func:`prepare_model`.
    workdir : path
        Scratch folder (features, statistics); created if needed.
    out : path
        Where to write the transform.

    Returns
    -------
    Path
        ``out``.
    """
    model, workdir, out = Path(model), Path(workdir), Path(out)
    if len(audio) != len(hypotheses):
        raise ValueError(f"got {len(audio)} utterances but {len(hypotheses)} hypotheses")
    keep = [i for i, h in enumerate(hypotheses) if len(h) > 0]
    if not keep:
        raise ValueError("no utterance has a hypothesis: nothing to adapt to")
    wav_dir, acc_dir = workdir / "wav", workdir / "acc"
    for d in (wav_dir, acc_dir):
        shutil.rmtree(d, ignore_errors=True)
        d.mkdir(parents=True)
    ids = [f"u{i:05d}" for i in keep]
    for uid, i in zip(ids, keep, strict=True):
        write_wav(wav_dir / f"{uid}.wav", audio[i])
    (workdir / "fileids").write_text("".join(f"{u}\n" for u in ids))
    (workdir / "transcription").write_text(
        "".join(f"<s> {' '.join(hypotheses[i])} </s> ({u})\n" for u, i in zip(ids, keep, strict=True))
    )
    (workdir / "vocabulary.dict").write_text(dictionary)
    feat = model / "feat.params"
    _run([_tool("sphinx_fe"), *_front_end_args(feat), "-remove_silence", "no", "-mswav", "yes",
          "-c", str(workdir / "fileids"), "-di", str(wav_dir), "-ei", "wav",
          "-do", str(wav_dir), "-eo", "mfc"], "sphinx_fe")
    cmn = _feat_option(feat, "-cmn", "current")
    _run([
        _tool("bw"), "-hmmdir", str(model), "-moddeffn", str(model / "mdef.txt"),
        "-ts2cbfn", f".{_feat_option(feat, '-model', 'ptm')}.",
        "-feat", _feat_option(feat, "-feat", "1s_c_d_dd"),
        "-svspec", _feat_option(feat, "-svspec", "0-12/13-25/26-38"),
        "-cmn", "current" if cmn == "batch" else cmn, "-agc", _feat_option(feat, "-agc", "none"),
        "-varnorm", _feat_option(feat, "-varnorm", "no"),
        "-dictfn", str(workdir / "vocabulary.dict"), "-fdictfn", str(model / "noisedict"),
        "-ctlfn", str(workdir / "fileids"), "-lsnfn", str(workdir / "transcription"),
        "-cepdir", str(wav_dir), "-cepext", "mfc", "-accumdir", str(acc_dir), "-timing", "no",
    ], "bw")
    tmp_out = workdir / "mllr_matrix"
    _run([_tool("mllr_solve"), "-meanfn", str(model / "means"), "-varfn", str(model / "variances"),
          "-outmllrfn", str(tmp_out), "-accumdir", str(acc_dir)], "mllr_solve")
    write_bytes_atomic(out, read_input_bytes(tmp_out, what="MLLR transform"))
    return out


def adaptation_key(voice: str, texts_and_hypotheses: Sequence[tuple[str, Sequence[str]]],
                   settings: Mapping[str, object]) -> str:
    """Content hash of a transform's inputs (for caching transforms)."""
    h = hashlib.sha256()
    h.update(repr((voice, sorted(settings.items()))).encode())
    for text, hyp in texts_and_hypotheses:
        h.update(text.encode() + b"\x1f" + " ".join(hyp).encode() + b"\x1e")
    return h.hexdigest()
