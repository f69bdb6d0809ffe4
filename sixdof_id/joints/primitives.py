"""The Adams joint primitives (JPRIM), in the blocks of ``joints.base`` (docs/joints.md).

| type | rows | free relative motion |
|---|---|---|
| atpoint | point ×3: the I and J origins coincide | rx, ry, rz |
| inline | dot2(x_J), dot2(y_J): the I origin on J's z axis | tz, rx, ry, rz |
| inplane | dot2(z_J): the I origin in J's xy plane | tx, ty, rx, ry, rz |
| orientation | dot1(z_I, x_J), dot1(z_I, y_J), dot1(x_I, y_J) | tx, ty, tz |
| parallel_axes | dot1(z_I, x_J), dot1(z_I, y_J) | tx, ty, tz, rz |
| perpendicular | dot1(z_I, z_J) | tx, ty, tz, rz, rz_i |
"""

from __future__ import annotations

from .base import Joint, register


@register
class AtPoint(Joint):
    """The I and J marker origins coincide (rotations free)."""

    type_name = "atpoint"
    free = ("rx", "ry", "rz")
    rows = ("point",)


@register
class Inline(Joint):
    """The I-marker origin stays on the J marker's z axis."""

    type_name = "inline"
    free = ("tz", "rx", "ry", "rz")
    rows = ("dot2 x", "dot2 y")


@register
class Inplane(Joint):
    """The I-marker origin stays in the J marker's xy plane."""

    type_name = "inplane"
    free = ("tx", "ty", "rx", "ry", "rz")
    rows = ("dot2 z",)


@register
class Orientation(Joint):
    """The I and J marker axes stay parallel (no relative rotation)."""

    type_name = "orientation"
    free = ("tx", "ty", "tz")
    rows = ("dot1 z x", "dot1 z y", "dot1 x y")


@register
class ParallelAxes(Joint):
    """z_I stays parallel to z_J."""

    type_name = "parallel_axes"
    free = ("tx", "ty", "tz", "rz")
    rows = ("dot1 z x", "dot1 z y")


@register
class Perpendicular(Joint):
    """z_I stays perpendicular to z_J."""

    type_name = "perpendicular"
    free = ("tx", "ty", "tz", "rz", "rz_i")
    rows = ("dot1 z z",)
