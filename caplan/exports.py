"""Deprecated: moved to ``caplan.io.exports``; this alias stays for one release."""

import warnings

from caplan.io.exports import *  # noqa: F403
from caplan.io.exports import __all__  # noqa: F401

warnings.warn(
    "caplan.exports moved to caplan.io.exports; the old path goes away in the next release",
    DeprecationWarning,
    stacklevel=2,
)
