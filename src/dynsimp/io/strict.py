"""Reading untrusted input: bounded file reads, declared encodings, strict YAML and strict numbers.

Every reader of :mod:`dynsimp.io` goes through these helpers, so that a hostile or odd file is
refused with one :class:`~dynsimp.model.ModelError` naming it, never crashes, hangs or is read
as something else than what it says:

* :func:`read_bytes` reads regular files only (a FIFO, device, socket or directory is refused
  without blocking), at most :data:`MAX_FILE_BYTES`, and turns every OS error (missing file, no
  permission) into a ``ModelError``; :func:`check_regular` does the same checks for files that
  another library opens (MuJoCo's includes and meshes).
* :func:`decode_xml` and :func:`decode_yaml` honour a byte-order mark and (XML) the
  ``encoding=`` of the declaration; a decode failure names the file and the byte offset.
* :func:`load_yaml` refuses aliases (``*name``: the "billion laughs" of YAML), nesting deeper
  than :data:`MAX_YAML_DEPTH` and duplicate keys (naming the key and its line); only plain
  decimal numbers are numbers (``1_0``, ``0x10``, ``1:30``, ``.inf`` stay text, which
  :func:`strict_number` then refuses), and only ``true``/``false`` are booleans.
* :func:`strict_number` accepts decimal numbers only (``-1.5e-3``): no underscores, no hex, no
  ``inf``/``nan``, at most :data:`MAX_NUMBER_CHARS` characters, and the value must be finite.

Example:
    >>> load_yaml("mass: 1_0\\nname: on\\n")
    {'mass': '1_0', 'name': 'on'}
    >>> strict_number("1_0")
    Traceback (most recent call last):
    ...
    ValueError: '1_0' is not a decimal number
    >>> load_yaml("a: 1\\na: 2\\n", file="arm.yaml")
    Traceback (most recent call last):
    ...
    dynsimp.model.ModelError: arm.yaml: duplicate key 'a' on line 2 (first on line 1)
"""

from __future__ import annotations

import codecs
import math
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from ..model import ModelError

#: Largest input file read (bytes). The largest URDF of example-robot-data is about 0.3 MB.
MAX_FILE_BYTES = 32 * 2**20
#: Deepest nesting of YAML collections; a model file nests five levels.
MAX_YAML_DEPTH = 32
#: Longest text of one number: more digits than a float64 carries are no measurement.
MAX_NUMBER_CHARS = 40

_DECIMAL = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")
_INTEGER = re.compile(r"[-+]?[0-9]+")
_XML_DECLARATION = re.compile(rb"""^<\?xml[^>]*?encoding\s*=\s*["']([A-Za-z0-9._-]+)["']""")
_BOMS = (
    (codecs.BOM_UTF32_LE, "utf-32"),
    (codecs.BOM_UTF32_BE, "utf-32"),
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)


def _kind(mode: int) -> str:
    """What a non-regular file is, in words."""
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _refuse_special(mode: int, name: str, what: str) -> None:
    if stat.S_ISDIR(mode):
        raise ModelError(f"cannot read{what}: it is a directory", file=name)
    if not stat.S_ISREG(mode):
        raise ModelError(f"cannot read{what}: it is {_kind(mode)}, not a regular file", file=name)


def check_regular(path: str | Path, *, limit: int = MAX_FILE_BYTES, what: str = "") -> None:
    """Refuse, without opening it, a path that is not a regular file of at most ``limit`` bytes
    (for files another library opens itself: MuJoCo's includes and meshes). ``what`` says what
    the file is for (``" the include"``).

    Example:
        >>> check_regular("/dev/zero")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: /dev/zero: cannot read: it is a character device, not a regular file
    """
    name = str(path)
    try:
        info = os.stat(path)
    except OSError as exc:
        raise ModelError(f"cannot read{what}: {exc.strerror or exc}", file=name) from None
    except ValueError as exc:  # an embedded NUL in the name
        raise ModelError(f"cannot read{what}: {exc}", file=name) from None
    _refuse_special(info.st_mode, name, what)
    if info.st_size > limit:
        raise ModelError(f"{what.strip() or 'file'} is larger than {_size(limit)}; refused", file=name)


def _size(limit: int) -> str:
    return f"{limit // 2**20} MiB" if limit >= 2**20 else f"{limit} bytes"


