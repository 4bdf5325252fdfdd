"""Compatibility alias of :mod:`perimctl._kernels` (the one place configuring numba)."""

from __future__ import annotations

from ._kernels import njit

__all__ = ["njit"]
