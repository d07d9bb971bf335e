"""A learner in the authors' layout: :func:`export_learner` and :func:`import_learner`.

An export is a folder that :func:`langboot.data.read_corpus` reads, so ``langboot learn``
and ``langboot report`` run on what people taught::

    config/networkDefinition.txt   the affordance nodes, then every word the active descriptions use
    config/affdata.txt             the experiences (ids 1, 2, ...)
    data/NAME_lab_aff_bag.txt      one row per active description (``lab``: what people said)
    perception/descriptors.txt     the continuous descriptors, when every experience has them
    media/                         pictures, clips and recordings
    teach.json                     everything else: texts, sources, n-best lists, statuses, history

The files are written with :mod:`langboot.data.io`'s writers into a folder that replaces
the old one in one atomic swap (:func:`langboot._io.atomic_directory`). ``teach.json``
makes an import give back the same learner (export, import, export: the same files,
byte for byte). A folder without it (the authors' ``bayesian_net``) imports too: the
experiences from ``affdata.txt``, one description per row of the labeled bag file.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from langboot._io import atomic_directory, read_input_bytes, read_input_json, write_bytes_atomic, write_text_atomic
from langboot.data.dataset import Dataset
from langboot.data.descriptors import PERCEIVED_NODES, Descriptors, read_descriptors, write_descriptors
from langboot.data.io import (
    DATA_DIR,
    EXPERIMENTS,
    NETWORK_DEFINITION,
    Experiments,
    read_corpus,
    write_bag_dataset,
    write_experiments,
    write_schema,
)
from langboot.data.schema import ABSENT, Schema, Variable
from langboot.data.vocabulary import tokenize, word_name_problem
from langboot.errors import DataFormatError, LangbootError
from langboot.store.core import TeachStore, check_name, learner_schema
from langboot.store.errors import DuplicateLearnerError
from langboot.store.records import Description, Learner

#: The file that makes an export a whole learner.
TEACH_JSON = "teach.json"
DESCRIPTORS = Path("perception/descriptors.txt")
FORMAT = "langboot-teach"
FORMAT_VERSION = 1
_EXT = {"image/png": "png", "image/jpeg": "jpg", "image/webp": "webp", "image/gif": "gif", "video/mp4": "mp4",
        "video/webm": "webm", "audio/wav": "wav", "audio/x-wav": "wav", "audio/wave": "wav", "audio/webm": "webm",
        "audio/ogg": "ogg", "audio/flac": "flac", "audio/mpeg": "mp3"}


def bag_name(learner: str) -> str:
    """The bag file's name (without ``_aff_bag.txt``): ``NAME_lab``, the labeled descriptions."""
    return f"{learner}_lab"


def export_schema(learner: Learner, descriptions: Sequence[Description]) -> Schema:
    """The affordance nodes, then the learner's own word nodes, then every other word its descriptions use.

    New words come in first-use order; a token that could not be a word node (an
    affordance node's name, ``-``) is left out, as the bag layout cannot hold it.
    """
    base = learner_schema(learner)
    aff = [base[n] for n in base.affordance_names]
    words = list(base.word_names)
    taken = set(words) | {v.name for v in aff} | {ABSENT}
    for d in descriptions:
        for w in tokenize(d.text):
            if w not in taken and word_name_problem(w) is None:
                taken.add(w)
                words.append(w)
    return Schema(tuple(aff) + tuple(Variable.word(w) for w in words))


def _ext(mime: str | None) -> str:
    return _EXT.get((mime or "").split(";")[0], "bin")


def _iso(t: datetime) -> str:
    return t.isoformat()


