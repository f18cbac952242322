"""Placement: sample candidates from a relation model, filter the infeasible ones, select one (Sec. V-C)."""
