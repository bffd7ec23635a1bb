"""Scenario files (TOML): grid map, regions, agents, options, propositions, task and learning settings.

:func:`parse_scenario` validates everything once and raises :class:`~ltlrl.errors.ScenarioError` naming
the file, line and column of the problem (with a "did you mean" for misspelled names). The format is
documented in ``docs/scenarios.md``.
"""

from __future__ import annotations

import dataclasses
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltlrl._io import read_text, sha256_text
from ltlrl.config import LearnConfig
from ltlrl.envs.grid import (
    ACTIONS,
    FREE,
    MAP_LEGEND,
    OBSTACLE,
    UNREACHABLE,
    WALL,
    Cell,
    GridMap,
    _grid_tables,
    _region_distances,
)
from ltlrl.errors import ScenarioError, clip, did_you_mean

if TYPE_CHECKING:
    from ltlrl.ltl.formula import Formula

__all__ = [
    "BUILTIN_PROPOSITIONS",
    "MAX_AGENTS",
    "MAX_JOINT_STATES",
    "MAX_MAP_CELLS",
    "MAX_SCENARIO_BYTES",
    "MAX_TOML_NESTING",
    "AgentSpec",
    "PropositionSpec",
    "Scenario",
    "ScenarioCost",
    "implied_invariants",
    "load_scenario",
    "parse_scenario",
    "scenario_cost",
]

#: Shared propositions every scenario defines: an agent on an obstacle cell; two agents meet or swap.
BUILTIN_PROPOSITIONS = ("collision", "obs")

# Limits, checked before any work that grows with them (docs/reference.md, "Limits"): a scenario beyond
# them is refused in a fraction of a second instead of running out of time or memory later.

#: The largest scenario file read, in bytes (a 1000 x 1000 map takes about 1 MB).
MAX_SCENARIO_BYTES = 2 * 1024 * 1024

#: The most grid cells (rows x columns, walls included).
MAX_MAP_CELLS = 1_000_000

#: The most agents.
MAX_AGENTS = 16

#: The most joint states (non-wall cells ** agents): joint states are numbered with 64-bit integers.
MAX_JOINT_STATES = 2**62

#: The deepest nesting of TOML arrays and inline tables (a scenario needs 3).
MAX_TOML_NESTING = 32

#: Bytes per (cell, agent, option) of the per-cell tables the learner and the verifier compile (numpy
#: tables plus the Python lists their inner loops read), measured on a 1000 x 1000 map (bench/
#: hardening_bench.py); :func:`scenario_cost` uses it to say what a scenario will cost up front.
TABLE_BYTES_PER_CELL_OPTION = 200

_TOP_KEYS = ("name", "description", "task", "map", "regions", "agents", "propositions", "actions", "slip",
             "forbidden", "learning")
_AGENT_KEYS = ("name", "start", "options")
_PROP_KEYS = ("region", "agent")
_IDENT = re.compile(r"[a-z_][a-zA-Z0-9_]*\Z")
_REGION_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_GO_TO = re.compile(r"go_to\((.*)\)\Z")
_MAP_BAD = re.compile(f"[^{re.escape(FREE + WALL + OBSTACLE)}A-Z1-9]")
_MAP_DIGIT = re.compile(r"[1-9]")


@dataclass(frozen=True)
class AgentSpec:
    """One agent: its name, start cell and the names of its options besides the primitive actions."""

    name: str
    start: Cell
    options: tuple[str, ...] = ()


