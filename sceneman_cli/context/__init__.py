"""Scene context (after "A Comparison of Spatial Relation Models for Scene Understanding"): the metric (SM)
and qualitative (QSR) context models that relabel an unreliable classifier's objects, the traces the
calculi of :mod:`sceneman_cli.qsr` read, the KTH-3D-TOTAL reader and the paper's experiments."""
