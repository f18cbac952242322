"""Relation models: the catalogue of relations, their reference frames and cylindrical distributions."""