@dataclass(frozen=True)
class PropositionSpec:
    """How a proposition is computed.

    ``kind`` is ``"region"`` (true when ``agent`` — or any agent when ``agent`` is None — stands in
    ``region``), ``"obstacle"`` (any agent on an obstacle cell) or ``"collision"`` (two agents on one cell,
    or two agents swapping cells in one step).
    """

    name: str
    kind: str
    region: str | None = None
    agent: str | None = None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario file. Build it with :func:`load_scenario` or :func:`parse_scenario`.

    Attributes
    ----------
    name, description : str
    grid : GridMap
    agents : tuple of AgentSpec
    propositions : tuple of PropositionSpec
        Every proposition defined (built-in ``obs`` and ``collision`` included), sorted by name.
    actions : tuple of str
        The primitive actions available (subset of :data:`~ltlrl.envs.grid.ACTIONS`, in that order).
    task : str
        The LTL formula as written.
    formula : Formula
        The parsed task.
    forbidden : tuple of str
        Propositions the verifier and planner treat as invariants (no step may make one true), on top
        of the task. Default ``("collision", "obs")``; ``forbidden = []`` in the file turns that off.
        :func:`implied_invariants` tells which ones the task itself already forbids.
    slip : float
        Probability that an agent moves to a uniformly random orthogonal neighbour instead.
    learning : LearnConfig
        The ``[learning]`` table over the documented defaults.
    text, sha256 : str
        The exact TOML source and its sha256.
    path : Path or None
        Where it was loaded from.
    """

    name: str
    grid: GridMap
    agents: tuple[AgentSpec, ...]
    propositions: tuple[PropositionSpec, ...]
    actions: tuple[str, ...]
    task: str
    formula: Formula
    forbidden: tuple[str, ...]
    slip: float
    learning: LearnConfig
    text: str
    sha256: str
    path: Path | None = None
    description: str = ""

    @property
    def aps(self) -> tuple[str, ...]:
        """Names of every defined proposition, sorted."""
        return tuple(p.name for p in self.propositions)

    @property
    def agent_names(self) -> tuple[str, ...]:
        """Agent names in file order."""
        return tuple(a.name for a in self.agents)

    def with_task(self, task: str) -> Scenario:
        """A copy with another task formula (checked against the defined propositions)."""
        formula = _parse_task(task, self.aps, _Locator("", "<task>"), None)
        return dataclasses.replace(self, task=task, formula=formula)

    def _repr_svg_(self) -> str | None:
        """SVG for Jupyter; None (IPython then shows the text) when matplotlib or dot is missing."""
        from ltlrl.render.notebook import svg_of

        return svg_of(self)

    def __repr__(self) -> str:
        """What a person wants to know, in one line (the dataclass fields are all attributes).

        Examples
        --------
        >>> sc = parse_scenario('name = "tiny"\\ntask = "F g"\\nmap = ["1.G"]\\n[[agents]]\\nname = "r1"\\n'
        ...                     '[propositions]\\ng = { region = "G" }\\n')
        >>> sc
        <Scenario 'tiny': 1 x 3 grid, 1 agent (r1), task 'F g', forbidden collision, obs, slip 0>
        """
        n = len(self.agents)
        forbidden = ", ".join(self.forbidden) or "nothing"
        return (f"<Scenario {self.name!r}: {self.grid.height} x {self.grid.width} grid, {n} agent"
                f"{'' if n == 1 else 's'} ({', '.join(self.agent_names)}), task {self.task!r}, "
                f"forbidden {forbidden}, slip {self.slip:g}>")


@dataclass(frozen=True)
class ScenarioCost:
    """What a scenario costs before anything is compiled (see :func:`scenario_cost`).

    Attributes
    ----------
    cells : int
        Non-wall cells ``C``.
    agents : int
    joint_states : int
        ``C ** agents``.
    joint_options : int
        Joint options: the product over agents of their option counts (primitive actions included).
    table_bytes : int
        Estimated memory of the per-cell tables (cells x options, summed over agents, times
        :data:`TABLE_BYTES_PER_CELL_OPTION`).
    """

    cells: int
    agents: int
    joint_states: int
    joint_options: int
    table_bytes: int

    def __str__(self) -> str:
        return (f"{self.cells:,} cells, {self.agents} agent{'s' if self.agents != 1 else ''}, "
                f"{self.joint_states:,} joint states, {self.joint_options:,} joint options, about "
                f"{_mib(self.table_bytes)} of tables")


def _mib(n: int) -> str:
    return f"{n / 2**20:,.0f} MiB" if n >= 2**20 else f"{n / 1024:,.0f} KiB"


def scenario_cost(scenario: Scenario, *, use_options: bool = True) -> ScenarioCost:
    """The size of a scenario's model, computed from the scenario alone (no tables are built).

    Examples
    --------
    >>> sc = parse_scenario('task = "F g"\\nmap = ["1.G", "..."]\\n[[agents]]\\nname = "r"\\n'
    ...                     'options = ["go_to(G)"]\\n[propositions]\\ng = { region = "G" }\\n')
    >>> c = scenario_cost(sc)
    >>> c.cells, c.joint_states, c.joint_options
    (6, 6, 6)
    >>> str(scenario_cost(sc, use_options=False))
    '6 cells, 1 agent, 6 joint states, 5 joint options, about 6 KiB of tables'
    """
    cells = scenario.grid.height * scenario.grid.width - len(scenario.grid.walls)
    per_agent = [len(scenario.actions) + (len(a.options) if use_options else 0) for a in scenario.agents]
    joint_options = 1
    for k in per_agent:
        joint_options *= k
    return ScenarioCost(cells=cells, agents=len(per_agent), joint_states=cells ** len(per_agent),
                        joint_options=joint_options,
                        table_bytes=cells * sum(per_agent) * TABLE_BYTES_PER_CELL_OPTION)


# --------------------------------------------------------------------------------------------- locations

class _Locator:
    """Finds the line/column of keys and values in TOML text, to point errors at the source."""

    def __init__(self, text: str, source: str) -> None:
        self.text = text
        self.source = source
        self.lines = text.splitlines()
        # per line: (table name or None, array-table index or None)
        self.section: list[tuple[str | None, int | None]] = []
        table: str | None = None
        index: int | None = None
        counts: dict[str, int] = {}
        for line in self.lines:
            s = line.strip()
            m = re.match(r"\[\[\s*([A-Za-z0-9_.\"-]+)\s*\]\]", s)
            if m:
                table = m.group(1)
                index = counts.get(table, 0)
                counts[table] = index + 1
            else:
                m = re.match(r"\[\s*([A-Za-z0-9_.\"-]+)\s*\]", s)
                if m:
                    table, index = m.group(1), None
            self.section.append((table, index))

    def error(self, message: str, where: tuple[int, int] | None) -> ScenarioError:
        if where is None:
            return ScenarioError(message, source=self.source)
        return ScenarioError(message, source=self.source, line=where[0], column=where[1])

    def header(self, table: str, index: int | None = None) -> tuple[int, int] | None:
        for i, line in enumerate(self.lines):
            if self.section[i] == (table, index) and line.strip().startswith("["):
                return (i + 1, line.index("[") + 1)
        return None

    @staticmethod
    def _after_key(line: str, key: str) -> int | None:
        """The index just after ``=`` when ``line`` assigns ``key`` (bare or quoted), else None.

        Plain string tests, no pattern built from the key: keys can be megabytes long in hostile files.
        """
        s = line.lstrip()
        for quote in ("", '"', "'"):
            if s.startswith(quote + key + quote):
                rest = s[len(key) + 2 * len(quote):]
                if rest.lstrip().startswith("="):
                    return len(line) - len(rest.lstrip()) + 1
        return None

    def key(self, table: str | None, key: str, index: int | None = None) -> tuple[int, int] | None:
        """Line/column of ``key =`` in the table (None = top level); else of the table header."""
        for i, line in enumerate(self.lines):
            if self.section[i] == (table, index) and self._after_key(line, key) is not None:
                return (i + 1, len(line) - len(line.lstrip()) + 1)
        # inline form inside a parent key: e.g. agents = [{ name = ... }]
        if table is not None:
            return self.header(table, index) or self.key(None, table)
        return None

    def value(self, table: str | None, key: str, index: int | None = None) -> tuple[int, int] | None:
        """Line/column where the value of ``key`` starts."""
        where = self.key(table, key, index)
        if where is None:
            return None
        line = self.lines[where[0] - 1]
        end = self._after_key(line, key)
        if end is None:
            return where
        return (where[0], end + (len(line) - end - len(line[end:].lstrip())) + 1)

    def string_item(self, table: str | None, key: str, k: int,
                    index: int | None = None) -> tuple[int, int] | None:
        """Line/column of the opening quote of the ``k``-th string literal in the value of ``key``."""
        start = self.value(table, key, index)
        if start is None:
            return None
        line_no, col = start[0] - 1, start[1] - 1
        seen = 0
        while line_no < len(self.lines):
            line = self.lines[line_no]
            j = col
            while j < len(line):
                ch = line[j]
                if ch == "#":
                    break
                if ch in "\"'":
                    if seen == k:
                        return (line_no + 1, j + 1)
                    seen += 1
                    end = j + 1
                    while end < len(line) and line[end] != ch:
                        end += 2 if (ch == '"' and line[end] == "\\") else 1
                    j = end + 1
                    continue
                j += 1
            line_no += 1
            col = 0
            if line_no < len(self.lines) and re.match(r"\s*([A-Za-z0-9_\"']+\s*=|\[)", self.lines[line_no]):
                break
        return start

    def char_in_string(self, table: str | None, key: str, k: int, offset: int,
                       index: int | None = None) -> tuple[int, int] | None:
        """Line/column of character ``offset`` inside the ``k``-th string of ``key`` (simple strings)."""
        where = self.string_item(table, key, k, index)
        if where is None:
            return None
        return (where[0], where[1] + 1 + offset)


# --------------------------------------------------------------------------------------------- parsing


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario file.

    Raises
    ------
    ScenarioError
        With ``source``, ``line`` and ``column`` of the problem, for a missing/unreadable file too.

    Examples
    --------
    >>> from pathlib import Path
    >>> import ltlrl
    >>> ex = Path(ltlrl.__file__).resolve().parent.parent / "examples" / "reach_avoid_5x5.toml"
    >>> sc = load_scenario(ex)
    >>> sc.agent_names, sc.forbidden
    (('r1', 'r2'), ('collision', 'obs'))
    """
    p = Path(path)
    text = read_text(p, what="a scenario file (.toml)", max_bytes=MAX_SCENARIO_BYTES,
                     error=lambda message: ScenarioError(message, source=str(p)))
    sc = parse_scenario(text, source=str(p))
    return dataclasses.replace(sc, path=p)


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parse and validate scenario TOML text.

    Examples
    --------
    >>> sc = parse_scenario('''
    ... task = "F goal & G !obs"
    ... map = ["..o", "..G"]
    ... [[agents]]
    ... name = "r1"
    ... start = [0, 0]
    ... options = ["go_to(G)"]
    ... [propositions]
    ... goal = { agent = "r1", region = "G" }
    ... ''')
    >>> sc.aps, sc.agents[0].start, sc.slip, sc.learning.gamma
    (('collision', 'goal', 'obs'), (0, 0), 0.0, 0.95)
    >>> parse_scenario('task = "F goal"\\nmap = ["..x"]')
    Traceback (most recent call last):
    ...
    ltlrl.errors.ScenarioError: <string>:2:11: map row 0 has an unknown character 'x' ...
    """
    if text.startswith("\ufeff"):
        text = text[1:]  # a UTF-8 byte-order mark (some editors write one): not part of the TOML
    if len(text) > MAX_SCENARIO_BYTES:
        raise ScenarioError(f"the scenario text has {len(text):,} characters; at most {MAX_SCENARIO_BYTES:,} "
                            f"are read (see docs/reference.md)", source=source)
    loc = _Locator(text, source)
    _check_toml_nesting(text, source)
    try:
        data = tomllib.loads(text)
    except RecursionError:  # pragma: no cover - _check_toml_nesting refuses such files first
        raise ScenarioError(f"arrays or inline tables nested too deeply (at most {MAX_TOML_NESTING})",
                            source=source) from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        reason = msg[: m.start()].strip() if m else msg
        if m:
            raise ScenarioError(f"TOML syntax error: {reason}", source=source, line=int(m.group(1)),
                                column=int(m.group(2))) from None
        if "end of document" in msg:
            reason = msg.replace("(at end of document)", "").strip()
            last = loc.lines[-1] if loc.lines else ""
            raise ScenarioError(f"TOML syntax error: {reason} (at end of file)", source=source,
                                line=max(len(loc.lines), 1), column=len(last) + 1) from None
        raise ScenarioError(f"TOML syntax error: {reason}", source=source) from None

    for key in data:
        if key not in _TOP_KEYS:
            raise loc.error(f"unknown top-level key {clip(key)}{did_you_mean(key, _TOP_KEYS)}; "
                            f"expected one of "
                            f"{', '.join(_TOP_KEYS)}", loc.key(None, key) or loc.header(key))

    name = data.get("name", Path(source).stem if source.endswith(".toml") else "scenario")
    _expect_type(loc, name, str, "name", None, "name")
    description = data.get("description", "")
    _expect_type(loc, description, str, "description", None, "description")

    grid, digit_starts = _parse_map(loc, data)
    grid = _parse_regions(loc, data, grid)
    actions = _parse_actions(loc, data)
    agents = _parse_agents(loc, data, grid, digit_starts)
    props = _parse_propositions(loc, data, grid, agents)
    aps = tuple(p.name for p in props)
    slip = _parse_slip(loc, data)
    learning = _parse_learning(loc, data)

    if "task" not in data:
        raise loc.error("missing the key 'task' (the LTL formula, e.g. task = \"F goal & G !obs\")", None)
    task = data["task"]
    _expect_type(loc, task, str, "task", None, "task")
    formula = _parse_task(task, aps, loc, loc.string_item(None, "task", 0))
    forbidden = _parse_forbidden(loc, data, aps)
    return Scenario(name=name, grid=grid, agents=agents, propositions=props, actions=actions, task=task,
                    formula=formula, forbidden=forbidden, slip=slip, learning=learning, text=text,
                    sha256=sha256_text(text), path=None, description=description)


_TOML_SCAN = re.compile(r'"""|\'\'\'|["\'#\[\]{}]')
_TOML_BASIC = re.compile(r'(?:[^"\\\n]|\\.)*"')
_TOML_MULTI_BASIC = re.compile(r'(?:[^\\]|\\.)*?"""', re.DOTALL)


