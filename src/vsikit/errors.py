"""Exceptions that name where bad input came from (file, row, field)."""

from __future__ import annotations


class VsikitError(Exception):
    """Base class of every error vsikit raises on purpose."""


class InputError(VsikitError, ValueError):
    """Bad user input, located by file, row and field where known.

    Parameters
    ----------
    message:
        What is wrong, in words.
    file:
        The file the value came from, if any.
    row:
        The row as a spreadsheet shows it (the header is row 1), if known.
    field:
        The column, key or parameter name, if known.

    Examples
    --------
    >>> str(InputError("must be positive", file="feed.csv", row=3, field="sieve_mm"))
    "feed.csv, row 3, field 'sieve_mm': must be positive"
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        row: int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.row = row
        self.field = field
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = []
        if self.file is not None:
            where.append(str(self.file))
        if self.row is not None:
            where.append(f"row {self.row}")
        if self.field is not None:
            where.append(f"field '{self.field}'")
        return (", ".join(where) + ": " if where else "") + self.message


def check_positive(value: float, field: str, *, allow_zero: bool = False) -> float:
    """Return ``value`` as float, or raise :class:`InputError` naming ``field``.

    >>> check_positive(2, "rotor_radius_m")
    2.0
    >>> check_positive(-1, "rotor_radius_m")
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'rotor_radius_m': must be positive, got -1
    """
    v = float(value)
    if v != v or v in (float("inf"), float("-inf")):
        raise InputError(f"must be a finite number, got {value}", field=field)
    if v < 0 or (v == 0 and not allow_zero):
        raise InputError(f"must be {'non-negative' if allow_zero else 'positive'}, got {value}",
                         field=field)
    return v
