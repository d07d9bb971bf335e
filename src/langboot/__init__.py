"""langboot: a robot bootstraps word meanings from its own manipulation experience.

Implements Salvi, Montesano, Bernardino and Santos-Victor, "Language bootstrapping:
learning word meanings from perception-action association", IEEE TSMC-B 42(3), 2012.
"""

__version__ = "0.1.0"
