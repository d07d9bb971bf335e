"""Export to the Bayesian Interchange Format (BIF 0.15), readable by pgmpy and pyAgrum."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np

from langboot._io import write_text_atomic
from langboot.bn.network import BayesNet

_SAFE = re.compile(r"[^A-Za-z0-9_]")


def _ident(name: str) -> str:
    """BIF identifiers: letters, digits and underscores; ``-`` (absent word) -> ``absent``."""
    if name == "-":
        return "absent"
    s = _SAFE.sub("_", name)
    return s if s and not s[0].isdigit() else f"v_{s}"


def to_bif(net: BayesNet, name: str = "langboot") -> str:
    """BIF text of ``net``.

    Value ``-`` of word nodes is written ``absent``. All-zero CPT rows (parent
    configurations never seen, with maximum-likelihood word CPTs) are written as they
    are: they are part of the model.
    """
    lines = [f"network {_ident(name)} {{", "}"]
    for v in net.schema:
        vals = ", ".join(_ident(x) for x in v.values)
        lines += [
            f"variable {_ident(v.name)} {{",
            f"  type discrete [ {v.cardinality} ] {{ {vals} }};",
            "}",
        ]
    for node, ps in net.structure:
        cpt = net.cpts[node]
        if not ps:
            lines += [
                f"probability ( {_ident(node)} ) {{",
                "  table " + ", ".join(repr(float(x)) for x in cpt) + ";",
                "}",
            ]
            continue
        lines.append(f"probability ( {_ident(node)} | {', '.join(_ident(p) for p in ps)} ) {{")
        pvals = [net.schema[p].values for p in ps]
        for combo in itertools.product(*(range(len(v)) for v in pvals)):
            row = cpt[combo]
            labels = ", ".join(_ident(pvals[k][i]) for k, i in enumerate(combo))
            lines.append(f"  ({labels}) " + ", ".join(repr(float(x)) for x in np.asarray(row)) + ";")
        lines.append("}")
    return "\n".join(lines) + "\n"


def write_bif(net: BayesNet, path: str | Path, name: str = "langboot") -> None:
    """Write ``net`` as a BIF file (see :func:`to_bif`), atomically.

    Parameters
    ----------
    net : BayesNet
    path : path-like
    name : str
        The network's name in the file.
    """
    write_text_atomic(path, to_bif(net, name))
