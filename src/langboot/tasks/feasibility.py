"""Can the robot do what it is asked? Three verdicts from how likely the words are (docs/refusal.md).

A request is judged by the score S(W, x) of its content words (:mod:`langboot.bn.refusal`)
at the best (action, object) pair on the table, against the threshold calibrated on the
robot's own held-out descriptions:

* **possible**: some pair on the table scores at or above the threshold;
* **impossible here**: none on the table does, but some configuration the robot knows
  (another object) would;
* **impossible**: no configuration at all does: the words contradict the robot's
  experience ("rises" of a big ball).

Each verdict comes with its reason in words, from the robot's experience: the word that
fits worst and how often it was said of such objects ("grasps of big balls: 'rises' in
0 of 195 descriptions").
"""

from __future__ import annotations

import itertools
import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from langboot.bn.refusal import RefusalCalibration, WordLikelihoods, content_words, query_nodes
from langboot.data.lexicon import COLOR_WORDS, INFLECTIONS, NOUNS, VERBS
from langboot.tasks.objects import TableObject

POSSIBLE = "possible"
IMPOSSIBLE_HERE = "impossible here"
IMPOSSIBLE = "impossible"
#: Nothing the model knows was said (only unknown or function words): never carried out.
NOT_UNDERSTOOD = "not understood"
VERDICTS = (POSSIBLE, IMPOSSIBLE_HERE, IMPOSSIBLE, NOT_UNDERSTOOD)
#: The fewest descriptions a reason's count may rest on.
MIN_REASON_DESCRIPTIONS = 5


@dataclass(frozen=True)
class Judgement:
    """The verdict on one request.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    reason : str
        Why, in words.
    score : float
        S(W, x) at the best pair on the table (-inf: impossible; nan: no table given).
    best_score : float
        The best S over every configuration of the query nodes.
    threshold : float
        The calibrated threshold (``RefusalCalibration.threshold``).
    words : tuple of str
        The content words judged.
    weakest_word : str or None
        The word that fits the best pair worst.
    best_anywhere : tuple of (node, value)
        The configuration with the best score (the object and action that would do it).
    best_pair : (action, object_index) or None
        The best pair on the table.
    table_scores : tuple of tuple of float
        S at each object (outer) and action (inner, schema order) on the table.
    """

    verdict: str
    reason: str
    score: float
    best_score: float
    threshold: float
    words: tuple[str, ...]
    weakest_word: str | None = None
    best_anywhere: tuple[tuple[str, str], ...] = ()
    best_pair: tuple[str, int] | None = None
    table_scores: tuple[tuple[float, ...], ...] = ()

    def feasible(self, object_index: int, action_index: int) -> bool:
        """Whether the pair (object, action) on the table scores at or above the threshold."""
        if self.verdict == NOT_UNDERSTOOD:
            return False
        return self.table_scores[object_index][action_index] >= self.threshold

    @property
    def possible(self) -> bool:
        """Whether the robot should carry the request out."""
        return self.verdict == POSSIBLE


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class _Tables:
    """What every judgement of one calibrated model needs, computed once.

    ``twin`` is the smoothed model (:func:`~langboot.bn.refusal.smoothed_model`); ``wl``
    and ``affordance_scores`` come from it. It answers by the contraction whatever the
    model's engine does (the web service's models answer eq. 2 from the core joint):
    a request's scores are the library's to the bit.
    """

    twin: object
    wl: WordLikelihoods
    cal: RefusalCalibration
    network: object
    #: The effect words of each action's usual effects (:func:`afforded`), S of each alone.
    affordance_words: dict[str, list[int]]
    affordance_scores: np.ndarray
    #: The query nodes, and each feature node's value -> index (the nodes after Action).
    nodes: tuple[str, ...]
    codes: tuple[tuple[str, dict[str, int]], ...]

    def object_index(self, schema, obj: TableObject) -> tuple[int, ...]:
        """:func:`_object_index` from the tables (an unknown value raises as ``schema.encode`` does)."""
        if not self.nodes or self.nodes[0] != "Action":
            return _object_index(schema, obj)  # raises
        values = dict(obj.features)
        out = []
        for n, code in self.codes:
            i = code.get(values.get(n))  # type: ignore[arg-type]
            out.append(schema.encode(n, obj.value(n)) if i is None else i)
        return tuple(out)


