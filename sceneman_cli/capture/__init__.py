"""Scenes from a camera (Sec. V-A): intrinsics, markers, detection, calibration. The loop that records
demonstrations with them is :mod:`sceneman_cli.collection.recording`."""


def opencv():
    """cv2, with OpenCV's own logger silenced: its ``[ WARN:0@…]`` and ``[ERROR:0@…]`` lines would reach
    stderr before (and besides) the one line that says what went wrong."""
    import cv2

    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    return cv2
