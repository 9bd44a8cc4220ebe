"""Constants of ``include/spherize.h``: methods, curvatures, energies, flags, stages, paths."""

from __future__ import annotations

import enum

__all__ = ["Method", "Curvature", "Energy", "Flag", "Stage", "Path", "HEADER_VERSION"]

#: SPHERIZE_VERSION_MAJOR, _MINOR, _PATCH of the header this binding mirrors.
HEADER_VERSION = (0, 1, 0)


class Method(enum.IntEnum):
    """``spherize_options.method`` (``SPHERIZE_METHOD_*``)."""

    DEFAULT = 0
    CURVATURE = 1
    ALEXA = 2
    RADIAL = 3


class Curvature(enum.IntEnum):
    """``spherize_options.curvature`` (``SPHERIZE_CURVATURE_*``)."""

    DEFAULT = 0
    KS = 1
    K = 2


class Energy(enum.IntEnum):
    """``spherize_options.energy`` (``SPHERIZE_ENERGY_*``): what the optimizer of the
    sphere embedding minimizes."""

    DEFAULT = 0
    #: angle and area distortion together (area weight 0.77; where the final phase leaves a
    #: log-area std above 0.5, it goes on at 0.9: ``Report.rebalance_iterations``)
    BALANCED = 1
    #: angle distortion only (area weight 0)
    CONFORMAL = 2
    #: area preservation (area weight 0.99, with a small angle term against slivers)
    AUTHALIC = 3


class Flag(enum.IntFlag):
    """``spherize_options.flags`` (``SPHERIZE_FLAG_*``)."""

    IGNORE_UNREFERENCED = 1
    NO_SIMPLIFY = 2
    NO_RELAX = 4
    NEWTON = 8


class Stage(enum.IntEnum):
    """``enum spherize_stage``: the stage passed to the progress callback."""

    VALIDATE = 0
    NORMALIZE = 1
    SIMPLIFY = 2
    FLATTEN = 3
    PROJECT = 4
    REINSERT = 5
    RELAX = 6
    CERTIFY = 7
    BASELINE = 8


class Path(enum.IntEnum):
    """``enum spherize_path``: which path step 4 took (`Report.path`)."""

    NORMAL = 0
    FALLBACK = 1
