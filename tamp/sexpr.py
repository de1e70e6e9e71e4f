"""PDDL text as nested lists of located words.

Every word remembers the file, line and column it came from, so that an error found
anywhere later (by our checks or by the Fast Downward parser we hand the lists to) can
point at the place in the file.  Words are ``str`` subclasses: code written for plain
nested lists of strings, such as the Fast Downward parser, takes them unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


class InputError(Exception):
    """A problem with the user's input: reported as one message, never a traceback."""

    def __init__(self, message: str, where: "Location | None" = None) -> None:
        self.message = message
        self.where = where
        super().__init__(str(self))

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message


@dataclass(frozen=True)
class Location:
    file: str
    line: int
    column: int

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
    """A parenthesised PDDL block; ``where`` is the position of its '('."""

    where: Location

    def __init__(self, where: Location) -> None:
        super().__init__()
        self.where = where


SExpr = Word | Block


def location_of(item: object) -> Location | None:
    """The position of a word, or of the first located thing inside a block."""
    where = getattr(item, "where", None)
    if where is not None:
        return where
    if isinstance(item, list):
        for part in item:
            found = location_of(part)
            if found is not None:
                return found
    return None


# Blocks that only belong directly inside (define ...), and words that only belong in an action.
SECTION_HEADS = frozenset({":action", ":durative-action", ":derived", ":predicates", ":types",
                           ":constants", ":functions", ":requirements", ":objects", ":init", ":goal",
                           ":metric", ":domain", ":modules"})
ACTION_KEYS = frozenset({":parameters", ":precondition", ":effect"})
ACTION_HEADS = frozenset({":action", ":durative-action"})


def parse_text(text: str, file: str) -> Block:
    """Read one top-level block.  Comments (';' to end of line) are skipped.

    A '?' always starts a new word, as in Fast Downward's reader, so that IPC files
    written like ``(aircraft?a)`` still load.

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
    for line_number, line in enumerate(text.splitlines(), start=1):
        line = line.split(";", 1)[0]
        column = 0
        length = len(line)
        while column < length:
            char = line[column]
            if char.isspace():
                column += 1
                continue
            where = Location(file, line_number, column + 1)
            if char == "(":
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
                column += 1
            elif char == ")":
                if not stack:
                    raise InputError("unbalanced ')'", where)
                stack.pop()
                if not stack:
                    top_closed = where
                column += 1
            else:
                end = column + 1
                while end < length and not line[end].isspace() and line[end] not in "()?;":
                    end += 1
                text_word = line[column:end]
                if not text_word.isascii():
                    raise InputError(f"non-ASCII character in {text_word!r}", where)
                if not stack:
                    raise InputError(f"expected '(' but found {text_word!r}", where)
                word = Word(text_word.lower(), where, text_word)
                if unclosed is None:
                    unclosed = _misplaced(stack, word)
                stack[-1].append(word)
                column = end
    if stack:
        if unclosed is not None:
            block, word = unclosed
            raise InputError(f"missing ')': the block opened here is not closed before '{word}' at "
                             f"{word.where.line}:{word.where.column}", block.where)
        raise InputError("missing ')': the block opened here is never closed", stack[-1].where)
    if top is None:
        raise InputError("the file holds no PDDL block", Location(file, max(line_number, 1), 1))
    return top


def _misplaced(stack: list[Block], word: Word) -> "tuple[Block, Word] | None":
    """The open block that should have been closed before ``word``, if ``word`` cannot be in it."""
    innermost = stack[-1]
    if not innermost and word in SECTION_HEADS and len(stack) > 2:
        return stack[-2], word  # a section opened inside something other than (define ...)
    if word in ACTION_KEYS and innermost and innermost[0] not in ACTION_HEADS:
        return innermost, word  # e.g. the precondition's (and ... swallows :effect
    return None


def parse_file(path: str | Path) -> Block:
    path = Path(path)
    try:
        text = path.read_text(encoding="latin-1")
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from None
    return parse_text(text, str(path))


def to_text(item: object, indent: int = 0) -> str:
    """Write a nested list back as PDDL (one block per line below the top level)."""
    if not isinstance(item, list):
        return str(item)
    if not item:
        return "()"
    flat = "(" + " ".join(to_text(part) for part in item) + ")"
    if len(flat) + indent <= 100 or indent > 0:
        return flat
    inner = "\n".join("  " + to_text(part, indent + 2) for part in item[1:])
    return f"({to_text(item[0])}\n{inner})"
