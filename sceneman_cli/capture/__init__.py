"""Data collection from a camera (Sec. V-A): intrinsics, markers, detection, calibration, recording."""
