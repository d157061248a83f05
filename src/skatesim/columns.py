"""The column grammar of trials and results, and the unit of every column.

Names follow ``{point}_{quantity}``: ``body_x``, ``skate_l_vy``,
``skate_r_force_lateral``, ``com_az``, ``hip_z``; sides are ``l`` / ``r``.
:func:`unit_of` reads the unit from the name (SI, radians), so a result table
can carry ``attrs["units"]`` for every column without a hand-kept list per
model; :func:`with_units` attaches them. A name the grammar does not know
raises, which is what the model conformance test relies on: a new column
needs a unit before it can ship.

Examples
--------
>>> unit_of("skate_l_force_lateral"), unit_of("body_vx"), unit_of("skate_r_steer")
('N', 'm/s', 'rad')
>>> unit_of("plate1_force_x"), unit_of("plate2_cop_y"), unit_of("plate1_moment_z")
('N', 'm', 'N m')
"""

from __future__ import annotations

import re

__all__ = ["unit_of", "units_of", "with_units", "UNITLESS"]

# (pattern on the whole name, unit); first match wins. Ordered from specific to general.
_RULES = (
    # Force-plate channels (skatesim.io.recording): named before the generic "_x" position rule.
    (r"plate\d+_force_[xyz]", "N"),
    (r"plate\d+_cop_[xyz]", "m"),
    (r"plate\d+_moment_[xyz]", "N m"),
    (r"time|.*_time", "s"),
    (r".*(contact|active|stroke|side|complete|lifted|flag)(_[lr])?", "-"),
    (r".*_(ratio|fraction|r|pearson_r)", "-"),
    (r".*(power)(_[lr])?(_.*)?", "W"),
    (r".*(energy|work)(_.*)?", "J"),
    (r".*(torque|moment)(_.*)?", "N m"),
    (r".*(force|normal|lateral|friction|drag|reaction|resultant|propulsive|vertical|weight)(_.*)?", "N"),
    (r".*(steer|lean|angle|flexion|phi\d?|theta\d?|psi\d?|roll|pitch|yaw|heading)(_.*)?", "rad"),
    (r".*_(omega|angular_velocity)(_.*)?", "rad/s"),
    (r".*_a[xyz]", "m/s^2"),
    (r".*_v[xyz]|.*_speed|.*_velocity(_.*)?", "m/s"),
    (r"[uvw]_[lr]|.*_[uvw]", "m"),
    (r".*_[xyz](_.*)?", "m"),
    (r".*(extension|length|distance|height|residual_position)(_.*)?", "m"),
    (r".*residual.*", "-"),
)

#: Columns that are counts, flags or labels (unit "-").
UNITLESS = "-"


def unit_of(column: str) -> str:
    """SI unit of a trial or result column, from its name.

    Parameters
    ----------
    column : str

    Returns
    -------
    str
        ``"m"``, ``"m/s"``, ``"m/s^2"``, ``"N"``, ``"W"``, ``"J"``, ``"rad"``, ``"s"``, ``"-"`` ...

    Raises
    ------
    KeyError
        The name is outside the grammar (give the column a name with a known quantity).
    """
    for pattern, unit in _RULES:
        if re.fullmatch(pattern, column):
            return unit
    raise KeyError(f"column {column!r} has no unit in skatesim's column grammar "
                   "(skatesim.columns): name it {point}_{quantity} with a known quantity")


def units_of(columns) -> dict:
    """``{column: unit}`` for every column (raises KeyError for an unknown one)."""
    return {c: unit_of(c) for c in columns}


def with_units(df, overrides: dict | None = None):
    """``df`` with ``attrs["units"]`` for every column (``overrides`` win over the grammar)."""
    overrides = dict(overrides or {})
    df.attrs["units"] = {c: overrides[c] if c in overrides else unit_of(c) for c in df.columns}
    return df
