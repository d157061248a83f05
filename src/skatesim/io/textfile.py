"""Reading text files robustly: encodings, delimiters, decimal commas, stray quotes, JSON.

Files reach skatesim from spreadsheets (Excel in a European locale writes
cp1252 text with semicolons and decimal commas, sometimes UTF-16 "Unicode
text" with tabs), from scripts (UTF-8, with or without a byte-order mark) and
by mistake (a C3D or an xlsx renamed to .csv). The functions here turn each of
these into either plain text plus a note of how it was read, or one error line
that names the file and says what to do. They know nothing about trials;
:mod:`skatesim.io.native` builds on them and other readers may too.

Examples
--------
>>> sniff_delimiter("time;body_x;body_y")
';'
>>> DELIMITER_NAMES[";"]
'semicolon'
"""

from __future__ import annotations

import codecs
import csv
import json
import os
import re
from pathlib import Path

from skatesim.errors import TrialFormatError

__all__ = [
    "DELIMITER_NAMES",
    "MAX_JSON_DEPTH",
    "decode_text",
    "read_text",
    "sniff_delimiter",
    "split_rows",
    "decimal_comma_cells",
    "read_json",
]

#: Name of each accepted delimiter, as used in messages and metadata.
DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab"}

#: Deepest nesting accepted in a JSON sidecar (metadata is flat; deeper is a broken file).
MAX_JSON_DEPTH = 32

# Control characters that never occur in a text table (everything below 0x20 but tab, LF, CR, FF).
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0e-\x1f\x7f]")
_SAMPLE = 4096  # bytes examined to tell text from binary


def _utf16_without_bom(data: bytes) -> str | None:
    """'utf-16-le' / 'utf-16-be' if `data` looks like BOM-less UTF-16 ASCII-range text."""
    head = data[:_SAMPLE]
    if len(head) < 4:
        return None
    even, odd = head[0::2], head[1::2]
    # ASCII-range UTF-16 has a NUL in every other byte and almost none in the rest.
    if odd.count(0) > 0.9 * len(odd) and even.count(0) < 0.1 * len(even):
        return "utf-16-le"
    if even.count(0) > 0.9 * len(even) and odd.count(0) < 0.1 * len(odd):
        return "utf-16-be"
    return None


def decode_text(data: bytes, where: str, *, error=TrialFormatError, what: str = "a text file") -> tuple[str, str]:
    """Decode file content, detecting the encoding.

    Tried in order: a byte-order mark (UTF-8, UTF-16 LE/BE), BOM-less UTF-16
    (every other byte NUL), strict UTF-8, then cp1252 (Windows Western
    European, what Excel writes in Europe) and finally Latin-1. Content with
    NUL bytes or other control characters that is not UTF-16 is refused as
    binary.

    Parameters
    ----------
    data : bytes
        File content.
    where : str
        The file, for messages.
    error : type
        Exception class to raise (a :class:`skatesim.errors.SkatesimError`).
    what : str
        What the file should be, for the message ("a CSV table").

    Returns
    -------
    text : str
        Decoded text, without a BOM.
    encoding : str
        ``"utf-8"``, ``"utf-8-sig"``, ``"utf-16"`` (with BOM), ``"utf-16-le"`` /
        ``"utf-16-be"`` (without), ``"cp1252"`` or ``"latin-1"``.

    Raises
    ------
    error
        Binary content, or a UTF-16 file that does not decode.
    """
    if data.startswith(codecs.BOM_UTF8):
        enc = "utf-8-sig"
    elif data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        enc = "utf-16"
    else:
        enc = _utf16_without_bom(data)
    if enc is not None and enc != "utf-8-sig":
        try:
            text = data.decode(enc)
        except UnicodeDecodeError as exc:
            raise error(
                f"{where}: starts like UTF-16 text but byte {exc.start} does not decode; "
                f"save it again as UTF-8 (or 'CSV UTF-8' in Excel)"
            ) from None
        text = text.lstrip("\ufeff")
    else:
        if b"\x00" in data[:_SAMPLE] or (b"\x00" in data and enc is None):
            raise error(
                f"{where}: binary content (NUL bytes), not {what}; give the exported text "
                "file (for a spreadsheet: save as CSV)"
            )
        try:
            text = data.decode(enc or "utf-8")
            enc = enc or "utf-8"
        except UnicodeDecodeError:
            try:
                text, enc = data.decode("cp1252"), "cp1252"
            except UnicodeDecodeError:  # bytes cp1252 leaves undefined (0x81, 0x8d, ...)
                text, enc = data.decode("latin-1"), "latin-1"
        text = text.lstrip("\ufeff")
    bad = _CONTROL.search(text[:_SAMPLE])
    if bad:
        raise error(
            f"{where}: binary content (control character {bad.group()!r} at character "
            f"{bad.start()}), not {what}; give the exported text file (for a spreadsheet: save as CSV)"
        )
    return text, enc


def read_text(path: str | os.PathLike, *, error=TrialFormatError, what: str = "a text file") -> tuple[str, str]:
    """Read and decode a text file; see :func:`decode_text`.

    Returns
    -------
    (str, str)
        Text and the encoding used.

    Raises
    ------
    error
        Unreadable (a folder, no permission), binary, or undecodable file.
    """
    where = str(path)
    try:
        data = Path(path).read_bytes()
    except IsADirectoryError:
        raise error(f"{where}: is a folder, not {what}; give the file's path") from None
    except OSError as exc:
        raise error(f"{where}: cannot be read ({exc.strerror or exc}); check the path and its permissions") from None
    return decode_text(data, where, error=error, what=what)


