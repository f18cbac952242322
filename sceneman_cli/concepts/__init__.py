"""Multimodal spatial concepts (after "Learning Relationships Between Objects and Places by Multimodal
Spatial Concept with Bag of Objects"): positions, seen objects and place words tied by a Gibbs sampler.

Public surface: :func:`read_steps` / :class:`Step` (the JSONL step format), :class:`SpatialConcepts` (the
estimator) and :func:`load_model`.
"""
