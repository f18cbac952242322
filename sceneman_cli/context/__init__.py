"""Scene context (seed 001): qualitative calculi, the metric (SM) and qualitative (QSR) context models that
relabel an unreliable classifier's objects, the KTH-3D-TOTAL reader and the paper's experiments."""