def _check_toml_nesting(text: str, source: str) -> None:
    """Refuse arrays/inline tables nested deeper than :data:`MAX_TOML_NESTING` (Python's TOML reader is
    recursive), naming the line and column; strings and comments are skipped. Unbalanced or malformed
    text is left to the TOML reader, which reports it.

    Examples
    --------
    >>> _check_toml_nesting('a = [[1], {b = "[[[["}] # [[[[', "<s>")
    >>> _check_toml_nesting("a = " + "[" * 40 + "]" * 40, "<s>")
    Traceback (most recent call last):
    ...
    ltlrl.errors.ScenarioError: <s>:1:37: arrays or inline tables nested 33 deep; at most 32 (...)
    """
    depth = 0
    i = 0
    while True:
        m = _TOML_SCAN.search(text, i)
        if m is None:
            return
        tok, i = m.group(), m.end()
        if tok in ("[", "{"):
            depth += 1
            if depth > MAX_TOML_NESTING:
                line = text.count("\n", 0, m.start()) + 1
                col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
                raise ScenarioError(f"arrays or inline tables nested {depth} deep; at most "
                                    f"{MAX_TOML_NESTING} (see docs/reference.md)", source=source, line=line,
                                    column=col)
        elif tok in ("]", "}"):
            depth = max(0, depth - 1)
        elif tok == "#":
            nl = text.find("\n", i)
            i = len(text) if nl < 0 else nl
        else:
            if tok == '"':
                end = _TOML_BASIC.match(text, i)
                close = end.end() if end else -1
            elif tok == '"""':
                end = _TOML_MULTI_BASIC.match(text, i)
                close = end.end() if end else -1
            else:
                close = text.find(tok, i)
                close = close + len(tok) if close >= 0 else -1
            if close < 0:
                return  # an unterminated string: the TOML reader says where
            i = close


