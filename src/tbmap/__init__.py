"""tbmap: collaborative topological map-building with a distributed Transferable Belief Model.

A team of robots perceives an office-like building with short-range sensors, turns what
each one sees into a basic belief assignment over environmental patterns, fuses the team's
assignments with the TBM conjunctive rule and builds a topological map. The pipeline is
one subpackage a stage: :mod:`tbmap.belief`, :mod:`tbmap.patterns`, :mod:`tbmap.sim`,
:mod:`tbmap.perception`, :mod:`tbmap.evidence`, :mod:`tbmap.fusion`,
:mod:`tbmap.topomap`, :mod:`tbmap.experiments`, :mod:`tbmap.net` and :mod:`tbmap.io`.
"""

from __future__ import annotations

import logging

__all__ = ["__version__"]

__version__ = "0.1.0"

logging.getLogger(__name__).addHandler(logging.NullHandler())
