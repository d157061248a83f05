"""The published models skatesim implements, by author-year key.

Code, documentation and messages cite the papers by these keys and their
short form (``CITATIONS[key]``), never by an internal number.

Examples
--------
>>> cite("schwab")
'Schwab, Fintelman & den Braver'
>>> sorted(REFERENCES)[:2]
['bruzzo2013', 'bruzzo_se']
"""

from __future__ import annotations

__all__ = ["REFERENCES", "CITATIONS", "cite"]

#: Full references, by key.
REFERENCES = {
    "schwab": "Schwab AL, Fintelman DM, den Braver O. Speed skating modeling: a 2D three-point-mass model "
              "of a speed skater on the straight driven by leg extension.",
    "vanderkruk": "van der Kruk E, et al. Two body dynamic model for speed skating driven by the skater's "
                  "leg extension.",
    "zhu": "Zhu Q, Yang C, Ke P, Yang H, Hong P. A ground reaction force model of speed skating based on "
           "non-contact measurement system.",
    "bruzzo2013": "Bruzzo J, Schwab AL, Mikkola A, Ohtonen O, Linnamo V (2013). A simple multibody dynamic "
                  "model of cross-country ski-skating. ASME IDETC, Vol 7A.",
    "bruzzo_se": "Bruzzo J, et al. A simple mechanical model for simulating cross-country skiing, skating "
                 "technique. Sports Engineering.",
}

#: Short in-text citations, by key.
CITATIONS = {
    "schwab": "Schwab, Fintelman & den Braver",
    "vanderkruk": "van der Kruk et al.",
    "zhu": "Zhu et al.",
    "bruzzo2013": "Bruzzo et al. 2013",
    "bruzzo_se": "Bruzzo et al. (Sports Engineering)",
}


def cite(key: str) -> str:
    """Short in-text citation of ``key`` (a KeyError names the known keys)."""
    try:
        return CITATIONS[key]
    except KeyError:
        raise KeyError(f"unknown reference {key!r}; known: {', '.join(CITATIONS)}") from None