def read_bytes(path: str | Path, *, limit: int = MAX_FILE_BYTES, what: str = "") -> bytes:
    """The bytes of a regular file, at most ``limit`` of them; any OS error, and a FIFO, device,
    socket or directory, is a one-line ``ModelError`` (checked before opening, and again on the
    open descriptor, which is opened non-blocking so that a FIFO cannot hang the read).

    Example:
        >>> read_bytes("/")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: /: cannot read: it is a directory
    """
    name = str(path)
    check_regular(path, limit=limit, what=what)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ModelError(f"cannot read{what}: {exc.strerror or exc}", file=name) from None
    try:
        # the path may have been swapped for a FIFO between the check and the open
        _refuse_special(os.fstat(fd).st_mode, name, what)
        with os.fdopen(fd, "rb", closefd=False) as handle:
            data = handle.read(limit + 1)
    except OSError as exc:
        raise ModelError(f"cannot read{what}: {exc.strerror or exc}", file=name) from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise ModelError(f"{what.strip() or 'file'} is larger than {_size(limit)}; refused", file=name)
    return data


def _decode(data: bytes, encoding: str, file: str) -> str:
    try:
        return data.decode(encoding)
    except LookupError:
        raise ModelError(f"unknown encoding {encoding!r} declared", file=file, field="encoding") from None
    except UnicodeDecodeError as exc:
        raise ModelError(
            f"not valid {exc.encoding} text: byte 0x{data[exc.start]:02x} at offset {exc.start} "
            f"cannot be decoded ({exc.reason})",
            file=file,
            field="encoding",
        ) from None


def _bom(data: bytes) -> str | None:
    return next((encoding for mark, encoding in _BOMS if data.startswith(mark)), None)


def decode_xml(data: bytes, *, file: str, keep_declaration: bool = False) -> str:
    """Text of an XML document: by its byte-order mark, else the declared encoding, else UTF-8.
    The XML declaration is removed (the text no longer is in the declared encoding); with
    ``keep_declaration`` it is kept (a document written back keeps it), without its ``encoding``
    unless that was UTF-8, so that it stays true of the text.

    Example:
        >>> decode_xml('<?xml version="1.0" encoding="ISO-8859-1"?><robot name="é"/>'.encode("latin-1"), file="r")
        '<robot name="é"/>'
    """
    encoding = _bom(data)
    if encoding is None:
        declared = _XML_DECLARATION.match(data.lstrip())
        encoding = declared.group(1).decode("ascii") if declared else "utf-8"
    text = _decode(data, encoding, file)
    if keep_declaration:
        if encoding.replace("-", "").replace("_", "").lower() in ("utf8", "utf8sig"):
            return text.lstrip("\ufeff")
        return re.sub(r"""^(\s*<\?xml[^>]*?)\s+encoding\s*=\s*["'][^"']*["']""", r"\1", text.lstrip("\ufeff"), count=1)
    return re.sub(r"^\s*<\?xml[^>]*\?>", "", text, count=1)


class _Root(Exception):
    """Raised by the expat handler at the first element: its name is all :func:`root_element` needs."""


def root_element(text: str, *, file: str) -> str:
    """The name of an XML document's root element, read with expat up to its start tag only
    (comments, processing instructions and a DOCTYPE before it are skipped, not searched for
    words; expat refuses entity-expansion bombs itself).

    Example:
        >>> root_element('<!-- a <robot> in a comment --><mujoco model="m"/>', file="m.xml")
        'mujoco'
    """
    import xml.parsers.expat

    parser = xml.parsers.expat.ParserCreate()

    def start(name: str, attributes: dict) -> None:
        raise _Root(name)

    parser.StartElementHandler = start
    try:
        parser.Parse(text, True)
    except _Root as found:
        return str(found.args[0])
    except xml.parsers.expat.ExpatError as exc:
        raise ModelError(f"not a valid XML document ({xml.parsers.expat.errors.messages[exc.code]}, "
                         f"line {exc.lineno}, column {exc.offset + 1})", file=file) from None
    raise ModelError("not a valid XML document (no root element)", file=file)


def decode_yaml(data: bytes, *, file: str) -> str:
    """Text of a YAML file: UTF-8, or UTF-16/32 with a byte-order mark (the YAML 1.2 rule)."""
    return _decode(data, _bom(data) or "utf-8", file)