def _shown(v: Any) -> str:
    """A value from the file for a message: repr, cut when long."""
    if isinstance(v, str):
        return clip(v)
    text = repr(v)
    return text if len(text) <= 60 else f"{text[:28]}…{text[-28:]} ({len(text):,} characters)"


def _type_name(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a float", str: "a string", list: "an array",
            dict: "a table"}.get(type(v), type(v).__name__)


def _expect_type(loc: _Locator, value: Any, types: type | tuple[type, ...], what: str, table: str | None,
                 key: str, index: int | None = None) -> None:
    tt = types if isinstance(types, tuple) else (types,)
    ok = isinstance(value, tt) and not (isinstance(value, bool) and bool not in tt)
    if not ok:
        names = [_type_name(t()) for t in tt if t is not type(None)]
        expected = " or ".join(names) + (" (or leave it out for the default)" if type(None) in tt else "")
        raise loc.error(f"{what} must be {expected}, got {_type_name(value)} {_shown(value)}",
                        loc.value(table, key, index))


def _parse_map(loc: _Locator, data: Mapping[str, Any]) -> tuple[GridMap, dict[int, Cell]]:
    if "map" not in data:
        raise loc.error("missing the key 'map' (a list of equally long strings, one per grid row)", None)
    rows = data["map"]
    if isinstance(rows, str):
        rows = [r.strip() for r in rows.strip().splitlines()]
    if not isinstance(rows, list) or not rows or not all(isinstance(r, str) for r in rows):
        raise loc.error("map must be a non-empty list of strings, one per grid row", loc.value(None, "map"))
    width = len(rows[0])
    if width == 0:
        raise loc.error("map row 0 is empty", loc.string_item(None, "map", 0))
    cells = max(len(rows) * width, sum(len(r) for r in rows))
    if cells > MAX_MAP_CELLS:
        raise loc.error(f"the map has {len(rows):,} rows of {width:,} columns ({cells:,} cells); at most "
                        f"{MAX_MAP_CELLS:,} cells are supported (see docs/reference.md)",
                        loc.value(None, "map"))
    legend = ", ".join(f"{k!r} {v}" for k, v in MAP_LEGEND.items())
    digits: dict[int, Cell] = {}
    for r, row in enumerate(rows):
        if len(row) != width:
            raise loc.error(f"map row {r} has {len(row)} columns, but row 0 has {width}: all rows must have "
                            "the same length", loc.string_item(None, "map", r))
        bad = _MAP_BAD.search(row)
        if bad is not None:
            c = bad.start()
            raise loc.error(f"map row {r} has an unknown character {row[c]!r} at column {c}; "
                            f"legend: {legend}", loc.char_in_string(None, "map", r, c))
        for m in _MAP_DIGIT.finditer(row):
            k, c = int(m.group()), m.start()
            if k in digits:
                raise loc.error(f"map marks the start of agent {k} twice (also at {digits[k]})",
                                loc.char_in_string(None, "map", r, c))
            digits[k] = (r, c)
    grid = GridMap.from_rows(rows)
    if len(grid.walls) == len(rows) * width:
        raise loc.error("the map has no free cell", loc.value(None, "map"))
    return grid, digits


