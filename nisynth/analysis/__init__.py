"""Analysis of NI formation-control loops: eigenvalue loci, gain limits, margins."""

from .loci import Loci, eigenvalue_loci

__all__ = ["eigenvalue_loci", "Loci"]