def _tables(model) -> _Tables:
    cal = model.refusal_
    hit = _CACHE.get(model)
    if hit is None or hit.cal is not cal or hit.network is not model.network_:
        from langboot.data.lexicon import EFFECT_PHRASES, USUAL_EFFECT

        twin = cal.likelihood_model(model)
        wl = WordLikelihoods.of(twin)
        vocab = set(model.vocabulary)
        words = {a: [EFFECT_PHRASES[c][0][-1] for c in sorted(USUAL_EFFECT[a])] for a in USUAL_EFFECT}
        words = {a: [w for w in ws if w in vocab] for a, ws in words.items()}
        needed = sorted({w for ws in words.values() for w in ws})
        S = wl.scores(twin, [(w,) for w in needed]) if needed else np.zeros((0,))
        S.flags.writeable = False
        schema = model.schema_
        nodes = query_nodes(schema)
        codes = tuple((n, {v: i for i, v in enumerate(schema[n].values)}) for n in nodes[1:])
        hit = _Tables(twin, wl, cal, model.network_,
                      {a: [needed.index(w) for w in ws] for a, ws in words.items()}, S, nodes, codes)
        _CACHE[model] = hit
    return hit


def _likelihoods(model) -> tuple[object, WordLikelihoods, RefusalCalibration]:
    t = _tables(model)
    return t.twin, t.wl, t.cal


def is_calibrated(model) -> bool:
    """Whether ``model`` carries a refusal calibration (:meth:`WordAffordanceModel.calibrate_refusal`)."""
    return getattr(model, "refusal_", None) is not None


def request_scores(model, utterances: Sequence[Sequence[str]]) -> np.ndarray:
    """S(W, x) of each utterance at every configuration of the query nodes (calibrated model).

    Returns
    -------
    ndarray of shape (n_utterances, card(Action), card(Color), card(Shape), card(Size))
    """
    twin, wl, _ = _likelihoods(model)
    return wl.scores(twin, utterances)


def _object_index(schema, obj: TableObject) -> tuple[int, ...]:
    """The value indices of an object's features, in the order of the query nodes after Action."""
    nodes = query_nodes(schema)
    if not nodes or nodes[0] != "Action":
        raise ValueError("judging (action, object) pairs needs an Action node in the schema")
    return tuple(schema.encode(n, obj.value(n)) for n in nodes[1:])


def _values(model, x: Sequence[int]) -> dict[str, str]:
    schema = model.schema_
    return {n: schema[n].values[i] for n, i in zip(query_nodes(schema), x, strict=True)}


def describe_objects(values: dict[str, str]) -> str:
    """Words for a group of experiences: ``{"Action": "grasp", "Size": "big"}`` -> "grasps of big objects"."""
    parts = []
    if "Size" in values:
        parts.append(values["Size"])
    if "Color" in values:
        c = values["Color"]
        parts.append({"green1": "light green", "green2": "dark green"}.get(c, COLOR_WORDS.get(c, c)))
    if "Shape" in values:
        s = values["Shape"]
        noun = NOUNS[s][-1] if s in NOUNS else s
        noun = {"ball": "balls", "box": "boxes", "square": "boxes"}.get(noun, noun + "s")
    else:
        noun = "objects"
    phrase = " ".join(parts + [noun])
    if "Action" in values:
        a = values["Action"]
        verb = INFLECTIONS[VERBS[a][0]].present if a in VERBS else a
        return f"{verb} of {phrase}"
    return phrase