def _parse_regions(loc: _Locator, data: Mapping[str, Any], grid: GridMap) -> GridMap:
    table = data.get("regions", {})
    if not isinstance(table, dict):
        raise loc.error("regions must be a table: NAME = \"L\" (a map letter) or NAME = [[row, col], ...]",
                        loc.value(None, "regions"))
    letters = dict(grid.regions)  # letter -> cells
    renamed: set[str] = set()
    regions: dict[str, tuple[Cell, ...]] = {}
    for name, spec in table.items():
        if not _REGION_NAME.match(name):
            raise loc.error(f"region name {clip(name)} must be an identifier (letters, digits, _)",
                            loc.key("regions", name))
        if isinstance(spec, str):
            if spec not in letters:
                present = sorted(letters)
                raise loc.error(f"region {clip(name)}: the letter {_shown(spec)} does not appear in the map "
                                f"(letters in the map: {', '.join(present) or 'none'})",
                                loc.value("regions", name))
            regions[name] = tuple(letters[spec])
            renamed.add(spec)
        elif isinstance(spec, list) and spec:
            regions[name] = tuple(_parse_cell(loc, cell, grid, f"region {clip(name)}", "regions", name, None,
                                              allow_obstacle=False) for cell in spec)
        else:
            raise loc.error(f"region {clip(name)} must be a map letter (\"A\") or a non-empty list of cells "
                            f"[[row, col], ...], got {_shown(spec)}", loc.value("regions", name))
    for letter, cells in letters.items():
        if letter not in renamed:
            if letter in regions:
                raise loc.error(f"region {clip(letter)} is defined in [regions] and also used as a map "
                                "letter",
                                loc.key("regions", letter))
            regions[letter] = tuple(cells)
    return grid.with_regions(regions)


