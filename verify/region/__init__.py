"""Certified gain-region maps: where over two gains a theorem's conditions hold.

The package's parts, in the order a map is made (the method is in
:mod:`verify.region.map`'s docstring):

:mod:`~verify.region.ties`
    the gains at a point: the axis gains, the law's ties, the case's others;
:mod:`~verify.region.forms`, :mod:`~verify.region.intervals`
    a condition's exact form over the axes and its outward enclosure on the grid;
:mod:`~verify.region.lanes`
    the checker's own arithmetic along one axis, all points at once;
:mod:`~verify.region.decide`
    which of them decides each condition on a grid;
:mod:`~verify.region.map`
    :func:`region_map` and the :class:`RegionMap` it returns;
:mod:`~verify.region.plot`
    :func:`plot_region`, the figure.

This face only hands the public names on.
"""

from verify.region.codes import FAILS, HOLDS, UNDECIDED
from verify.region.map import Axis, Mark, RegionMap, check_arguments, region_map
from verify.region.plot import plot_region
from verify.region.ties import case_at, default_axes

__all__ = [
    "FAILS",
    "HOLDS",
    "UNDECIDED",
    "Axis",
    "Mark",
    "RegionMap",
    "case_at",
    "check_arguments",
    "default_axes",
    "plot_region",
    "region_map",
]
