"""Data collection from a camera (Sec. V-A): intrinsics, markers, detection, calibration, recording."""


def opencv():
    """cv2, with OpenCV's own logger silenced: its ``[ WARN:0@…]`` and ``[ERROR:0@…]`` lines would reach
    stderr before (and besides) the one line that says what went wrong."""
    import cv2

    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    return cv2


def load_yaml_file(path):
    """A YAML document (see ``fileio.load_yaml``); a number of thousands of digits, which Python refuses to
    convert, is one line naming the file too."""
    from sceneman_cli.errors import InputError
    from sceneman_cli.fileio import display_name, load_yaml

    try:
        return load_yaml(path)
    except ValueError as exc:  # e.g. a 5000-digit integer, or a date such as 2024-13-45
        reason = str(exc).split(";")[0]
        raise InputError(f"{display_name(path)}: invalid YAML: {reason}") from None