def _parse_cell(loc: _Locator, value: Any, grid: GridMap, what: str, table: str | None, key: str,
                index: int | None, *, allow_obstacle: bool) -> Cell:
    where = loc.value(table, key, index)
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise loc.error(f"{what}: a cell must be [row, col] (two integers), got {_shown(value)}", where)
    cell = (int(value[0]), int(value[1]))
    if not grid.in_bounds(cell):
        raise loc.error(f"{what}: cell {list(cell)} is off the grid (rows 0..{grid.height - 1}, "
                        f"columns 0..{grid.width - 1})", where)
    if cell in grid.walls:
        raise loc.error(f"{what}: cell {list(cell)} is a wall", where)
    if not allow_obstacle and cell in grid.obstacles:
        raise loc.error(f"{what}: cell {list(cell)} is an obstacle cell", where)
    return cell


def _parse_actions(loc: _Locator, data: Mapping[str, Any]) -> tuple[str, ...]:
    acts = data.get("actions", list(ACTIONS))
    if not isinstance(acts, list) or not acts or not all(isinstance(a, str) for a in acts):
        raise loc.error(f"actions must be a non-empty list of action names from {', '.join(ACTIONS)}",
                        loc.value(None, "actions"))
    for k, a in enumerate(acts):
        if a not in ACTIONS:
            raise loc.error(f"unknown action {clip(a)}{did_you_mean(a, ACTIONS)}; the actions are "
                            f"{', '.join(ACTIONS)}", loc.string_item(None, "actions", k))
        if acts.count(a) > 1:
            raise loc.error(f"action {clip(a)} is listed twice", loc.string_item(None, "actions", k))
    return tuple(a for a in ACTIONS if a in acts)


def _reachability(grid: GridMap, start: Cell, region: str, *, avoid_obstacles: bool) -> bool:
    dist = _region_distances(grid, region, avoid_obstacles=avoid_obstacles)
    return bool(dist[_grid_tables(grid).cell_at[start]] != UNREACHABLE)


