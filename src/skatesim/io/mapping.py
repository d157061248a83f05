"""Marker-to-landmark mapping files: a lab's own marker names -> skatesim names.

Motion-capture labs name their markers as they like (``RKNE``, ``R.Knee``,
``Subject1:RKJC``); skatesim's kinematics want landmark names in snake_case
(``r_knee``, ``l_ski_front``, see ``docs/conventions.md``). A mapping file
says which marker is which landmark. Two formats (see ``docs/mocap.md``):

JSON (``.json``)
    One object, marker name -> landmark name::

        {"RKNE": "r_knee", "RANK": "r_ankle", "RFH": "r_hip"}

CSV / text (any other suffix)
    Two columns ``marker,landmark``, one pair per line; an optional header
    line ``marker,landmark``; blank lines and lines starting with ``#`` are
    ignored; a tab or ``;`` may separate instead of ``,``.

Addressing a marker by its position
    A key ``#i`` (``i`` a 0-based integer) names the file's ``i``-th marker,
    whatever its label: JSON ``{"#3": "l_knee"}``, CSV row ``#3,l_knee``
    (a CSV line is a comment only when ``#`` is *not* followed by digits and a
    separator). This tells apart two markers that share a label (some
    pose-estimation exports and hand-edited C3D files have them): the file
    ``Frame# Time LHeel LHeel ...`` is mapped with ``{"#5": "l_heel",
    "#6": "l_blade_back"}``. An index at or beyond the file's marker count is
    an error naming that count. A label that occurs several times cannot be
    addressed by name (the error lists its indices); index and name keys may
    be mixed, but not for the same marker.

Markers not named in the mapping keep their default name,
:func:`normalise_marker_name` (snake_case: ``"R-Knee"`` ->
``r_knee``). Matching of the mapping's marker names against a file's labels
is exact after stripping spaces; if that fails, case-insensitive (when the
match is unique).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

from skatesim.errors import MissingSignalError, ParameterError, TrialFormatError

__all__ = [
    "read_mapping", "apply_mapping", "resolve_mapping", "resolve_mapping_indices",
    "normalise_marker_name", "index_key", "LANDMARK_PATTERN", "INDEX_KEY_PATTERN",
]

#: A landmark (keypoint) name: letters, digits and ``_`` (snake_case recommended).
LANDMARK_PATTERN = re.compile(r"[A-Za-z0-9_]+")

#: A mapping key addressing a marker by its 0-based position in the file: ``#3``.
INDEX_KEY_PATTERN = re.compile(r"#\s*(\d+)")
# A CSV line that is an index entry (``#3,l_knee``), not a comment.
_INDEX_LINE = re.compile(r"#\s*\d+\s*[,;\t]")


def index_key(key) -> int | None:
    """The 0-based marker index of a mapping key ``"#i"``, or None for a marker name.

    Examples
    --------
    >>> index_key("#3"), index_key(" # 12 "), index_key("RKNE"), index_key("#x")
    (3, 12, None, None)
    """
    m = INDEX_KEY_PATTERN.fullmatch(str(key).strip())
    return int(m.group(1)) if m else None


def normalise_marker_name(name: str) -> str:
    """Default landmark name of a marker label: snake_case.

    Lower case; every run of characters other than letters and digits
    becomes one ``_``; leading and trailing ``_`` are dropped.

    Examples
    --------
    >>> [normalise_marker_name(n) for n in ("R-Knee", "L Heel", "r.blade front", "ASISl")]
    ['r_knee', 'l_heel', 'r_blade_front', 'asisl']
    """
    return re.sub(r"[^0-9a-z]+", "_", str(name).strip().lower()).strip("_")


def _check_landmark(name, marker, where) -> str:
    if not isinstance(name, str) or not LANDMARK_PATTERN.fullmatch(name.strip()):
        raise TrialFormatError(
            f"{where}: landmark name {name!r} for marker {marker!r} must be a non-empty "
            "snake_case name (letters, digits, '_'), e.g. \"r_knee\"; fix the mapping"
        )
    return name.strip()


def read_mapping(path: str | os.PathLike) -> dict[str, str]:
    """Read a marker-to-landmark mapping file.

    Parameters
    ----------
    path : path-like
        ``.json`` (an object ``{"MARKER": "landmark", ...}``) or a two-column
        CSV/text file (``marker,landmark`` per line, optional header, ``#``
        comments). A marker written ``#i`` is the file's ``i``-th marker
        (0-based), see the module docstring.

    Returns
    -------
    dict of str to str
        Marker name (stripped; index keys normalised to ``"#i"``) ->
        landmark name, in file order.

    Raises
    ------
    TrialFormatError
        File missing, not valid JSON / not an object, a line without two
        cells, an empty or invalid name, a marker listed twice, or two markers
        mapped to the same landmark (message names the file and line).
    """
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise TrialFormatError(
            f"{where}: mapping file not found; give a .json object "
            '{"MARKER": "landmark", ...} or a two-column marker,landmark CSV'
        )
    text = path.read_text(encoding="utf-8-sig")
    pairs: list[tuple[str, str, str]] = []  # marker, landmark, location
    if path.suffix.lower() == ".json":
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise TrialFormatError(
                f"{where}: not valid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}; "
                'a mapping file is an object such as {"RKNE": "r_knee"}'
            ) from None
        if not isinstance(obj, dict):
            raise TrialFormatError(
                f"{where}: a JSON mapping must be an object {{\"MARKER\": \"landmark\", ...}}, "
                f"got a {type(obj).__name__}"
            )
        # json.loads keeps the last of duplicate keys; detect them with a hook.
        dups: list[str] = []

        def hook(items):
            seen = set()
            for k, _ in items:
                if k in seen:
                    dups.append(k)
                seen.add(k)
            return dict(items)

        json.loads(text, object_pairs_hook=hook)
        if dups:
            raise TrialFormatError(
                f"{where}: marker {dups[0]!r} is listed more than once; keep one entry per marker"
            )
        pairs = [(str(k), v, f"key {k!r}") for k, v in obj.items()]
    else:
        for ln, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line or (line.startswith("#") and not _INDEX_LINE.match(line)):
                continue  # blank or comment; "#3,l_knee" is an index entry
            delim = "\t" if "\t" in line else (";" if ";" in line and "," not in line else ",")
            cells = [c.strip() for c in line.split(delim)]
            while cells and cells[-1] == "":
                cells.pop()
            if len(cells) != 2:
                raise TrialFormatError(
                    f"{where}: line {ln} has {len(cells)} cell(s), expected 2 "
                    f"(marker,landmark): {raw.strip()!r}"
                )
            if not pairs and [c.lower() for c in cells] == ["marker", "landmark"]:
                continue  # header
            pairs.append((cells[0], cells[1], f"line {ln}"))
    out: dict[str, str] = {}
    owner: dict[str, str] = {}
    for marker, landmark, loc in pairs:
        marker = marker.strip()
        if not marker:
            raise TrialFormatError(f"{where}: {loc}: empty marker name")
        if marker.startswith("#"):
            idx = index_key(marker)
            if idx is None:
                raise TrialFormatError(
                    f"{where}: {loc}: marker {marker!r} starts with '#' but is not an index "
                    "key; write '#' and a 0-based marker number, e.g. \"#3\", or the label"
                )
            marker = f"#{idx}"
        kp = _check_landmark(landmark, marker, f"{where}: {loc}")
        if marker in out:
            raise TrialFormatError(
                f"{where}: {loc}: marker {marker!r} is listed more than once; "
                "keep one entry per marker"
            )
        if kp in owner:
            raise TrialFormatError(
                f"{where}: {loc}: markers {owner[kp]!r} and {marker!r} are both mapped to "
                f"landmark {kp!r}; each landmark can come from one marker only"
            )
        out[marker] = kp
        owner[kp] = marker
    if not out:
        raise TrialFormatError(f"{where}: the mapping file lists no markers")
    return out


def resolve_mapping_indices(labels: Iterable[str], mapping: Mapping[str, str] | None,
                            where: str = "file") -> dict[int, str]:
    """Resolve a mapping to marker positions of a file.

    Parameters
    ----------
    labels : iterable of str, length M
        The file's marker labels in file order (as stored, may have trailing
        spaces, may repeat).
    mapping : mapping of str to str or None
        Marker name, or index key ``"#i"`` (0-based), -> landmark name.
    where : str
        The data file, for messages.

    Returns
    -------
    dict of int to str
        0-based marker index -> landmark, for the markers the mapping names.

    Raises
    ------
    ParameterError
        An index key at or beyond M (names M); a marker name that matches no
        label (lists the file's labels), matches several labels ignoring case,
        or occurs several times in the file (lists its indices, to be
        addressed as ``#i``); a marker addressed twice (by name and index).
    """
    labels = [str(lab) for lab in labels]
    if not mapping:
        return {}
    exact: dict[str, list[int]] = {}
    lower: dict[str, list[int]] = {}
    for i, lab in enumerate(labels):
        exact.setdefault(lab.strip(), []).append(i)
        lower.setdefault(lab.strip().lower(), []).append(i)
    out: dict[int, str] = {}
    key_of: dict[int, str] = {}
    unknown = []
    for marker, kp in mapping.items():
        key = str(marker).strip()
        idx = index_key(key)
        if idx is not None:
            if idx >= len(labels):
                raise ParameterError(
                    f"{where}: mapping key {marker!r} addresses marker index {idx}, but the file "
                    f"has {len(labels)} marker(s) (indices 0 to {len(labels) - 1}, 0-based); "
                    "correct the index"
                )
            cands = [idx]
        else:
            cands = exact.get(key) or lower.get(key.lower(), [])
            if not cands:
                unknown.append(marker)
                continue
            if len(cands) > 1:
                same = len({labels[i].strip() for i in cands}) == 1
                raise ParameterError(
                    f"{where}: mapping marker {marker!r} "
                    + (f"occurs {len(cands)} times in the file" if same else
                       "matches several labels ignoring case ("
                       + ", ".join(repr(labels[i].strip()) for i in cands) + ")")
                    + f" (marker indices {', '.join(map(str, cands))}); "
                    + ("address each by its 0-based index, e.g. "
                       f'{{"#{cands[0]}": "...", "#{cands[1]}": "..."}}' if same else
                       "spell it exactly as in the file")
                )
        i = cands[0]
        if i in out:
            raise ParameterError(
                f"{where}: marker {labels[i].strip()!r} (index {i}) is mapped twice, by "
                f"{key_of[i]!r} and {marker!r}; keep one entry"
            )
        out[i] = kp
        key_of[i] = str(marker)
    if unknown:
        raise ParameterError(
            f"{where}: the mapping names marker(s) {', '.join(map(repr, unknown))} which the "
            f"file does not have; its markers are {', '.join(l.strip() for l in labels)}; "
            "correct the names or remove those entries from the mapping"
        )
    return dict(sorted(out.items()))


def resolve_mapping(labels: Iterable[str], mapping: Mapping[str, str] | None,
                    where: str = "file") -> dict[str, str]:
    """Re-key a mapping by the exact labels of a file.

    Parameters
    ----------
    labels : iterable of str
        The file's marker labels (as stored, may have trailing spaces).
    mapping : mapping of str to str or None
        Marker name (or index key ``"#i"``, 0-based) -> landmark name.
    where : str
        The data file, for messages.

    Returns
    -------
    dict of str to str
        Exact file label -> landmark, for the labels the mapping names.

    Raises
    ------
    ParameterError
        A mapping marker that matches no label (lists the file's labels), or
        matches several labels case-insensitively; an index key out of range;
        a repeated label (a label-keyed result cannot tell its copies apart:
        use :func:`resolve_mapping_indices` or :func:`apply_mapping`).
    """
    labels = [str(lab) for lab in labels]
    by_index = resolve_mapping_indices(labels, mapping, where)
    out: dict[str, str] = {}
    for i, kp in by_index.items():
        if labels[i] in out:
            raise ParameterError(
                f"{where}: label {labels[i].strip()!r} occurs more than once; a label-keyed "
                "mapping cannot tell the copies apart; use resolve_mapping_indices"
            )
        out[labels[i]] = kp
    return out


def apply_mapping(labels: Iterable[str], mapping: Mapping[str, str] | None = None, *,
                  required: Iterable[str] = (), where: str = "file") -> list[str]:
    """Landmark name of each marker label.

    Parameters
    ----------
    labels : iterable of str, length M
        The file's marker labels in file order.
    mapping : mapping of str to str, optional
        Marker -> landmark (e.g. from :func:`read_mapping`); a key ``"#i"``
        addresses the ``i``-th label (0-based). Unlisted markers
        get :func:`normalise_marker_name` (an empty result
        becomes ``point_{i}``, 1-based).
    required : iterable of str, optional
        Landmarks the caller needs; any not produced is an error.
    where : str
        The data file, for messages.

    Returns
    -------
    list of str, length M
        Landmark names, unique.

    Raises
    ------
    ParameterError
        The mapping names a marker the file does not have (see
        :func:`resolve_mapping`), or an invalid landmark name.
    TrialFormatError
        Two markers end up with the same landmark name.
    MissingSignalError
        A `required` landmark is not among the results (lists the markers and
        says to add it to the mapping).

    Examples
    --------
    >>> apply_mapping(["RKNE", "R-Ankle"], {"RKNE": "r_knee"})
    ['r_knee', 'r_ankle']
    >>> apply_mapping(["LHeel", "LHeel"], {"#0": "l_heel", "#1": "l_blade_back"})
    ['l_heel', 'l_blade_back']
    """
    labels = [str(lab) for lab in labels]
    exact = resolve_mapping_indices(labels, mapping, where)
    out = []
    for i, lab in enumerate(labels):
        if i in exact:
            kp = exact[i]
            if not isinstance(kp, str) or not LANDMARK_PATTERN.fullmatch(kp.strip()):
                raise ParameterError(
                    f"{where}: landmark name {kp!r} for marker {lab.strip()!r} must be a "
                    "non-empty snake_case name (letters, digits, '_'); fix the mapping"
                )
            kp = kp.strip()
        else:
            kp = normalise_marker_name(lab) or f"point_{i + 1}"
        out.append(kp)
    seen: dict[str, str] = {}
    first: dict[str, int] = {}
    for i, (lab, kp) in enumerate(zip(labels, out)):
        if kp in seen:
            hint = (f'; the label repeats: address the copies by index, e.g. {{"#{first[kp]}": '
                    f'"{kp}", "#{i}": "{kp}_2"}}' if seen[kp] == lab.strip() else "")
            raise TrialFormatError(
                f"{where}: markers {seen[kp]!r} and {lab.strip()!r} both become landmark {kp!r} "
                f"(marker indices {first[kp]} and {i}); give them distinct names in a mapping "
                f"file (--mapping){hint}"
            )
        seen[kp] = lab.strip()
        first[kp] = i
    missing = [r for r in required if r not in seen]
    if missing:
        raise MissingSignalError(
            f"{where}: landmark(s) {', '.join(missing)} needed but not found; the file's "
            f"markers become {', '.join(f'{l.strip()}->{k}' for l, k in zip(labels, out))}; "
            "add the lab's marker names for them to the mapping file"
        )
    return out