def object_phrase(values: dict[str, str]) -> str:
    """One object in words: ``{"Size": "big", "Color": "blue", "Shape": "circle"}`` -> "big blue ball"."""
    return describe_objects({k: v for k, v in values.items() if k != "Action"}) \
        .replace("boxes", "box").replace("balls", "ball").replace("objects", "object")


def _reason_counts(cal: RefusalCalibration, names: Sequence[str], x: Sequence[int],
                   word: str) -> tuple[tuple[str, ...], int, int]:
    """The smallest group of experiences like ``x`` in which ``word`` was said least often."""
    ks = [cal.vocabulary.index(w) for w in word.split("/")]
    best: tuple[float, int, tuple[str, ...], int, int] | None = None
    for r in range(1, len(names) + 1):
        for nodes in itertools.combinations(range(len(names)), r):
            idx = tuple(x[i] if i in nodes else slice(None) for i in range(len(names)))
            n = int(np.asarray(cal.counts[idx]).sum())
            said = int(sum(np.asarray(cal.word_counts[idx + (k,)]).sum() for k in ks))
            if n < MIN_REASON_DESCRIPTIONS:
                continue
            # The lowest rate, then the simplest group, then the most experience behind it.
            key = (said / n, r, tuple(names[i] for i in nodes), said, n)
            if best is None or (key[0], key[1], -key[4]) < (best[0], best[1], -best[4]):
                best = key
    if best is None:
        return (), 0, 0
    return best[2], best[3], best[4]


