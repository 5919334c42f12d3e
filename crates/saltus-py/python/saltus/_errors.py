"""The exceptions of saltus.

Every error of the library reaches Python as one of these, with the library's one-line message
(the line the command-line program prints after ``saltus: ``).
"""

from __future__ import annotations

__all__ = ["SaltusError", "ParameterError"]


class SaltusError(Exception):
    """An error of a saltus computation (no convergence, no common period, a bad shard...)."""


class ParameterError(SaltusError, ValueError):
    """Bad input: a parameter, range, option or scenario key that saltus refuses.

    A ``ValueError`` as well as a :class:`SaltusError`, so either ``except`` catches it.
    """
