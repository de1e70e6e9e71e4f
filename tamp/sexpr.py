"""PDDL text as nested lists of located words.

Every word remembers the file, line and column it came from, so that an error found
anywhere later (by our checks or by the Fast Downward parser we hand the lists to) can
point at the place in the file.  Words are ``str`` subclasses: code written for plain
nested lists of strings, such as the Fast Downward parser, takes them unchanged.

A located word costs about ten times a plain string (a ``str`` subclass cannot have
slots, so each one carries a dictionary), which for a 5 MB ``:init`` is half a gigabyte.
So there is a second, *lean* reading (``located=False``): the same lists, but the words are
plain shared strings and only the top-level block knows its position.  ``tamp.loading``
reads lean and, only when a mistake is found, reads again located for the message.

Limits of what is read, each reported at its place:

* files must be regular files in UTF-8 (a UTF-8 byte-order mark is skipped);
* names are ASCII without control characters (tab, form feed and vertical tab are spaces;
  a carriage return ends a line as a line feed does);
* blocks nest at most ``MAX_NESTING`` deep.  Deeper input is certainly not a real task,
  and the passes after this one (the Fast Downward translator's among them) recurse once
  or twice per level: rejecting it here keeps them far from Python's recursion limit.
"""

from __future__ import annotations

import codecs
import contextlib
import gc
import os
import re
import stat
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

from tamp.records import FrozenRecord

MAX_NESTING = 1000


class InputError(Exception):
    """A problem with the user's input: reported as one message, never a traceback."""

    def __init__(self, message: str, where: "Location | None" = None) -> None:
        self.message = message
        self.where = where
        super().__init__(str(self))

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message


class Location(FrozenRecord):
    """Where a word or block was written (a frozen record: hashable, compared by its fields)."""

    __slots__ = _fields = ("file", "line", "column")
    file: str
    line: int
    column: int

    def __init__(self, file: str, line: int, column: int) -> None:
        object.__setattr__(self, "file", file)
        object.__setattr__(self, "line", line)
        object.__setattr__(self, "column", column)

    def __hash__(self) -> int:
        return hash((self.file, self.line, self.column))

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


class Word(str):
    """A lower-cased PDDL word that knows where it was written; ``raw`` keeps its case."""

    where: Location
    raw: str

    def __new__(cls, text: str, where: Location, raw: str | None = None) -> "Word":
        word = super().__new__(cls, text)
        word.where = where
        word.raw = text if raw is None else raw
        return word


class Block(list):
    """A parenthesised PDDL block; ``where`` is the position of its '(' (None if unknown)."""

    __slots__ = ("where", "open_at_end")

    def __init__(self, where: "Location | None") -> None:
        super().__init__()
        self.where = where
        self.open_at_end = False  # a top-level block whose ')' is missing at the end of its file


SExpr = Word | Block


def location_of(item: object) -> Location | None:
    """The position of a word, or of the first located thing inside a block (depth first)."""
    pending = [item]
    while pending:
        current = pending.pop()
        where = getattr(current, "where", None)
        if where is not None:
            return where
        if isinstance(current, list):
            pending.extend(reversed(current))
    return None


def raw_text(word: str) -> str:
    """``word`` as written (case kept) when it is located, else the word itself."""
    return getattr(word, "raw", word)


# Blocks that only belong directly inside (define ...), and words that only belong in an action.
SECTION_HEADS = frozenset({":action", ":durative-action", ":derived", ":predicates", ":types",
                           ":constants", ":functions", ":requirements", ":objects", ":init", ":goal",
                           ":metric", ":domain", ":modules", ":constraints"})
ACTION_KEYS = frozenset({":parameters", ":precondition", ":effect"})
ACTION_HEADS = frozenset({":action", ":durative-action"})