def export_learner(store: TeachStore, name: str, root: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write learner ``name`` to the folder ``root`` in the authors' layout (see the module docstring).

    ``root`` must be new, empty, or an earlier export (``force``: anything else is
    moved aside to ``ROOT.orig``, never deleted).

    Returns
    -------
    Path
        The folder, absolute.
    """
    learner = store.learner(name)
    exps = store.experiences(name)
    every = store.descriptions(name, active_only=False)
    active = [d for d in every if d.status == "active"]
    schema = export_schema(learner, active)
    aff = schema.subschema(schema.affordance_names)
    by_id = {e.id: e for e in exps}
    bag = Dataset.from_experiences(schema, [by_id[d.experience_id].record for d in active], [d.text for d in active])
    experiments = Experiments(tuple(str(e.id) for e in exps),
                              Dataset.from_records(aff, ([e.record[n] for n in aff.names] for e in exps)))
    doc_exps: list[dict[str, Any]] = []
    doc_descs: list[dict[str, Any]] = []
    media: dict[str, bytes] = {}
    for e in exps:
        stills = []
        for i in range(e.n_stills):
            data, mime = store.media(name, e.id, f"still{i}")
            file = f"media/experience-{e.id}-still{i}.{_ext(mime)}"
            media[file] = data
            stills.append({"file": file, "type": mime})
        clip = None
        if e.has_clip:
            data, mime = store.media(name, e.id, "clip")
            file = f"media/experience-{e.id}-clip.{_ext(mime)}"
            media[file] = data
            clip = {"file": file, "type": mime}
        doc_exps.append({"id": e.id, "created": _iso(e.created), "action": e.action, "object": e.object,
                         "record": e.record, "truth": e.truth, "event": e.event, "params": e.params,
                         "descriptors": None if e.descriptors is None else {k: list(v) for k, v in
                                                                             e.descriptors.items()},
                         "stills": stills, "clip": clip})
    for d in every:
        audio = None
        if d.has_audio:
            data, mime = store.audio(name, d.id)
            file = f"media/description-{d.id}-audio.{_ext(mime)}"
            media[file] = data
            audio = {"file": file, "type": mime}
        doc_descs.append({"id": d.id, "experience_id": d.experience_id, "created": _iso(d.created), "text": d.text,
                          "source": d.source, "status": d.status, "replaced_by": d.replaced_by,
                          "nbest": None if d.nbest is None else [list(p) for p in d.nbest],
                          "request_id": d.request_id, "version": d.version, "audio": audio})
    bag_file = DATA_DIR / f"{bag_name(name)}_aff_bag.txt"
    doc = {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "learner": {"name": learner.name, "origin": learner.origin, "created": _iso(learner.created),
                    "version": learner.version, "schema": learner.schema, "note": learner.note},
        "files": {"schema": NETWORK_DEFINITION.as_posix(), "experiments": EXPERIMENTS.as_posix(),
                  "descriptions": bag_file.as_posix()},
        "bag_rows": [d.id for d in active],
        "experiences": doc_exps,
        "descriptions": doc_descs,
        "writes": [list(w) for w in store.writes(name)],
    }
    with atomic_directory(Path(root), kind="teach-export", force=force) as tmp:
        write_schema(schema, tmp / NETWORK_DEFINITION)
        write_experiments(experiments, tmp / EXPERIMENTS)
        write_bag_dataset(bag, tmp / bag_file)
        if exps and all(e.descriptors is not None for e in exps):
            feats = {n: np.array([e.descriptors[n] for e in exps if e.descriptors is not None]) for n in
                     PERCEIVED_NODES}
            write_descriptors(Descriptors(feats), experiments.ids, tmp / DESCRIPTORS)
        for file, data in media.items():
            write_bytes_atomic(tmp / file, data)
        write_text_atomic(tmp / TEACH_JSON, json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n")
    return Path(os.path.abspath(root))


def import_learner(store: TeachStore, root: str | os.PathLike[str], *, name: str | None = None,
                   descriptions: str = "labeled") -> Learner:
    """Read a folder in the authors' layout into a new learner.

    With ``teach.json`` (an export): the same learner back, its texts, sources, n-best
    lists, statuses, media and history. Without it (e.g. the authors' ``bayesian_net``):
    the experiences of ``config/affdata.txt`` (and ``perception/descriptors.txt``), and
    one description (source ``"imported"``) per row of the ``descriptions`` bag file, its
    words in schema order. Row ``i`` belongs to experiment ``i mod n`` when every row
    agrees with it (the authors' description-major files); otherwise to the experiment
    with the same affordance values that has the fewest descriptions so far.

    Parameters
    ----------
    name : str, optional
        The new learner's name (default: the exported one, or the folder's name).
    descriptions : str
        ``"labeled"``, ``"recognized"`` or a bag file's name (folders without teach.json).

    Raises
    ------
    DataFormatError
        For a folder that is not in the layout (naming the file and what is wrong).
    DuplicateLearnerError
        When the name is taken; nothing is imported.
    """
    root = Path(root)
    if not root.is_dir():
        raise DataFormatError("expected a folder in the authors' layout (config/, data/)"
                              if root.exists() else "folder not found", path=root)
    doc_path = root / TEACH_JSON
    if os.path.lexists(doc_path):
        doc = read_input_json(doc_path, what="teach export")
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise DataFormatError(f"not a langboot teach export (no \"format\": {FORMAT!r})", path=doc_path)
        if doc.get("format_version") != FORMAT_VERSION:
            raise DataFormatError(f"format_version {doc.get('format_version')!r}; this langboot reads "
                                  f"{FORMAT_VERSION}", path=doc_path)
        try:
            new = name if name is not None else doc["learner"]["name"]
        except (KeyError, TypeError):
            raise DataFormatError("no learner name (learner.name)", path=doc_path) from None
        check_name(new, "name" if name is not None else f"{doc_path}: learner.name")
        return _guarded(store, new, lambda: _import_export(store, root, doc, new, doc_path))
    new = name if name is not None else root.resolve().name
    check_name(new, "name" if name is not None else f"the folder name {new!r} (give --name)")
    return _guarded(store, new, lambda: _import_folder(store, root, new, descriptions))


def _guarded(store: TeachStore, name: str, work: Any) -> Learner:
    """Run an import; if it fails after the learner was made, the half-imported learner is deleted."""
    if name in {x.name for x in store.learners()}:
        raise DuplicateLearnerError(name)
    try:
        return work()
    except DuplicateLearnerError:
        raise  # made by someone else in between: theirs, not ours to delete
    except BaseException:
        if name in {x.name for x in store.learners()}:
            store.delete_learner(name)
        raise


def _media(root: Path, entry: Any, doc_path: Path) -> tuple[bytes, str]:
    if not isinstance(entry, dict) or not isinstance(entry.get("file"), str):
        raise DataFormatError(f"a media entry must be {{\"file\", \"type\"}}; got {str(entry)[:60]}", path=doc_path)
    file = Path(entry["file"])
    if file.is_absolute() or ".." in file.parts:
        raise DataFormatError(f"media file {entry['file']!r} lies outside the folder", path=doc_path)
    return read_input_bytes(root / file, what="media file"), str(entry.get("type") or "application/octet-stream")


def _import_export(store: TeachStore, root: Path, doc: dict, name: str, doc_path: Path) -> Learner:
    try:
        meta = doc["learner"]
        origin, schema, note, created = meta["origin"], meta["schema"], meta["note"], meta["created"]
        created_at = datetime.fromisoformat(created)
    except (KeyError, TypeError, ValueError) as exc:
        raise DataFormatError(f"not a valid teach export (learner: {exc})", path=doc_path) from None
    store.create_learner(name, origin=origin, schema=schema, note=note, created=created_at)
    try:
        with store.batch(name):
            for i, e in enumerate(doc["experiences"], start=1):
                clip, ctype = _media(root, e["clip"], doc_path) if e["clip"] is not None else (None, "video/mp4")
                got = store.add_experience(
                    name, action=e["action"], object=e["object"], record=e["record"], truth=e["truth"],
                    event=e["event"], params=e["params"], descriptors=e["descriptors"],
                    stills=[_media(root, s, doc_path)[0] for s in e["stills"]], clip=clip, clip_type=ctype,
                    created=datetime.fromisoformat(e["created"]))
                if got.id != e["id"] or got.id != i:
                    raise DataFormatError(f"experience ids must be 1, 2, ...; experience {i} has id {e['id']!r}",
                                          path=doc_path)
        descs = {d["id"]: d for d in doc["descriptions"]}
        replaced = {d["replaced_by"]: d["id"] for d in doc["descriptions"] if d["replaced_by"] is not None}
        _replay(store, root, name, doc, doc_path, descs, replaced)
    except DataFormatError:
        raise
    except (KeyError, TypeError, ValueError, LangbootError) as exc:
        what = f"missing field {exc}" if isinstance(exc, KeyError) else str(exc)
        raise DataFormatError(f"not a valid teach export ({what})", path=doc_path) from None
    return store.learner(name)


def _replay(store: TeachStore, root: Path, name: str, doc: dict, doc_path: Path, descs: dict,
            replaced: dict) -> None:
    with store.batch(name):
        for version, kind, did in doc["writes"]:
            d = descs[did]
            if kind == "add":
                audio, atype = _media(root, d["audio"], doc_path) if d["audio"] is not None else (None, None)
                got = store.add_description(
                    name, d["experience_id"], text=d["text"], source=d["source"], audio=audio, audio_type=atype,
                    nbest=d["nbest"], request_id=d["request_id"], created=datetime.fromisoformat(d["created"]))
            elif kind == "correct":
                got = store.correct(name, replaced[did], d["text"], created=datetime.fromisoformat(d["created"]))
            elif kind == "undo":
                got = store.undo_last(name)
            else:
                raise DataFormatError(f"write {version} has the unknown kind {kind!r}", path=doc_path)
            if got.id != did:
                raise DataFormatError(f"write {version} ({kind} of description {did}) does not replay: the "
                                      "history in writes does not match the descriptions", path=doc_path)
    if [list(w) for w in store.writes(name)] != doc["writes"]:
        raise DataFormatError("the history in writes is not numbered 1, 2, ...", path=doc_path)


def _words(schema: Schema, row: np.ndarray) -> str:
    cols = [schema.index(w) for w in schema.word_names]
    return " ".join(schema.names[j] for j in cols if row[j] == 1)


def _import_folder(store: TeachStore, root: Path, name: str, which: str) -> Learner:
    corpus = read_corpus(root)
    if corpus.experiments is None:
        raise DataFormatError("no experiences: an import needs config/affdata.txt", path=root / EXPERIMENTS)
    exps = corpus.experiments
    bag = corpus.get(which)
    bag_file = corpus.file_of(which)
    schema = corpus.schema
    aff = schema.affordance_names
    exp_data = exps.dataset.data
    rows = bag.columns(aff)
    descriptors = None
    if os.path.lexists(root / DESCRIPTORS):
        ids, descriptors = read_descriptors(root / DESCRIPTORS)
        if list(ids) != list(exps.ids):
            raise DataFormatError("perception/descriptors.txt and config/affdata.txt list different experiments",
                                  path=root / DESCRIPTORS)
    n = len(exps.ids)
    if n == 0 and len(bag):
        raise DataFormatError("descriptions but no experiences", path=root / EXPERIMENTS)
    if n and len(bag) % n == 0 and all((rows[i] == exp_data[i % n]).all() for i in range(len(bag))):
        owner = [i % n for i in range(len(bag))]  # description-major: docs/method.md#pairing
    else:
        by_record: dict[tuple[int, ...], list[int]] = {}
        for j, r in enumerate(exp_data):
            by_record.setdefault(tuple(int(x) for x in r), []).append(j)
        count = [0] * n
        owner = []
        for i, r in enumerate(rows):
            cands = by_record.get(tuple(int(x) for x in r))
            if not cands:
                raise DataFormatError("its affordance values are no experiment's in config/affdata.txt",
                                      path=bag_file, line=i + 2)
            j = min(cands, key=lambda c: (count[c], c))
            count[j] += 1
            owner.append(j)
    store.create_learner(name, origin="import", schema=schema, note=f"imported from {root.name}")
    with store.batch(name):
        records = exps.dataset.records()
        for j in range(n):
            rec = dict(zip(exps.dataset.schema.names, records[j], strict=True))
            obj = " ".join(rec[k] for k in ("Color", "Size", "Shape") if k in rec) or exps.ids[j]
            desc = None if descriptors is None else {k: descriptors[k][j].tolist() for k in PERCEIVED_NODES}
            store.add_experience(name, action=rec.get("Action", "-"), object=obj, record=rec, descriptors=desc,
                                 event=f"experiment {exps.ids[j]} of {root.name}")
        for i in range(len(bag)):
            store.add_description(name, owner[i] + 1, text=_words(schema, bag.data[i]) or ABSENT, source="imported")
    return store.learner(name)