def strict_number(value: Any) -> float:
    """A finite float from an int, a float or decimal text; ``ValueError`` for anything else.

    Example:
        >>> strict_number("-1.5e-3"), strict_number(2)
        (-0.0015, 2.0)
        >>> strict_number(10**400)
        Traceback (most recent call last):
        ...
        ValueError: a 401-digit integer is not a finite float64
    """
    if isinstance(value, bool):
        raise ValueError(f"{value!r} is not a number")
    if isinstance(value, int):
        try:
            return float(value)
        except OverflowError:
            raise ValueError(f"a {len(str(abs(value)))}-digit integer is not a finite float64") from None
    if isinstance(value, float):
        result = value
    elif isinstance(value, str):
        text = value.strip()
        if len(text) > MAX_NUMBER_CHARS:
            raise ValueError(f"{text[:20]}... ({len(text)} characters) is too long for a number")
        if not _DECIMAL.fullmatch(text):
            raise ValueError(f"{value!r} is not a decimal number")
        result = float(text)
    else:
        raise ValueError(f"{value!r} is not a number")
    if not math.isfinite(result):
        raise ValueError(f"{value!r} is not a finite number")
    return result


class _StrictResolver(yaml.resolver.BaseResolver):
    """YAML 1.1 resolution without its surprises: plain decimal numbers only, true/false only."""


class _Refused(yaml.YAMLError):
    """A YAML feature or content a model file may not use; the message names the line."""


for _first, _resolvers in yaml.resolver.Resolver.yaml_implicit_resolvers.items():
    for _tag, _regexp in _resolvers:
        if _tag == "tag:yaml.org,2002:null":
            _StrictResolver.add_implicit_resolver(_tag, _regexp, [_first])
_StrictResolver.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|false)$"), list("tf"))
_StrictResolver.add_implicit_resolver("tag:yaml.org,2002:int", re.compile(r"^[-+]?[0-9]+$"), list("-+0123456789"))
_StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))(?:[eE][-+]?[0-9]+)?$"),
    list("-+0123456789."),
)


class _StrictLoader(
    yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, yaml.composer.Composer,
    yaml.constructor.SafeConstructor, _StrictResolver,
):  # fmt: skip
    """SafeLoader refusing aliases, deep nesting and duplicate keys; strict scalars."""

    def __init__(self, stream: str) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        _StrictResolver.__init__(self)
        self._depth = 0

    def compose_node(self, parent, index):
        event = self.peek_event()
        line = event.start_mark.line + 1
        if isinstance(event, yaml.events.AliasEvent):
            raise _Refused(f"alias *{event.anchor} on line {line} refused: a model file may not repeat nodes")
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            raise _Refused(f"nested deeper than {MAX_YAML_DEPTH} levels (line {line})")
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            try:
                if key in seen:
                    raise _Refused(f"duplicate key {key!r} on line {line} (first on line {seen[key]})")
                seen[key] = line
            except TypeError:  # an unhashable key (a list): the base class refuses it
                continue
        return super().construct_mapping(node, deep=deep)

    def construct_strict_int(self, node) -> int | str:
        """A decimal integer; other text stays text, for the reader to refuse naming its field."""
        text = self.construct_scalar(node)
        if isinstance(text, str) and _INTEGER.fullmatch(text.strip()) and len(text) <= MAX_NUMBER_CHARS:
            return int(text)
        return text

    def construct_strict_float(self, node) -> float | str:
        text = self.construct_scalar(node)
        try:
            return strict_number(text)
        except ValueError:
            return text


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _StrictLoader.construct_strict_int)
_StrictLoader.add_constructor("tag:yaml.org,2002:float", _StrictLoader.construct_strict_float)


def load_yaml(text: str, *, file: str = "<string>") -> Any:
    """Parse YAML text with the strict loader; errors are ``ModelError`` naming the line.

    Example:
        >>> load_yaml("a: &x [1]\\nb: *x\\n", file="m.yaml")
        Traceback (most recent call last):
        ...
        dynsimp.model.ModelError: m.yaml: alias *x on line 2 refused: a model file may not repeat nodes
    """
    if len(text) > MAX_FILE_BYTES:
        raise ModelError(f"text is longer than {MAX_FILE_BYTES // 2**20} MiB", file=file)
    loader = None
    try:
        loader = _StrictLoader(text)  # the reader checks the characters here already
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        if isinstance(exc, _Refused):
            raise ModelError(str(exc), file=file) from None
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise ModelError(f"not valid YAML{where}: {problem}", file=file) from None
    except RecursionError:  # the depth bound above makes this unreachable; kept as a last guard
        raise ModelError("not valid YAML: nested too deeply", file=file) from None
    finally:
        if loader is not None:
            loader.dispose()