# A '?' always starts a word; ';' starts a comment.  Whitespace is ASCII whitespace only, so
# that a no-break space inside a name is reported rather than silently splitting it.
TOKEN = re.compile(r"[()]|\?[^ \t\f\v()?;]*|[^ \t\f\v()?;]+")
LEAN_TOKEN = re.compile(r"[()]|\?[^ \t\n\r\f\v()?;]*|[^ \t\n\r\f\v()?;]+")
COMMENT = re.compile(r";[^\r\n]*")
LINE_BREAK = re.compile(r"\r\n?|\n")
CONTROL = re.compile(r"[\x00-\x08\x0e-\x1f\x7f]")
CONTROL_NAMES = {0: "NUL", 7: "BEL", 8: "BS", 27: "ESC", 127: "DEL"}

CHUNK = 1 << 20  # characters the lean reader tokenizes at a time (bounds its temporary list)

Check = Callable[[], None]  # raises tamp.search.base.SearchTimeout once the deadline has passed


def no_deadline() -> None:
    return None


def parse_text(text: str, file: str, located: bool = True, check: Check = no_deadline) -> Block:
    """Read one top-level block.  Comments (';' to end of line) are skipped.

    A '?' always starts a new word, as in Fast Downward's reader, so that IPC files
    written like ``(aircraft?a)`` still load.

    With ``located`` False the words are plain strings and inner blocks plain lists (see
    the module's docstring); any mistake found then is reported by a located reading, so
    the message is the same either way.  ``check`` is called now and then; it raises to
    stop a reading that has run past the time limit.
    """
    with collector_paused():
        if not located:
            lean = _parse_lean(text, file, check)
            if lean is not None:
                return lean
        return _parse_located(text, file, check)


@contextlib.contextmanager
def recursion_room(frames: int = 8 * MAX_NESTING) -> Iterator[None]:
    """Python's recursion limit raised by ``frames`` for the duration.

    The passes over formulas (ours and the Fast Downward translator's) recurse once or
    twice per level of nesting, a few frames more in places; ``MAX_NESTING`` levels need
    more than Python's default limit of 1000 frames.
    """
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(old + frames)
    try:
        yield
    finally:
        sys.setrecursionlimit(old)


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off for the duration (back to its former state after).

    Reading and grounding create millions of small objects that stay alive; each of them
    makes the collector scan everything allocated so far again, which tripled the time of
    large loads.  Nothing here builds reference cycles worth collecting early.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            if not gc.get_freeze_count():
                # What was made meanwhile goes straight to the oldest generation: else the first
                # collections after this scan all of it twice more (2 s after a large grounding).
                gc.freeze()
                gc.unfreeze()
            gc.enable()


def _parse_located(text: str, file: str, check: Check) -> Block:
    """The located reading.

    When a ')' is missing, the block left open at the end of the file is usually the
    outermost ``(define``, far from the mistake.  So the reader also notes the first
    block that swallows something that cannot be inside it (an ``(:action`` inside an
    action, an ``:effect`` inside a precondition): that block is the one not closed.
    """
    stack: list[Block] = []
    top: Block | None = None
    top_closed: Location | None = None
    unclosed: tuple[Block, Word] | None = None  # (block that should have been closed, what it swallowed)
    line_number = 0
    for line_number, line in enumerate(LINE_BREAK.split(text), start=1):
        if not line_number % 4096:
            check()
        cut = line.find(";")
        if cut >= 0:
            line = line[:cut]
        for match in TOKEN.finditer(line):
            token = match.group()
            if token == ")":
                if not stack:
                    raise InputError("unbalanced ')'", Location(file, line_number, match.start() + 1))
                stack.pop()
                if not stack:
                    top_closed = Location(file, line_number, match.start() + 1)
                continue
            where = Location(file, line_number, match.start() + 1)
            if token == "(":
                block = Block(where)
                if stack:
                    stack[-1].append(block)
                elif top is not None:
                    raise InputError(f"text after the end of the top-level block, which the ')' at "
                                     f"{top_closed.line}:{top_closed.column} closes: is that ')' one too many?",
                                     where)
                else:
                    top = block
                stack.append(block)
                if len(stack) > MAX_NESTING:
                    raise InputError(f"blocks nested more than {MAX_NESTING} deep: this planner reads at most "
                                     f"{MAX_NESTING} levels of parentheses", where)
            else:
                _check_characters(token, file, line_number, match.start())
                if not stack:
                    raise InputError(f"expected '(' but found {token!r}", where)
                word = Word(token.lower(), where, token)
                if unclosed is None:
                    unclosed = _misplaced(stack, word)
                stack[-1].append(word)
    if stack:
        if unclosed is not None:
            block, word = unclosed
            raise InputError(f"missing ')': the block opened here is not closed before '{word}' at "
                             f"{word.where.line}:{word.where.column}", block.where)
        if len(stack) > 1:
            raise InputError("missing ')': the block opened here is never closed", stack[-1].where)
        stack[0].open_at_end = True
    if top is None:
        if text.endswith(("\n", "\r")):
            line_number -= 1  # the empty piece after the last line break is no line
        raise InputError("the file holds no PDDL block", Location(file, max(line_number, 1), 1))
    return top


