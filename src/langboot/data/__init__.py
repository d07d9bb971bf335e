"""Schemas, datasets and the authors' file layout."""

from langboot.data.dataset import Dataset
from langboot.data.instructions import Instructions
from langboot.data.io import (
    Corpus,
    Experiments,
    read_bag_dataset,
    read_corpus,
    read_experiments,
    read_instructions,
    read_schema,
    write_bag_dataset,
    write_corpus,
    write_experiments,
    write_instructions,
    write_schema,
)
from langboot.data.schema import (
    AFFORDANCE_NODES,
    NON_STOCHASTIC_NODES,
    OBJECT_FEATURES,
    QUERY_NODES,
    Schema,
    Variable,
)
from langboot.data.vocabulary import PAPER_VOCABULARY, tokenize

__all__ = [
    "AFFORDANCE_NODES",
    "NON_STOCHASTIC_NODES",
    "OBJECT_FEATURES",
    "QUERY_NODES",
    "PAPER_VOCABULARY",
    "Corpus",
    "Dataset",
    "Experiments",
    "Instructions",
    "Schema",
    "Variable",
    "read_bag_dataset",
    "read_corpus",
    "read_experiments",
    "read_instructions",
    "read_schema",
    "tokenize",
    "write_bag_dataset",
    "write_corpus",
    "write_experiments",
    "write_instructions",
    "write_schema",
]
