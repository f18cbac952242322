"""Multimodal spatial concepts (seed 002): positions, seen objects and place words tied by a Gibbs sampler.

Public surface: :func:`read_steps` / :class:`Step` (the JSONL step format), :class:`SpatialConcepts` (the
estimator) and :func:`load_model`.
"""