def _check_characters(token: str, file: str, line: int, start: int) -> None:
    """Names are printable ASCII: point at the first character that is not."""
    if token.isascii() and CONTROL.search(token) is None:
        return
    for offset, char in enumerate(token):
        where = Location(file, line, start + offset + 1)
        if not char.isascii():
            raise InputError(f"non-ASCII character {char!r} (U+{ord(char):04X}) in {token!r}: "
                             f"PDDL names are ASCII", where)
        if CONTROL.match(char):
            name = CONTROL_NAMES.get(ord(char), "a control character")
            raise InputError(f"control character U+{ord(char):04X} ({name}) in {token!r}: "
                             f"names are printable ASCII (is this a binary file?)", where)


def _parse_lean(text: str, file: str, check: Check) -> Block | None:
    """The lean reading, or None when the text holds a mistake (the located reading reports it).

    Words are shared: each distinct word is one string however often it is written.  Only
    the top block is a located ``Block``; the rest are plain lists.
    """
    if ";" in text:
        text = COMMENT.sub("", text)  # keeps every line break, so lines and columns are unchanged
    distinct: dict[str, str] = {}
    lowered: dict[str, str] = {}
    stack: list[list] = []
    top: list | None = None
    position, length = 0, len(text)
    while position < length:
        end = text.find("\n", position + CHUNK)
        end = length if end < 0 else end + 1
        for token in LEAN_TOKEN.findall(text, position, end):
            if token == "(":
                block: list = []
                if stack:
                    stack[-1].append(block)
                elif top is None:
                    top = block
                else:
                    return None
                stack.append(block)
                if len(stack) > MAX_NESTING:
                    return None
            elif token == ")":
                if not stack:
                    return None
                stack.pop()
            else:
                if not stack:
                    return None
                word = distinct.get(token)
                if word is None:
                    lower = token.lower()
                    word = distinct[token] = lowered.setdefault(lower, lower)
                stack[-1].append(word)
        position = end
        check()
    if len(stack) > 1 or top is None:
        return None
    if not text.isascii() or CONTROL.search(text) is not None:
        if any(not word.isascii() or CONTROL.search(word) is not None for word in distinct):
            return None
    opening = text.index("(")
    lines = LINE_BREAK.split(text[:opening])
    result = Block(Location(file, len(lines), len(lines[-1]) + 1))
    result.extend(top)
    result.open_at_end = bool(stack)
    return result


def open_at_end_warning(block: Block) -> str | None:
    """What to tell the user about a file whose only fault is that its top-level block is still
    open at the end: it is read as if closed there, since published benchmark files (the RA-L
    2018 TAMP benchmarks' blocksworld and clutter problems) end so; a file cut short after a
    complete section looks the same, hence the warning."""
    if not block.open_at_end:
        return None
    where = block.where
    return (f"warning: {where.file}:{where.line}:{where.column}: the top-level block opened here is not closed "
            f"at the end of the file (a ')' is missing); read as if it were")