def _parse_agents(loc: _Locator, data: Mapping[str, Any], grid: GridMap,
                  digit_starts: dict[int, Cell]) -> tuple[AgentSpec, ...]:
    raw = data.get("agents")
    if raw is None:
        raise loc.error("missing [[agents]]: declare at least one agent with a name and a start cell", None)
    if not isinstance(raw, list) or not raw or not all(isinstance(a, dict) for a in raw):
        raise loc.error("agents must be a non-empty array of tables ([[agents]] sections)",
                        loc.value(None, "agents"))
    if len(raw) > MAX_AGENTS:
        raise loc.error(f"{len(raw)} agents are declared; at most {MAX_AGENTS} are supported (see "
                        f"docs/reference.md)", loc.header("agents", MAX_AGENTS))
    free = grid.height * grid.width - len(grid.walls)
    joint = free ** len(raw)
    if joint > MAX_JOINT_STATES:
        raise loc.error(f"{len(raw)} agents on {free:,} free cells make {joint:.3g} joint states; at most "
                        f"2**62 = {MAX_JOINT_STATES:.3g} are supported (joint states are numbered with "
                        f"64-bit integers; see docs/reference.md)", loc.header("agents", 0))
    for k in digit_starts:
        if k > len(raw):
            cell = digit_starts[k]
            raise loc.error(f"the map marks the start of agent {k}, but only {len(raw)} agent(s) are "
                            "declared",
                            loc.char_in_string(None, "map", cell[0], cell[1]))
    agents: list[AgentSpec] = []
    starts: dict[Cell, str] = {}
    option_names = ["avoid_obstacle", *(f"go_to({r})" for r in grid.regions)]
    for i, a in enumerate(raw):
        for key in a:
            if key not in _AGENT_KEYS:
                raise loc.error(f"agent {i + 1}: unknown key {clip(key)}{did_you_mean(key, _AGENT_KEYS)}; "
                                f"expected {', '.join(_AGENT_KEYS)}", loc.key("agents", key, i))
        name = a.get("name", f"r{i + 1}")
        _expect_type(loc, name, str, f"agent {i + 1}: name", "agents", "name", i)
        if not _IDENT.match(name):
            raise loc.error(f"agent name {clip(name)} must be an identifier (lowercase letter or _ first)",
                            loc.value("agents", "name", i))
        if any(b.name == name for b in agents):
            raise loc.error(f"two agents are named {clip(name)}", loc.value("agents", "name", i))
        if "start" in a:
            start = _parse_cell(loc, a["start"], grid, f"agent {clip(name)}: start", "agents", "start", i,
                                allow_obstacle=True)
            if start in grid.obstacles:
                raise loc.error(f"agent {clip(name)} starts on an obstacle cell {list(start)}",
                                loc.value("agents", "start", i))
            if i + 1 in digit_starts and digit_starts[i + 1] != start:
                raise loc.error(f"agent {clip(name)}: start {list(start)} disagrees with the map, "
                                f"which marks "
                                f"{list(digit_starts[i + 1])} with '{i + 1}'",
                                loc.value("agents", "start", i))
        elif i + 1 in digit_starts:
            start = digit_starts[i + 1]
        else:
            raise loc.error(f"agent {clip(name)} has no start: give start = [row, col] or put the digit "
                            f"{i + 1} in the map", loc.header("agents", i))
        if start in starts:
            raise loc.error(f"agents {starts[start]!r} and {clip(name)} both start in cell {list(start)}",
                            loc.value("agents", "start", i) if "start" in a else loc.header("agents", i))
        starts[start] = name
        opts = a.get("options", [])
        if not isinstance(opts, list) or not all(isinstance(o, str) for o in opts):
            raise loc.error(f"agent {clip(name)}: options must be a list of option names such as "
                            "\"go_to(G1)\" or \"avoid_obstacle\"", loc.value("agents", "options", i))
        kept: list[str] = []
        for k, o in enumerate(opts):
            where = loc.string_item("agents", "options", k, i)
            if o in ACTIONS:
                continue  # primitives are always present
            m = _GO_TO.match(o.replace(" ", ""))
            if m:
                region = m.group(1)
                if region not in grid.regions:
                    raise loc.error(f"agent {clip(name)}: option {clip(o)} names an unknown region "
                                    f"{clip(region)}"
                                    f"{did_you_mean(region, grid.regions)}; the regions are "
                                    f"{', '.join(sorted(grid.regions)) or 'none'}", where)
                if not _reachability(grid, start, region, avoid_obstacles=True):
                    raise loc.error(f"agent {clip(name)}: region {clip(region)} is unreachable from its "
                                    f"start "
                                    f"{list(start)} without crossing obstacles", where)
                o = f"go_to({region})"
            elif o != "avoid_obstacle":
                raise loc.error(f"agent {clip(name)}: unknown option {clip(o)}"
                                f"{did_you_mean(o, option_names)}; "
                                f"available: {', '.join(option_names)} (primitive actions are always "
                                "included)", where)
            if o in kept:
                raise loc.error(f"agent {clip(name)}: option {clip(o)} is listed twice", where)
            kept.append(o)
        agents.append(AgentSpec(name, start, tuple(kept)))
    return tuple(agents)


def _parse_propositions(loc: _Locator, data: Mapping[str, Any], grid: GridMap,
                        agents: Sequence[AgentSpec]) -> tuple[PropositionSpec, ...]:
    table = data.get("propositions", {})
    if not isinstance(table, dict):
        raise loc.error("propositions must be a table: NAME = { agent = \"r1\", region = \"G1\" }",
                        loc.value(None, "propositions"))
    names = [a.name for a in agents]
    out = [PropositionSpec("collision", "collision"), PropositionSpec("obs", "obstacle")]
    for pname, spec in table.items():
        where = loc.key("propositions", pname)
        if pname in BUILTIN_PROPOSITIONS:
            raise loc.error(f"proposition {clip(pname)} is built in (obs: an agent on an obstacle cell; "
                            "collision: two agents meet or swap) and cannot be redefined", where)
        if not _IDENT.match(pname):
            raise loc.error(f"proposition name {clip(pname)} must match [a-z_][a-zA-Z0-9_]* (LTL atom "
                            "syntax)",
                            where)
        if isinstance(spec, str):
            spec = {"region": spec}
        if not isinstance(spec, dict):
            raise loc.error(f"proposition {clip(pname)} must be a region name or a table "
                            "{ region = \"G1\", agent = \"r1\" }", loc.value("propositions", pname))
        for key in spec:
            if key not in _PROP_KEYS:
                raise loc.error(f"proposition {clip(pname)}: unknown key {clip(key)}"
                                f"{did_you_mean(key, _PROP_KEYS)}; "
                                f"expected {', '.join(_PROP_KEYS)}", loc.value("propositions", pname))
        region = spec.get("region")
        if not isinstance(region, str):
            raise loc.error(f"proposition {clip(pname)} needs region = \"NAME\" (a region of the map)",
                            loc.value("propositions", pname))
        if region not in grid.regions:
            raise loc.error(f"proposition {clip(pname)}: unknown region {clip(region)}"
                            f"{did_you_mean(region, grid.regions)}; the regions are "
                            f"{', '.join(sorted(grid.regions)) or 'none'}", loc.value("propositions", pname))
        agent = spec.get("agent")
        if agent is not None:
            if not isinstance(agent, str) or agent not in names:
                raise loc.error(f"proposition {clip(pname)}: unknown agent {_shown(agent)}"
                                f"{did_you_mean(str(agent), names)}; the agents are {', '.join(names)}",
                                loc.value("propositions", pname))
            spec_agent = next(a for a in agents if a.name == agent)
            if not _reachability(grid, spec_agent.start, region, avoid_obstacles=False):
                raise loc.error(f"proposition {clip(pname)}: agent {_shown(agent)} can never reach region "
                                f"{clip(region)} "
                                f"from its start {list(spec_agent.start)} (walls in the way)",
                                loc.value("propositions", pname))
        out.append(PropositionSpec(pname, "region", region, agent))
    return tuple(sorted(out, key=lambda p: p.name))


