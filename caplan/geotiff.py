"""Deprecated: moved to ``caplan.io.geotiff``; this alias stays for one release."""

import warnings

from caplan.io.geotiff import *  # noqa: F403
from caplan.io.geotiff import __all__  # noqa: F401

warnings.warn(
    "caplan.geotiff moved to caplan.io.geotiff; the old path goes away in the next release",
    DeprecationWarning,
    stacklevel=2,
)