def judge(model, words: Sequence[str], objects: Sequence[TableObject] | None = None, *,
          groups: Sequence[Sequence[str]] = ()) -> Judgement:
    """Judge a request on a table, or anywhere when ``objects`` is None.

    Parameters
    ----------
    model : WordAffordanceModel
        Fitted and calibrated (:meth:`~langboot.bn.model.WordAffordanceModel.calibrate_refusal`).
    words : sequence of str
        The request's vocabulary words (:meth:`~langboot.bn.model.WordAffordanceModel.words`).
    objects : sequence of TableObject, optional
    groups : sequence of sequence of str
        Word families of which at least one word was said (a form such as "tap" read by
        the lexicon, :class:`~langboot.data.reading.Reading`): each is one item of the request.

    Raises
    ------
    ValueError
        If the model carries no refusal calibration.
    """
    if not is_calibrated(model):
        raise ValueError("this model carries no refusal calibration: call model.calibrate_refusal(dataset) "
                         "with the data it was trained on (langboot learn does)")
    t = _tables(model)
    twin, wl, cal = t.twin, t.wl, t.cal
    groups = tuple(tuple(g) for g in groups)
    cw = content_words([w for w in words if not any(w in g for g in groups)])
    thr = cal.threshold
    if not cw and not groups:
        return Judgement(NOT_UNDERSTOOD, "no word of the request names an action, an object or an effect the "
                         "robot knows", math.nan, math.nan, thr, ())
    # Each item: a word, or a family (said if any of its words was), with its own log p(item | x)
    # and its best over x (a word's is kept: the max of its table).
    pos = wl.positions
    items: dict[str, np.ndarray] = {w: wl.single[pos[w]] for w in cw}
    best_of = {w: float(wl.best[pos[w]]) for w in cw}
    for g in groups:
        key = "/".join(g)
        items[key] = wl.group(twin, g)
        best_of[key] = float(items[key].max())
    never = [k for k, b in best_of.items() if not math.isfinite(b)]
    S = wl.reading_scores(twin, cw, groups)
    flat = int(np.argmax(S))
    x_best = tuple(int(i) for i in np.unravel_index(flat, S.shape))
    best_score = float(S[x_best])
    anywhere = tuple(_values(model, x_best).items())
    if never:
        n_actions = model.schema_["Action"].cardinality
        return Judgement(IMPOSSIBLE, f"the robot never heard {', '.join(repr(w) for w in never)} in its experience",
                         -math.inf, -math.inf, thr, tuple(items), never[0], anywhere,
                         table_scores=tuple((-math.inf,) * n_actions for _ in objects or ()))
    table: tuple[tuple[float, ...], ...] = ()
    rows: list[tuple[float, int, int, int]] = []
    # The pair a reason speaks of: the most probable one, p(x | W) ~ exp(S) p(x).
    post = S + wl.log_prior
    if objects is None:
        score, pair = best_score, None
        x_told = tuple(int(i) for i in np.unravel_index(int(np.argmax(post)), S.shape))
    else:
        schema = model.schema_
        n_actions = schema["Action"].cardinality
        # S and the posterior at (a, f) read from flat lists: the same floats as S[(a,) + f].
        strides = [math.prod(S.shape[k + 1:]) for k in range(S.ndim)]  # of the C-order flat list
        flat_S, flat_post = S.ravel().tolist(), post.ravel().tolist()
        told = []
        for j, o in enumerate(objects):
            f = t.object_index(schema, o)
            base = sum(i * st for i, st in zip(f, strides[1:], strict=True))
            at = [base + a * strides[0] for a in range(n_actions)]
            row = tuple(flat_S[k] for k in at)
            table += (row,)
            rows += [(v, -j, -a, j) for a, v in enumerate(row)]
            told += [(flat_post[k], -j, -a, (a,) + f) for a, k in enumerate(at)]
        top = max(rows)
        score = top[0]
        pair = (schema["Action"].values[-top[2]], top[3])
        x_told = max(told)[3]
    v_told = _values(model, x_told)

    order = list(items)

    def weakest_at(x) -> str:
        return min(order, key=lambda k: (float(items[k][tuple(x)]) - best_of[k], order.index(k)))

    if score >= thr:
        verdict, weakest = POSSIBLE, None
        reason = f"its words fit what the robot has seen: score {score:.2f} >= threshold {thr:.2f}"
    elif best_score >= thr:
        verdict = IMPOSSIBLE_HERE
        weakest = weakest_at(x_told)
        v = dict(anywhere)
        reason = (f"nothing on this table fits (best score {score:.2f} < threshold {thr:.2f}); "
                  f"it would take a {object_phrase(v)}: {v['Action']} it")
    else:
        verdict = IMPOSSIBLE
        weakest = weakest_at(x_told)
        nodes, said, n = _reason_counts(cal, query_nodes(model.schema_), x_told, weakest)
        fit = f"{v_told['Action']} the {object_phrase(v_told)}"
        if n:
            group = describe_objects({k: v for k, v in v_told.items() if k in nodes})
            reason = (f"no action on any object fits all its words; for the likeliest, {fit}, {weakest!r} does "
                      f"not: {group}: {weakest!r} in {said} of {n} descriptions "
                      f"(best score {best_score:.2f} < threshold {thr:.2f})")
        else:
            reason = (f"no action on any object fits all its words; for the likeliest, {fit}, {weakest!r} does "
                      f"not (best score {best_score:.2f} < threshold {thr:.2f})")
    return Judgement(verdict, reason, score, best_score, thr, tuple(items), weakest, anywhere, pair, table)

def afforded(model, objects: Sequence[TableObject]) -> tuple[tuple[bool, ...], ...]:
    """Whether each object (outer) affords each action (inner): the action's usual effect
    (:data:`langboot.data.lexicon.USUAL_EFFECT`, said with its effect word) is possible on it.

    A grasp of an object that never rose when grasped is not afforded. An action whose
    usual effects have no word in the vocabulary counts as afforded.
    """
    schema = model.schema_
    t = _tables(model)
    S, thr = t.affordance_scores, t.cal.threshold
    out = []
    for o in objects:
        f = t.object_index(schema, o)
        row = []
        for ai, a in enumerate(schema["Action"].values):
            ks = t.affordance_words.get(a, [])
            row.append(not ks or max(float(S[(k, ai) + f]) for k in ks) >= thr)
        out.append(tuple(row))
    return tuple(out)