def _misplaced(stack: list[Block], word: Word) -> "tuple[Block, Word] | None":
    """The open block that should have been closed before ``word``, if ``word`` cannot be in it."""
    innermost = stack[-1]
    if not innermost and word in SECTION_HEADS and len(stack) > 2:
        return stack[-2], word  # a section opened inside something other than (define ...)
    if word in ACTION_KEYS and innermost and not (isinstance(innermost[0], str) and innermost[0] in ACTION_HEADS):
        return innermost, word  # e.g. the precondition's (and ... swallows :effect
    return None


def parse_file(path: str | Path, located: bool = True, check: Check = no_deadline) -> Block:
    path = Path(path)
    return parse_text(read_source(path), str(path), located, check)


FILE_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
              (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
              (stat.S_ISSOCK, "a socket"))


def read_source(path: Path) -> str:
    """The text of the PDDL file ``path``.

    Only a regular file is read, and its kind is found by ``stat`` before it is opened:
    opening a FIFO would wait for a writer, and reading ``/dev/zero`` never ends.
    """
    try:
        status = path.stat()
        if not stat.S_ISREG(status.st_mode):
            kind = next((name for test, name in FILE_KINDS if test(status.st_mode)), "not a regular file")
            raise InputError(f"cannot read {path}: it is {kind}, not a PDDL file")
        with open(path, "rb") as stream:
            if not stat.S_ISREG(os.fstat(stream.fileno()).st_mode):  # replaced since the stat
                raise InputError(f"cannot read {path}: it is not a regular file")
            data = stream.read()
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror or error}") from None
    return decode(data, str(path))


UTF16_OR_32 = ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
               (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16"))


def decode(data: bytes, file: str) -> str:
    """UTF-8 bytes -> text.  A UTF-8 byte-order mark is dropped; anything else is named.

    Editors on Windows often save UTF-16 ("Unicode"), which reads as a NUL between every
    two letters; that is said in so many words, with or without a byte-order mark.
    """
    for mark, name in UTF16_OR_32:
        if data.startswith(mark):
            raise InputError(f"{file}: file is {name} encoded; PDDL files must be UTF-8")
    if _looks_like_utf16(data[:64]):
        raise InputError(f"{file}: file is UTF-16 encoded (no byte-order mark); PDDL files must be UTF-8")
    skipped = 0
    if data.startswith(codecs.BOM_UTF8):
        skipped = len(codecs.BOM_UTF8)
        data = data[skipped:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        before = data[:error.start].decode("utf-8")
        lines = LINE_BREAK.split(before)
        where = Location(file, len(lines), len(lines[-1]) + 1)
        raise InputError(f"invalid UTF-8 at byte {error.start + skipped} (0x{data[error.start]:02x}): "
                         f"PDDL files must be UTF-8 (or plain ASCII)", where) from None


def _looks_like_utf16(head: bytes) -> bool:
    """A NUL in every other byte and in no other: ASCII text saved as UTF-16 without a mark."""
    even, odd = head[0::2], head[1::2]
    return len(head) >= 4 and ((odd.count(0) == len(odd) and even.count(0) == 0)
                               or (even.count(0) == len(even) and odd.count(0) == 0))


def to_text(item: object, indent: int = 0) -> str:
    """Write a nested list back as PDDL (one block per line below the top level)."""
    if not isinstance(item, list):
        return str(item)
    if not item:
        return "()"
    flat = _flat_text(item)
    if len(flat) + indent <= 100 or indent > 0:
        return flat
    inner = "\n".join("  " + to_text(part, indent + 2) for part in item[1:])
    return f"({to_text(item[0])}\n{inner})"


def _flat_text(item: list) -> str:
    """``item`` on one line, without recursion (blocks may nest ``MAX_NESTING`` deep)."""
    pieces: list[str] = []
    pending: list = [item]
    while pending:
        current = pending.pop()
        if isinstance(current, list):
            if pieces and pieces[-1] != "(":
                pieces.append(" ")
            pieces.append("(")
            pending.append(_CLOSE)
            pending.extend(reversed(current))
        elif current is _CLOSE:
            pieces.append(")")
        else:
            if pieces and pieces[-1] != "(":
                pieces.append(" ")
            pieces.append(str(current))
    return "".join(pieces)


_CLOSE = object()
