"""Declarative options: one description per key, from which validation and documentation come.

An :class:`Option` states a key's type, allowed range or choices, default, unit and a one-line
doc.  The scenario schema (:mod:`hhc.studies.schema`) and the controller registry
(:mod:`hhc.controllers.registry`) are tables of options; :class:`Table` reads a TOML table
against them, so that every error names the file, the section and the key and the allowed
values, and unknown keys are rejected with the list of allowed ones; :func:`options_markdown`
formats them for the generated references (``docs/scenario-format.md``,
``docs/rotor-format.md``, ``docs/calibration-format.md``).  The error class is a parameter of
the table (:class:`~hhc.errors.ScenarioError` for scenarios, :class:`~hhc.errors.RotorInputError`
for rotor files and calibration configs).

Value kinds (``Option.kind``):

* ``"float"``: a finite number (not a bool) within ``[lo, hi]`` (open ends with ``lo_open`` /
  ``hi_open``)
* ``"int"``: an integer within ``[lo, hi]``
* ``"bool"``: ``true`` or ``false``
* ``"str"``: a string, one of ``choices`` when given
* ``"floats"``: a non-empty list of numbers (``length`` of them when given), each >= ``lo``
* ``"float_or_floats"``: a number or such a list (a weight: scalar or per-channel diagonal)
* ``"three"``: a number (used for all three) or a list of three numbers
* ``"spans"``: a list of ``[r1, r2]`` pairs with ``0 <= r1 < r2 <= 1`` (r/R)
* ``"raw"``: any TOML value, checked by ``check`` (for example a list or a table of numbers)

``check`` also refines the other kinds: it runs on the validated value.

A default of :data:`REQUIRED` makes the key required; ``None`` means "absent", and
``default_doc`` then says in words what absence means.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from hhc._validation import is_number
from hhc.errors import InputError, ScenarioError, type_error_class

__all__ = [
    "KINDS",
    "REQUIRED",
    "Option",
    "Table",
    "file_error",
    "format_value",
    "freeze",
    "document_options",
    "options_markdown",
    "reference_markdown",
    "range_text",
    "thaw",
]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: default of a required key
REQUIRED: Any = _Required()
#: the value kinds an option can have (module docstring)
KINDS = ("float", "int", "bool", "str", "floats", "float_or_floats", "three", "spans", "raw")
#: top level of a file, as a section name in messages
TOP = "top level"


def freeze(v):
    """Lists -> tuples and tables -> sorted (key, value) tuples: an immutable, hashable value.

    Parameters
    ----------
    v : object
        A TOML value.

    Returns
    -------
    object
    """
    if isinstance(v, list | tuple):
        return tuple(freeze(x) for x in v)
    if isinstance(v, dict):
        return tuple(sorted((k, freeze(x)) for k, x in v.items()))
    return v


def _finite(v) -> bool:
    """A finite number that fits a float (an integer beyond 1e308 does not)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


def _is_pairs(v) -> bool:
    return bool(v) and all(
        isinstance(x, tuple) and len(x) == 2 and isinstance(x[0], str) for x in v
    )


def thaw(v):
    """The inverse of :func:`freeze`: (key, value) tuples -> dicts, other tuples -> lists.

    Parameters
    ----------
    v : object
        A frozen value.

    Returns
    -------
    object
    """
    if isinstance(v, tuple):
        return {k: thaw(x) for k, x in v} if _is_pairs(v) else [thaw(x) for x in v]
    return v


def format_value(v) -> str:
    """A value as it reads in a TOML file (strings quoted, booleans lower case).

    Parameters
    ----------
    v : object
        A value (string, bool, number, or a list / tuple of them).

    Returns
    -------
    str
    """
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, tuple | list):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    return str(v)


def range_text(lo, hi, lo_open=False, hi_open=False, *, integer: bool = False) -> str:
    """``[0, 1]``, ``> 0``, ``<= 5`` or "any finite number" for a range.

    Parameters
    ----------
    lo, hi : float or None
        Lower and upper bound (``None``: unbounded).
    lo_open, hi_open : bool, optional
        Exclude the bound (``(`` / ``>`` instead of ``[`` / ``>=``).
    integer : bool, optional
        The range of an integer (prefixed ``integer``).

    Returns
    -------
    str
    """
    what = "integer" if integer else "number"
    if lo is not None and hi is not None:
        text = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    elif lo is not None:
        text = f"{'>' if lo_open else '>='} {lo:g}"
    elif hi is not None:
        text = f"{'<' if hi_open else '<='} {hi:g}"
    else:
        return f"any finite {what}"
    return f"integer {text}" if integer else text