def _parse_slip(loc: _Locator, data: Mapping[str, Any]) -> float:
    slip = data.get("slip", 0.0)
    _expect_type(loc, slip, (float, int), "slip", None, "slip")
    if not 0.0 <= float(slip) <= 1.0:
        raise loc.error(f"slip must be a probability in [0, 1], got {slip}", loc.value(None, "slip"))
    return float(slip)


def implied_invariants(formula: Formula) -> frozenset[str]:
    """Propositions ``p`` with a top-level conjunct ``G !p`` (also inside ``G (!p & !q)``).

    Examples
    --------
    >>> from ltlrl.ltl import parse
    >>> sorted(implied_invariants(parse("F goal & G !obs & G (!collision & !x)")))
    ['collision', 'obs', 'x']
    >>> sorted(implied_invariants(parse("F goal | G !obs")))
    []
    """
    from ltlrl.ltl.formula import Atom, Globally, Not, conjuncts

    out: set[str] = set()
    for c in conjuncts(formula):
        if isinstance(c, Globally):
            for inner in conjuncts(c.arg):
                if isinstance(inner, Not) and isinstance(inner.arg, Atom):
                    out.add(inner.arg.name)
    return frozenset(out)


def _parse_forbidden(loc: _Locator, data: Mapping[str, Any], aps: Sequence[str]) -> tuple[str, ...]:
    if "forbidden" not in data:
        return tuple(p for p in BUILTIN_PROPOSITIONS if p in aps)
    forb = data["forbidden"]
    if not isinstance(forb, list) or not all(isinstance(p, str) for p in forb):
        raise loc.error("forbidden must be a list of proposition names", loc.value(None, "forbidden"))
    for k, p in enumerate(forb):
        if p not in aps:
            raise loc.error(f"forbidden proposition {clip(p)} is not defined{did_you_mean(p, aps)}; defined: "
                            f"{', '.join(aps)}", loc.string_item(None, "forbidden", k))
    return tuple(sorted(set(forb)))


def _parse_learning(loc: _Locator, data: Mapping[str, Any]) -> LearnConfig:
    table = data.get("learning", {})
    if not isinstance(table, dict):
        raise loc.error("learning must be a table ([learning] section)", loc.value(None, "learning"))
    types = LearnConfig.field_types()
    for key, value in table.items():
        if key not in types:
            raise loc.error(f"unknown learning setting {clip(key)}{did_you_mean(key, types)}; known: "
                            f"{', '.join(types)}", loc.key("learning", key))
        _expect_type(loc, value, types[key], f"learning setting {clip(key)}", "learning", key)
    values: dict[str, Any] = {k: float(v) if float in types[k] and isinstance(v, int) else v
                              for k, v in table.items()}
    try:
        return LearnConfig(**values)
    except ValueError as exc:
        first = str(exc).split(";")[0]
        key = first.split(" ")[0]
        where = loc.value("learning", key) if key in table else loc.header("learning")
        raise loc.error(f"learning: {exc}", where) from None


def _parse_task(task: str, aps: Sequence[str], loc: _Locator, where: tuple[int, int] | None) -> Formula:
    from ltlrl.errors import FormulaSyntaxError
    from ltlrl.ltl import parse
    from ltlrl.ltl.formula import atoms

    try:
        formula = parse(task)
    except FormulaSyntaxError as exc:
        col = None if where is None else (where[0], where[1] + 1 + exc.position)
        raise loc.error(f"task {clip(task)} is not a valid LTL formula: {exc.reason} at position "
                        f"{exc.position}",
                        col) from None
    for ap in sorted(atoms(formula)):
        if ap not in aps:
            raise loc.error(f"task uses the proposition {clip(ap)}, which the scenario does not define"
                            f"{did_you_mean(ap, aps)}; defined: {', '.join(aps)}",
                            None if where is None else (where[0], where[1] + 1 + max(task.find(ap), 0)))
    return formula
