"""sceneman: semantic scene manipulation from spatial relations learned from demonstrations."""

__version__ = "0.1.0"
