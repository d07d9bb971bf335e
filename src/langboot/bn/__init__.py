"""Bayesian networks: scores, K2 search, CPTs, exact inference, the word-affordance model."""

from langboot.bn.cpt import estimate_cpt, fit_cpts
from langboot.bn.inference import InferenceEngine, Posterior
from langboot.bn.information import (
    dirichlet_information,
    dirichlet_posteriors,
    expected_information_gain,
    outcome_distribution,
    predictive_entropy,
)
from langboot.bn.k2 import k2_search
from langboot.bn.model import WordAffordanceModel, WordEvidence
from langboot.bn.network import BayesNet
from langboot.bn.priors import Prior
from langboot.bn.scores import bdeu_score, bic_score, family_score, k2_score, log_likelihood
from langboot.bn.structure import Structure

__all__ = [
    "BayesNet",
    "InferenceEngine",
    "Posterior",
    "Prior",
    "Structure",
    "WordAffordanceModel",
    "WordEvidence",
    "bdeu_score",
    "bic_score",
    "dirichlet_information",
    "dirichlet_posteriors",
    "estimate_cpt",
    "expected_information_gain",
    "family_score",
    "fit_cpts",
    "k2_score",
    "k2_search",
    "log_likelihood",
    "outcome_distribution",
    "predictive_entropy",
]