def _outside_quotes(line: str) -> str:
    """`line` without the parts between double quotes."""
    return re.sub(r'"[^"]*"', "", line)


def sniff_delimiter(header: str) -> str:
    """The delimiter of a table from its header line: ``","``, ``";"`` or ``"\\t"``.

    The most frequent of the three outside quotes wins; ties go to comma,
    then semicolon, then tab; a header with none (a single column) is comma.
    """
    bare = _outside_quotes(header)
    counts = {d: bare.count(d) for d in (",", ";", "\t")}
    best = max(counts, key=lambda d: counts[d])  # dict order breaks ties: , ; tab
    return best if counts[best] else ","


def split_rows(text: str, delimiter: str, where: str, *, error=TrialFormatError):
    """Split table text into cells, line by line.

    Each line is parsed on its own, so a stray double quote cannot swallow
    the rest of the file (the csv module would report
    ``field larger than field limit`` long after the quote). Quoted cells
    (``"a;b"``) are still honoured within a line.

    Yields
    ------
    (int, list of str)
        1-based line number and the cells; blank lines are skipped.

    Raises
    ------
    error
        A line with an unbalanced quote (names the line).
    """
    name = DELIMITER_NAMES.get(delimiter, repr(delimiter))
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        if '"' not in line:
            yield number, line.split(delimiter)
            continue
        try:
            cells = next(csv.reader([line], delimiter=delimiter, strict=True))
        except csv.Error as exc:
            raise error(
                f"{where}: line {number}: unbalanced double quote in a {name}-delimited row "
                f"({exc}); remove the stray '\"' (numbers and column names need no quotes)"
            ) from None
        if line.count('"') % 2:
            raise error(
                f"{where}: line {number}: stray double quote (an odd number of '\"') in a "
                f"{name}-delimited row; remove it (numbers and column names need no quotes)"
            )
        yield number, cells


_DECIMAL_COMMA = re.compile(r"\s*[-+]?(\d+,\d*|,\d+)([eE][-+]?\d+)?\s*")
_DECIMAL_POINT = re.compile(r"\s*[-+]?(\d+\.\d*|\.\d+)([eE][-+]?\d+)?\s*")


def decimal_comma_cells(rows, delimiter: str, where: str, *, error=TrialFormatError) -> bool:
    """Whether the data cells use decimal commas; refuse a mix that cannot be read safely.

    Decimal commas are possible only when the delimiter is ``;`` or tab. A file
    whose cells use both ``1.5`` and ``1,5`` (or a cell with both marks, such as
    ``1.234,5``) is ambiguous: thousands separators cannot be told from decimals.

    Parameters
    ----------
    rows : sequence of (int, list of str)
        Data rows as from :func:`split_rows` (header excluded).
    delimiter : str
    where : str
        The file, for messages.

    Returns
    -------
    bool
        True if cells should be read with ``,`` as decimal mark.

    Raises
    ------
    error
        Ambiguous decimal marks (names the lines).
    """
    if delimiter == ",":
        return False
    comma = point = None
    for number, cells in rows:
        for c in cells:
            if "," in c:
                if "." in c or c.count(",") > 1:
                    raise error(
                        f"{where}: line {number}: {c.strip()!r} has both '.' and ',' (or several "
                        "','): thousands separators are not read; export the numbers without "
                        "digit grouping"
                    )
                if comma is None and _DECIMAL_COMMA.fullmatch(c):
                    comma = (number, c.strip())
            elif point is None and _DECIMAL_POINT.fullmatch(c):
                point = (number, c.strip())
        if comma and point:
            name = DELIMITER_NAMES[delimiter]
            raise error(
                f"{where}: {name}-delimited file mixes decimal marks ({point[1]!r} at line "
                f"{point[0]}, {comma[1]!r} at line {comma[0]}): ambiguous; export all numbers "
                "with one decimal mark"
            )
    return comma is not None


def _depth(obj) -> int:
    """Nesting depth of a parsed JSON value, without recursion."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        value, d = stack.pop()
        if isinstance(value, (dict, list)):
            deepest = max(deepest, d)
            if d > MAX_JSON_DEPTH:
                return d
            items = value.values() if isinstance(value, dict) else value
            stack.extend((v, d + 1) for v in items)
    return deepest


def read_json(path: str | os.PathLike, *, error=TrialFormatError, hint: str = "") -> tuple[object, str]:
    """Read a JSON file with encoding detection, a depth limit and one-line errors.

    UTF-8 (with or without BOM), UTF-16 and cp1252/Latin-1 files are read (the
    encoding is returned so the caller can record it); binary content, invalid
    JSON and nesting deeper than :data:`MAX_JSON_DEPTH` are refused.

    Parameters
    ----------
    path : path-like
    error : type
        Exception class to raise.
    hint : str
        Appended to every message (how else to proceed, e.g. "or delete it").

    Returns
    -------
    (object, str)
        The parsed value and the encoding.
    """
    where = str(path)
    text, enc = read_text(path, error=error, what="a JSON file")
    tail = f"; {hint}" if hint else ""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(
            f"{where}: not valid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}; "
            f"fix the file{tail}"
        ) from None
    except RecursionError:
        raise error(
            f"{where}: JSON nested too deeply to parse; a sidecar is a flat object of metadata "
            f"keys (at most {MAX_JSON_DEPTH} levels are accepted){tail}"
        ) from None
    d = _depth(value)
    if d > MAX_JSON_DEPTH:
        raise error(
            f"{where}: JSON nested more than {MAX_JSON_DEPTH} levels deep; a sidecar is a flat "
            f"object of metadata keys{tail}"
        )
    return value, enc
