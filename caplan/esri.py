"""Deprecated: moved to ``caplan.io.esri``; this alias stays for one release."""

import warnings

from caplan.io.esri import *  # noqa: F403
from caplan.io.esri import __all__  # noqa: F401

warnings.warn(
    "caplan.esri moved to caplan.io.esri; the old path goes away in the next release",
    DeprecationWarning,
    stacklevel=2,
)
