"""langboot: a robot bootstraps word meanings from its own manipulation experience.

Implements Salvi, Montesano, Bernardino and Santos-Victor, "Language bootstrapping:
learning word meanings from perception-action association", IEEE TSMC-B 42(3), 2012.

The names in ``__all__`` are the public API; everything else (submodules included) may
change between releases. They are loaded lazily (PEP 562), so ``import langboot`` stays
cheap: numpy and the rest load only when a name is first used. Type checkers and IDEs
read the same names from ``__init__.pyi`` (the stub keeps them out of the run-time import
graph, which the layer contract checks).

Examples
--------
>>> import langboot
>>> "WordAffordanceModel" in dir(langboot)
True
>>> langboot.read_corpus.__module__
'langboot.data.io'
"""

import sys

__version__ = "0.1.0"

# name -> (module, attribute in that module); attribute None: the name is the module itself.
_EXPORTS: dict[str, tuple[str, str | None]] = {
    "Dataset": ("langboot.data", "Dataset"),
    "Schema": ("langboot.data", "Schema"),
    "read_corpus": ("langboot.data", "read_corpus"),
    "WordAffordanceModel": ("langboot.bn.model", "WordAffordanceModel"),
    "evaluate": ("langboot.evaluation", "evaluate"),
    "follow_instruction": ("langboot.tasks.instruct", "follow_instruction"),
    "rescore": ("langboot.tasks.rescore", "rescore"),
    "simulate": ("langboot.world.simulator", "simulate"),
    # The describer's function is named for what it takes (experiments); the short name is the API's.
    "describe": ("langboot.language.describer", "describe_experiments"),
    "limits": ("langboot.limits", None),
    # The iterative learner, and the N-best lists it learns from.
    "IterativeLearner": ("langboot.tasks.iterative", "IterativeLearner"),
    "NBest": ("langboot.tasks.context", "NBest"),
}

__all__ = [
    "Dataset",
    "IterativeLearner",
    "NBest",
    "Schema",
    "WordAffordanceModel",
    "describe",
    "evaluate",
    "follow_instruction",
    "limits",
    "read_corpus",
    "rescore",
    "simulate",
]


def __getattr__(name: str) -> object:
    try:
        module, attribute = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'langboot' has no attribute {name!r}") from None
    __import__(module)
    value = sys.modules[module]
    if attribute is not None:
        value = getattr(value, attribute)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted({*__all__, "__version__"})
