"""poise: point-of-interest state estimation for flexible motion systems.

The compiled core lives in ``poise._poise``; this package re-exports it with the names that
users of scipy and python-control already know.
"""
from ._poise import *  # noqa: F401,F403
from ._poise import __version__  # noqa: F401
