"""A prior whose pseudo counts overflow a float is refused, not fitted into all-zero tables."""

from __future__ import annotations

import numpy as np
import pytest

from langboot import limits
from langboot.bn import Prior, WordAffordanceModel
from tests.helpers import tiny_dataset


@pytest.mark.parametrize("text", ["dirichlet:1e308", "dirichlet:1e301", "dirichlet:1.7e308"])
def test_a_dirichlet_prior_that_overflows_is_refused(text):
    with pytest.raises(ValueError, match="strength of Prior is too large.*overflow a float"):
        Prior.parse(text)
    with pytest.raises(ValueError, match="word_prior of WordAffordanceModel.*too large"):
        WordAffordanceModel(word_prior=text).fit(tiny_dataset(n=200))


def test_the_largest_strength_allowed_fits_finite_tables():
    ds = tiny_dataset(n=200)
    # the bound follows max_table_size: the pseudo counts of any table within it add up to a finite number
    largest = 1.7976931348623157e308 / (2 * limits.get("max_table_size"))
    model = WordAffordanceModel(word_prior=Prior.dirichlet(largest)).fit(ds)
    for w in model.schema_.word_names:
        cpt = model.network_.cpts[w]
        assert np.isfinite(cpt).all()
        np.testing.assert_allclose(cpt.sum(axis=-1), 1.0)  # all-zero rows were the bug
        np.testing.assert_allclose(cpt, 0.5)  # a pseudo count that swamps every count: uniform
    with limits.override(max_table_size=2**10):
        Prior.dirichlet(1e304)  # smaller tables allow larger pseudo counts
