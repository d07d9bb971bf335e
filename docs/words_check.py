"""How well base forms are understood: the exact disjunction against single family members.

For every verb lemma and every object of a table, the instruction "<verb> the <size>
<colour> <noun>" (every object of the table named so that exactly one fits) is followed
with the model, reading the verb (a) as "at least one form of its family was said"
(langboot's reading, docs/language.md), (b) as each single member of the family, and
(c) as unknown (the reading before the lexicon). Prints the share of instructions whose
best (action, object) is the verb's action on the named object.

    PYTHONPATH=src python docs/words_check.py [MODEL.json | N_EXPERIMENTS N_DESCRIPTIONS]

Without a model file, the model is learned from the generated world (by default 254
experiments, 5 descriptions each, seed 0).
"""

from __future__ import annotations

import sys

from langboot.bn import WordAffordanceModel
from langboot.bn.model import WordEvidence
from langboot.data import lexicon
from langboot.tasks import follow_instruction
from langboot.tasks.instruct import _per_object
from langboot.tasks.objects import TableObject

TABLE = ["yellow small circle", "green1 big box", "blue medium box", "green2 small box", "yellow big box",
         "blue small circle"]


def _name(o: TableObject) -> str:
    size = lexicon.SIZE_WORDS[o.value("Size")]
    return " ".join(w for w in (size, lexicon.COLOR_WORDS[o.value("Color")], lexicon.NOUNS[o.value("Shape")][0]) if w)


def main() -> None:
    if len(sys.argv) == 2:
        model = WordAffordanceModel.load(sys.argv[1])
    else:
        from langboot.language.describer import describe_experiments
        from langboot.world import simulate

        n, d = (int(sys.argv[1]), int(sys.argv[2])) if len(sys.argv) == 3 else (254, 5)
        sim = simulate(n, seed=0)
        model = WordAffordanceModel().fit(describe_experiments(sim.records, d, seed=0).dataset())
    objs = [TableObject.parse(o, model.schema_) for o in TABLE]
    names = [_name(o) for o in objs]
    fits = [[i for i, n in enumerate(names) if n == name] for name in names]
    feats = [n for n, _ in objs[0].features]
    actions = model.schema_["Action"].values
    score: dict[str, list[int]] = {"disjunction": [0, 0], "worst member": [0, 0], "best member": [0, 0],
                                   "unknown verb": [0, 0]}
    for action, verbs in lexicon.VERBS.items():
        for verb in verbs:
            for k, name in enumerate(names):
                if len(fits[k]) != 1:
                    continue
                text = f"{verb} the {name}"
                r = follow_instruction(model, objs, text)
                ok = r.best is not None and (r.best.action, r.best.object_index) == (action, k)
                score["disjunction"][0] += ok
                score["disjunction"][1] += 1
                members = []
                for w in lexicon.FAMILIES[verb]:
                    ev = model.words(f"{w} the {name}")
                    p = _per_object(model, objs, feats, model.posterior_words(("Action", *feats), ev))[0]
                    o, a = divmod(int(p.argmax()), len(actions))
                    members.append(p.max() > 0 and (actions[a], o) == (action, k))
                for key, val in (("worst member", min(members)), ("best member", max(members))):
                    score[key][0] += val
                    score[key][1] += 1
                ev = WordEvidence.from_text(f"the {name}", model.vocabulary)
                p = _per_object(model, objs, feats, model.posterior_words(("Action", *feats), ev))[0]
                o, a = divmod(int(p.argmax()), len(actions))
                score["unknown verb"][0] += bool((actions[a], o) == (action, k))
                score["unknown verb"][1] += 1
    for key, (ok, n) in score.items():
        print(f"{key:>13}: {ok}/{n} = {ok / n:.3f}")


if __name__ == "__main__":
    main()
