"""The exceptions of saltus.

Every error of the library reaches Python as one of these, with the library's one-line message
(the line the command-line program prints after ``saltus: ``).
"""

from __future__ import annotations

__all__ = ["SaltusError", "ParameterError", "UnsolvableModeError"]


class SaltusError(Exception):
    """An error of a saltus computation (no convergence, no common period, a bad shard...)."""


class UnsolvableModeError(SaltusError):
    """A contact set the one-mode engine cannot decompose (a forcing on an undamped natural
    frequency, a defective eigenvalue). The analyses of a scenario then run on the crowd engine,
    which solves every valid crowd, with a ``UserWarning``; this reaches the caller only where
    that engine cannot run either."""


class ParameterError(SaltusError, ValueError):
    """Bad input: a parameter, range, option or scenario key that saltus refuses.

    A ``ValueError`` as well as a :class:`SaltusError`, so either ``except`` catches it.
    """