_E = TypeVar("_E", bound=InputError)


def file_error(error: type[_E], source: str, where: str, message: str) -> _E:
    """The error ``"<source>: <where>: <message>"`` (no source prefix when ``source`` is empty).

    Parameters
    ----------
    error : type
        The exception class of the format (a subclass of :class:`~hhc.errors.InputError`).
    source : str
        File name or label.
    where : str
        Section (``"[rotor]"``, ``"[[target]] #2 ('rg')"``), or section and key.
    message : str
        What is wrong and what is allowed.

    Returns
    -------
    InputError
        For the caller to raise.
    """
    return error(f"{source}: {where}: {message}" if source else f"{where}: {message}")


def did_you_mean(word, choices) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``choices`` to ``word`` (difflib), or ``""``.

    Parameters
    ----------
    word : object
        What was given (only a string gets a suggestion).
    choices : iterable of str
        The allowed names.

    Returns
    -------
    str
    """
    import difflib

    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, [str(c) for c in choices], n=2, cutoff=0.6)
    if not close:
        return ""
    return " (did you mean " + " or ".join(f"'{c}'" for c in close) + "?)"


@dataclass(frozen=True)
class Option:
    """One key of a table: kind, allowed values, default, unit and doc.

    Parameters
    ----------
    key : str
        TOML key.
    kind : str
        One of :data:`KINDS` (module docstring).
    default : object
        Default value; :data:`REQUIRED` for a required key, ``None`` for "absent".
    doc : str
        One-line description (units and frame included).
    unit : str
        Unit of the value (``"deg"``, ``"per rev"``, ``"g"``, ...), ``""`` if none.
    lo, hi : float, optional
        Range of a number (each entry of a list).
    lo_open, hi_open : bool
        Exclude the bound.
    choices : tuple of str, optional
        Allowed strings.
    length : int, optional
        Required list length.
    default_doc : str, optional
        What the default means when it is computed or absent (documentation).
    check : callable, optional
        ``check(value, fail) -> value``: the whole check of a ``"raw"`` option, a further
        check of a validated value of the other kinds; ``fail(message)`` returns the error to
        raise.
    nonzero : bool
        Reject 0 (a number that divides or scales).
    """

    key: str
    kind: str
    default: Any = None
    doc: str = ""
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None
    default_doc: str | None = None
    check: Callable[[Any, Callable[[str], InputError]], Any] | None = None
    nonzero: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"option {self.key}: kind {self.kind!r} not one of {KINDS}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def allowed_text(self) -> str:
        """The allowed values in words (for messages and the reference)."""
        k = self.kind
        if k == "float":
            return range_text(self.lo, self.hi, self.lo_open, self.hi_open)
        if k == "int":
            return range_text(self.lo, self.hi, integer=True)
        if k == "bool":
            return "true or false"
        if k == "str":
            return ", ".join(repr(c) for c in self.choices) if self.choices else "a string"
        each = "" if self.lo is None else f", each {range_text(self.lo, None, self.lo_open)}"
        if k == "floats":
            n = f"{self.length} " if self.length else ""
            return f"a list of {n}numbers{each}"
        if k == "float_or_floats":
            return f"a number or a list of numbers{each}"
        if k == "three":
            return f"a number or a list of 3 numbers{each}"
        if k == "spans":
            return "a list of [r1, r2] spans, 0 <= r1 < r2 <= 1 (r/R)"
        return "see the description"

    def summary(self) -> str:
        """The doc, unit, allowed values and default in one line (templates, docstrings)."""
        unit = f" [{self.unit}]" if self.unit else ""
        default = "required" if self.required else f"default {self.default_text()}"
        return f"{self.doc}{unit}; {self.allowed_text()}; {default}"

    def default_text(self) -> str:
        """The default in words (for the reference)."""
        if self.required:
            return "required"
        if self.default_doc is not None:
            return self.default_doc
        if self.default is None:
            return "none"
        return format_value(self.default)


class Table:
    """A TOML table being read against options.

    Every read declares an allowed key; :meth:`finish` rejects the rest.  Errors are of the
    table's ``error`` class and name the source, the section and the key.

    Parameters
    ----------
    data : dict
        The parsed table.
    name : str
        Section name for messages (``"controller"``, ``"actuators.servoflap"``).
    source : str
        File name or label for messages (may be empty).
    error : type, optional
        Exception class of the format, default :class:`~hhc.errors.ScenarioError`.
    label : str, optional
        How messages name the section; default ``[<name>]``.
    """

    def __init__(
        self,
        data,
        name: str,
        source: str,
        error: type[InputError] = ScenarioError,
        label: str | None = None,
    ) -> None:
        self.name, self.source, self.error_class = name, source, error
        self.label = f"[{name}]" if label is None else label
        self._prefix = f"{source}: " if source else ""
        if not isinstance(data, dict):
            raise error(
                f"{self._prefix}{self.label} must be a table (section), got {format_value(data)}"
            )
        self.data = data
        self.allowed: list[str] = []

    def fail(self, message: str) -> InputError:
        """The error for this table as a whole: ``"<source>: <section>: <message>"``.

        Parameters
        ----------
        message : str
            What is wrong and what is allowed.

        Returns
        -------
        InputError
            Of the table's error class, for the caller to raise.
        """
        return file_error(self.error_class, self.source, self.label, message)

    def type_error(self, key: str, message: str) -> InputError:
        """As :meth:`error`, for a value of the wrong type: also a ``TypeError``
        (:func:`hhc.errors.type_error_class`).

        Parameters
        ----------
        key : str
            The key at fault.
        message : str
            What is wrong and what is allowed.

        Returns
        -------
        InputError
        """
        cls = type_error_class(self.error_class)
        return file_error(cls, self.source, f"{self.label} {key}", message)

    def error(self, key: str, message: str) -> InputError:
        """The error for ``key`` of this table.

        Parameters
        ----------
        key : str
            The key at fault.
        message : str
            What is wrong and what is allowed.

        Returns
        -------
        InputError
            ``"<source>: [<section>] <key>: <message>"``, of the table's error class, for the
            caller to raise.
        """
        return file_error(self.error_class, self.source, f"{self.label} {key}", message)

    def _get(self, key: str, default):
        if key not in self.allowed:
            self.allowed.append(key)
        if key in self.data:
            return self.data[key], True
        if default is REQUIRED:
            raise self.error_class(f"{self._prefix}{self.label} missing required key '{key}'")
        return default, False

    def has(self, key: str) -> bool:
        """Whether the table gives ``key`` (declares it as allowed).

        Parameters
        ----------
        key : str
            The key.

        Returns
        -------
        bool
        """
        if key not in self.allowed:
            self.allowed.append(key)
        return key in self.data

    # -- typed reads ---------------------------------------------------------------------------
    def _number(self, key, v, opt: Option, what: str = "") -> float:
        rng = range_text(opt.lo, opt.hi, opt.lo_open, opt.hi_open)
        if not is_number(v) or not _finite(v):
            err = self.error if is_number(v) else self.type_error  # NaN, inf: a value error
            raise err(key, f"{what}{format_value(v)} is not a number; allowed: {rng}")
        lo, hi = opt.lo, opt.hi
        bad = (lo is not None and (v <= lo if opt.lo_open else v < lo)) or (
            hi is not None and (v >= hi if opt.hi_open else v > hi)
        )
        if bad:
            raise self.error(
                key, f"{what}{key} = {format_value(v)} is outside the allowed range {rng}"
            )
        if opt.nonzero and v == 0:
            raise self.error(key, f"{what}{key} must be non-zero")
        return float(v)

    def _numbers(self, key, v, opt: Option, *, scalar_ok: bool, length: int | None):
        shape = f"a list of {length} numbers" if length else "a list of numbers"
        shape = f"a number or {shape}" if scalar_ok else shape
        if scalar_ok and is_number(v):
            return self._number(key, v, opt)
        if not isinstance(v, list | tuple) or not v or (length is not None and len(v) != length):
            raise self.error(key, f"{key} = {format_value(v)} must be {shape}")
        return tuple(self._number(key, x, opt, what=f"entry {i}: ") for i, x in enumerate(v))

    def read(self, opt: Option):
        """The validated value of ``opt`` (its default when absent).

        Declares ``opt.key`` as allowed.

        Parameters
        ----------
        opt : Option
            The option to read.

        Returns
        -------
        object
            The value (numbers as float, lists as tuples; a ``"three"`` default number
            repeated three times).

        Raises
        ------
        InputError
            Of the table's error class: if the key is required and missing, or its value is
            not allowed.
        """
        v, given = self._get(opt.key, opt.default)
        if not given or opt.kind == "raw" or opt.check is None:
            return self._read(opt, v, given)
        return opt.check(self._read(opt, v, given), lambda msg: self.error(opt.key, msg))

    def _read(self, opt: Option, v, given: bool):
        if not given:
            if opt.kind == "three" and is_number(v):
                return (float(v),) * 3
            return v
        key, k = opt.key, opt.kind
        if k == "float":
            return self._number(key, v, opt)
        if k == "int":
            rng = range_text(opt.lo, opt.hi, integer=True)
            if not isinstance(v, int) or isinstance(v, bool):
                err = self.error if isinstance(v, float) else self.type_error  # 2.5: a value
                raise err(key, f"{format_value(v)} is not an integer; allowed: {rng}")
            if (opt.lo is not None and v < opt.lo) or (opt.hi is not None and v > opt.hi):
                raise self.error(key, f"{key} = {v} is outside the allowed range: {rng}")
            return v
        if k == "bool":
            if not isinstance(v, bool):
                raise self.type_error(key, f"{key} = {format_value(v)} must be true or false")
            return v
        if k == "str":
            if not isinstance(v, str) or (opt.choices is not None and v not in opt.choices):
                raise self.error(
                    key, f"{key} = {format_value(v)} is not allowed; allowed: {opt.allowed_text()}"
                )
            return v
        if k == "floats":
            return self._numbers(key, v, opt, scalar_ok=False, length=opt.length)
        if k == "float_or_floats":
            return self._numbers(key, v, opt, scalar_ok=True, length=None)
        if k == "three":
            out = self._numbers(key, v, opt, scalar_ok=True, length=3)
            return (out, out, out) if isinstance(out, float) else out
        if k == "spans":
            return self._spans(key, v)
        return opt.check(v, lambda msg: self.error(key, msg)) if opt.check else v

    def _spans(self, key, v):
        ok = (
            isinstance(v, list | tuple)
            and v
            and all(
                isinstance(f, list | tuple) and len(f) == 2 and all(is_number(x) for x in f)
                for f in v
            )
        )
        if not ok:
            raise self.error(
                key, f"{key} = {format_value(v)} must be a list of [r1, r2] spans (r/R)"
            )
        for r1, r2 in v:
            if not (math.isfinite(r1) and math.isfinite(r2) and 0.0 <= r1 < r2 <= 1.0):
                raise self.error(
                    key,
                    f"span [{r1}, {r2}] is outside the allowed range 0 <= r1 < r2 <= 1 (r/R)",
                )
        return tuple((float(a), float(b)) for a, b in v)

    def given(self, options: Iterable[Option]) -> dict[str, Any]:
        """``{key: value}`` as given (defaults filled in), not validated: for values that the
        object built from them validates against the same options.

        Parameters
        ----------
        options : iterable of Option
            The options (declared as allowed; required ones must be present).

        Returns
        -------
        dict of str to object
        """
        return {opt.key: self._get(opt.key, opt.default)[0] for opt in options}

    def read_all(self, options: Iterable[Option]) -> dict[str, Any]:
        """``{key: value}`` of every option (defaults filled in; ``None`` for absent ones).

        Parameters
        ----------
        options : iterable of Option
            The options to read (see :meth:`read`).

        Returns
        -------
        dict of str to object
        """
        return {opt.key: self.read(opt) for opt in options}

    def table(self, key: str, *, required: bool = False) -> Table | None:
        """The sub-table ``key`` (``None`` when absent), declared as allowed.

        Parameters
        ----------
        key : str
            Key of the sub-table.
        required : bool, optional
            Raise when the sub-table is absent.

        Returns
        -------
        Table or None
            The sub-table, named ``<section>.<key>`` in messages.

        Raises
        ------
        InputError
            If the value of ``key`` is not a table, or it is required and absent.
        """
        if key not in self.allowed:
            self.allowed.append(key)
        name = key if self.name == TOP else f"{self.name}.{key}"
        if key not in self.data:
            if required:
                raise self.error_class(f"{self._prefix}missing required section [{name}]")
            return None
        return Table(self.data[key], name, self.source, self.error_class)

    def tables(self, key: str, name_key: str | None = None) -> list[Table]:
        """The array of tables ``[[key]]`` (empty when absent), declared as allowed.

        Parameters
        ----------
        key : str
            Key of the array.
        name_key : str, optional
            A key whose string value names an entry in messages
            (``[[parameter]] #2 ('rg')``).

        Returns
        -------
        list of Table
            One per entry, labelled ``[[<key>]] #<n>`` (1-based) in messages.

        Raises
        ------
        InputError
            If the value is not an array of tables.
        """
        if key not in self.allowed:
            self.allowed.append(key)
        entries = self.data.get(key, [])
        label = f"[[{key if self.name == TOP else f'{self.name}.{key}'}]]"
        if not isinstance(entries, list):
            raise file_error(
                self.error_class,
                self.source,
                label,
                f"{key} = {format_value(entries)} must be an array of tables {label}",
            )
        out = []
        for i, entry in enumerate(entries):
            where = f"{label} #{i + 1}"
            name = entry.get(name_key) if name_key and isinstance(entry, dict) else None
            if isinstance(name, str) and name:
                where += f" ('{name}')"
            out.append(Table(entry, key, self.source, self.error_class, label=where))
        return out

    def finish(self) -> None:
        """Reject every key that no read declared, naming it and the allowed keys."""
        unknown = [k for k in self.data if k not in self.allowed]
        if unknown:
            allowed = ", ".join(self.allowed) or "(none)"
            hint = did_you_mean(unknown[0], self.allowed)
            raise self.error_class(
                f"{self._prefix}unknown key '{unknown[0]}' in {self.label}{hint}; "
                f"allowed keys: {allowed}"
            )


def options_markdown(options: Sequence[Option]) -> str:
    """A markdown table of options: key, type/allowed values, default, unit, description.

    Parameters
    ----------
    options : sequence of Option
        The options, in table order.

    Returns
    -------
    str
        The table, one row per option (``|`` in cells escaped).
    """
    lines = [
        "| key | allowed | default | unit | description |",
        "|---|---|---|---|---|",
    ]
    for o in options:
        cells = [f"`{o.key}`", o.allowed_text(), o.default_text(), o.unit or "", o.doc]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


_TYPES = {"floats": "tuple of float", "float_or_floats": "float or tuple of float",
          "three": "tuple of 3 float", "spans": "tuple of spans", "raw": "object"}  # fmt: skip


def document_options(*options: Option) -> Callable[[type], type]:
    """A class decorator: the line ``{options}`` of the class docstring becomes a numpydoc
    entry per option (type, description, unit, allowed values, default).

    A dataclass whose fields are options documents them once, in the declaration.

    Parameters
    ----------
    *options : Option
        The options, in docstring order.

    Returns
    -------
    callable
        The decorator.
    """

    def entry(o: Option, indent: str) -> str:
        kind = _TYPES.get(o.kind, o.kind) + (" or None" if o.default is None else "")
        text = o.summary()
        return f"{indent}{o.key} : {kind}\n{indent}    {text[:1].upper()}{text[1:]}."

    def decorate(cls: type) -> type:
        lines = (cls.__doc__ or "").split("\n")
        for i, line in enumerate(lines):
            if line.strip() == "{options}":
                indent = line[: len(line) - len(line.lstrip())]
                lines[i] = "\n".join(entry(o, indent) for o in options)
        cls.__doc__ = "\n".join(lines)
        return cls

    return decorate


def reference_markdown(title: str, origin: str, intro: str, sections: Iterable) -> str:
    """A generated file-format reference: title, intro, then a heading, text and options table
    per section.

    Parameters
    ----------
    title : str
        The page title.
    origin : str
        The module that declares the format (named in the do-not-edit comment).
    intro : str
        The first paragraph.
    sections : iterable of (str, str, sequence of Option)
        ``(heading, text, options)``: a markdown heading, a paragraph (may be empty) and the
        options tabulated (may be empty).

    Returns
    -------
    str
    """
    out = [f"# {title}", "", f"<!-- generated from {origin} by `make schema-doc`; do not edit "
           "by hand -->", "", intro]  # fmt: skip
    for heading, text, options in sections:
        out += ["", heading] + (["", text] if text else [])
        out += ["", options_markdown(options)] if options else []
    return "\n".join(out) + "\n"
