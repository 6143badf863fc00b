"""Deprecated: moved to ``caplan.io.rosmap``; this alias stays for one release."""

import warnings

from caplan.io.rosmap import *  # noqa: F403
from caplan.io.rosmap import __all__  # noqa: F401

warnings.warn(
    "caplan.rosmap moved to caplan.io.rosmap; the old path goes away in the next release",
    DeprecationWarning,
    stacklevel=2,
)
