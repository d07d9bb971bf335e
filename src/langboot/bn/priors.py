"""Parameter priors of a node's CPT (docs/method.md#parameters)."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Literal


def _largest(cells: int) -> float:
    """The largest per-cell pseudo count whose sum over ``cells`` cells (twice over) stays finite."""
    return sys.float_info.max / (2 * cells)


@dataclass(frozen=True)
class Prior:
    """A Dirichlet prior on each row of a CPT.

    Parameters
    ----------
    kind : {"ml", "bdeu", "dirichlet"}
        ``"ml"``: no prior (maximum likelihood; a parent configuration never seen in
        training gets an all-zero row, as in the paper's reference implementation).
        ``"bdeu"``: pseudo count ``strength / (q * r)`` in every cell (BDeu with
        equivalent sample size ``strength``). ``"dirichlet"``: pseudo count
        ``strength`` in every cell.
    strength : float
        Equivalent sample size (``bdeu``) or per-cell pseudo count (``dirichlet``).
    """

    kind: Literal["ml", "bdeu", "dirichlet"] = "ml"
    strength: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("ml", "bdeu", "dirichlet"):
            raise ValueError(f"the parameter kind of Prior must be 'ml', 'bdeu' or 'dirichlet'; got {self.kind!r}")
        if self.kind != "ml" and not (isinstance(self.strength, (int, float)) and 0 < self.strength < math.inf):
            raise ValueError(f"the parameter strength of Prior must be a finite number > 0; got {self.strength!r}")
        if self.kind == "dirichlet":
            from langboot import limits

            # The pseudo counts of a row (and of any table within the limits) must add up to
            # a finite number: dirichlet:1e308 overflowed into all-zero tables.
            cells = int(limits.get("max_table_size"))
            if not math.isfinite(float(self.strength) * cells * 2):
                raise ValueError(
                    f"the parameter strength of Prior is too large: {self.strength!r} pseudo counts in each of up to "
                    f"{cells} cells (max_table_size) overflow a float; use at most {_largest(cells):.3g}"
                )

    @classmethod
    def ml(cls) -> Prior:
        """No prior: maximum likelihood (the paper's word CPTs, with all-zero rows for unseen configurations)."""
        return cls("ml", 0.0)

    @classmethod
    def bdeu(cls, ess: float = 1.0) -> Prior:
        """BDeu, equivalent sample size ``ess``: pseudo count ``ess / (q * r)`` per cell (paper: affordance CPTs)."""
        return cls("bdeu", float(ess))

    @classmethod
    def dirichlet(cls, alpha: float = 1.0) -> Prior:
        """A pseudo count ``alpha`` in every cell (Laplace smoothing for ``alpha = 1``)."""
        return cls("dirichlet", float(alpha))

    def pseudo_count(self, q, r: int):
        """Pseudo count added to every cell of a CPT with ``q`` rows and ``r`` columns.

        ``q`` may be an array (several parent sets at once).
        """
        if self.kind == "ml":
            return 0.0
        if self.kind == "bdeu":
            return self.strength / (q * r)
        return self.strength

    def to_dict(self) -> dict:
        """``{"kind", "strength"}``, as stored in model files."""
        return {"kind": self.kind, "strength": self.strength}

    @classmethod
    def from_dict(cls, d: dict) -> Prior:
        """The prior of :meth:`to_dict`.

        Examples
        --------
        >>> Prior.from_dict(Prior.bdeu(1.0).to_dict()) == Prior.bdeu(1.0)
        True
        """
        if not isinstance(d, dict):
            raise TypeError(f"a prior must be an object with kind and strength; got {str(d)[:60]}")
        return cls(d["kind"], float(d.get("strength", 0.0)))

    @classmethod
    def parse(cls, text: str) -> Prior:
        """Parse ``"ml"``, ``"bdeu"``, ``"bdeu:2"``, ``"dirichlet:0.5"``."""
        kind, _, value = text.partition(":")
        kind = kind.strip().lower()
        if kind == "ml":
            return cls.ml()
        try:
            strength = float(value) if value else 1.0
        except ValueError:
            raise ValueError(f"prior strength must be a number; got {value!r} in {text!r}") from None
        return cls(kind, strength)  # type: ignore[arg-type]
