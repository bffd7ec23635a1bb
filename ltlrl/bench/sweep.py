"""Sweep files (TOML): scenarios × seeds × crossed ``[learning]`` settings, run by ``ltlrl sweep``.

:func:`load_sweep` validates a file once and raises :class:`~ltlrl.errors.ScenarioError` naming the file,
line and column of the problem (with a "did you mean" for misspelled settings), the way scenario files do;
the scenarios it names are loaded and validated too. :func:`sweep_runs` turns it into the
:class:`~ltlrl.bench.experiments.RunSpec` list the bench harness runs. The format is documented in
``docs/sweeps.md``.
"""

from __future__ import annotations

import itertools
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ltlrl._io import read_text, sha256_text
from ltlrl.bench.experiments import RunSpec
from ltlrl.config import SHAPINGS, TIE_BREAKS, LearnConfig
from ltlrl.envs.scenario import (
    MAX_SCENARIO_BYTES,
    Scenario,
    _check_toml_nesting,
    _Locator,
    _type_name,
    load_scenario,
)
from ltlrl.errors import ScenarioError, did_you_mean

__all__ = ["CROSS_EXTRA", "MAX_RUNS", "Sweep", "load_sweep", "parse_sweep", "setting_label", "sweep_runs"]

_TOP_KEYS = ("name", "description", "scenarios", "seeds", "learning", "cross")

#: Keys ``[cross]`` accepts besides the LearnConfig fields: the scenario's slip probability.
CROSS_EXTRA = ("slip",)

_CHOICES = {"shaping": SHAPINGS, "tie_break": TIE_BREAKS}

#: A sweep of more runs than this is refused as a likely mistake (split it into several files).
MAX_RUNS = 100_000


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file. Build it with :func:`load_sweep` or :func:`parse_sweep`.

    Attributes
    ----------
    name, description : str
    scenarios : tuple of (str, Scenario)
        Each scenario file as written in the sweep file (relative to ``base``) and the loaded scenario.
    seeds : tuple of int
    learning : tuple of (key, value)
        ``[learning]`` settings applied to every run, over each scenario's own ``[learning]``.
    cross : tuple of (key, tuple of values)
        ``[cross]``: every combination of these values is one setting (file order; the last key varies
        fastest).
    base : Path
        The folder the scenario paths are relative to (the sweep file's).
    source, text, sha256 : str
        Where the file came from, its exact text and that text's sha256.
    """

    name: str
    description: str
    scenarios: tuple[tuple[str, Scenario], ...]
    seeds: tuple[int, ...]
    learning: tuple[tuple[str, Any], ...]
    cross: tuple[tuple[str, tuple[Any, ...]], ...]
    base: Path
    source: str
    text: str
    sha256: str

    @property
    def settings(self) -> list[tuple[tuple[str, Any], ...]]:
        """Every combination of the ``[cross]`` values, in order (one empty setting when there is none)."""
        keys = [k for k, _ in self.cross]
        return [
            tuple(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in self.cross))
        ]

    @property
    def n_runs(self) -> int:
        """Scenarios × settings × seeds."""
        n = len(self.scenarios) * len(self.seeds)
        for _, values in self.cross:
            n *= len(values)
        return n


def setting_label(settings: Mapping[str, Any], keys: tuple[str, ...] | None = None) -> str:
    """A short name of a setting: ``key=value`` pairs (only ``keys``, when given).

    Examples
    --------
    >>> setting_label({"gamma": 0.9, "use_options": False, "shaping": "none"})
    'gamma=0.9, use_options=false, shaping=none'
    >>> setting_label({"gamma": 0.9, "max_steps": 5000}, ("gamma",)), setting_label({})
    ('gamma=0.9', "the scenarios' own settings")
    """
    items = [(k, v) for k, v in settings.items() if keys is None or k in keys]
    if not items:
        return "the scenarios' own settings"
    return ", ".join(f"{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in items)


def sweep_runs(sweep: Sweep) -> list[RunSpec]:
    """The runs of a sweep: for every scenario, every setting, every seed (in that nesting).

    Each run's ``settings`` are the sweep's ``[learning]`` followed by the setting's values; ``variant``
    says whether options are used (the setting's ``use_options``, else the scenario's).

    Examples
    --------
    >>> from pathlib import Path
    >>> import ltlrl
    >>> ex = Path(ltlrl.__file__).resolve().parent.parent / "examples" / "sweeps" / "gamma_options.toml"
    >>> runs = sweep_runs(load_sweep(ex))
    >>> len(runs), runs[0].label()
    (16, 'sweep:reach_avoid_3x3:options/max_steps=20000/gamma=0.9/use_options=True:s0')
    """
    out: list[RunSpec] = []
    for path, sc in sweep.scenarios:
        for setting in sweep.settings:
            settings = sweep.learning + setting
            values = dict(settings)
            uses = values.get("use_options", sc.learning.use_options)
            variant = "options" if uses else "primitive"
            for seed in sweep.seeds:
                out.append(
                    RunSpec(
                        "sweep",
                        "learn",
                        path,
                        variant,
                        None,
                        seed,
                        "default",
                        root=str(sweep.base),
                        settings=settings,
                    )
                )
    return out


# --------------------------------------------------------------------------------------------- parsing


def load_sweep(path: str | os.PathLike[str]) -> Sweep:
    """Read and validate a sweep file and the scenario files it names.

    Raises
    ------
    ScenarioError
        With ``source``, ``line`` and ``column`` of the problem (in the sweep file, or in a scenario
        file it names), for a missing or unreadable file too.
    """
    p = Path(path)
    text = read_text(p, what="a sweep file (.toml)", max_bytes=MAX_SCENARIO_BYTES,
                     error=lambda message: ScenarioError(message, source=str(p)))
    return parse_sweep(text, source=str(p), base=p.resolve().parent)


def parse_sweep(text: str, source: str = "<sweep>", base: str | os.PathLike[str] | None = None) -> Sweep:
    """Parse and validate sweep TOML text; scenario paths are relative to ``base`` (default: cwd).

    Examples
    --------
    >>> from pathlib import Path
    >>> import ltlrl
    >>> ex = Path(ltlrl.__file__).resolve().parent.parent / "examples"
    >>> text = 'scenarios = ["reach_avoid_3x3.toml"]\\nseeds = 2\\n[cross]\\ngamma = [0.9, 0.99]\\n'
    >>> sw = parse_sweep(text, base=ex)
    >>> sw.seeds, sw.settings, sw.n_runs
    ((0, 1), [(('gamma', 0.9),), (('gamma', 0.99),)], 4)
    >>> parse_sweep('scenarios = ["reach_avoid_3x3.toml"]\\n[cross]\\ngama = [0.9]\\n', base=ex)
    Traceback (most recent call last):
    ...
    ltlrl.errors.ScenarioError: <sweep>:3:1: [cross]: unknown setting 'gama' (did you mean 'gamma'?); ...
    """
    loc = _Locator(text, source)
    data = _toml(text, loc)
    for key in data:
        if key not in _TOP_KEYS:
            raise loc.error(
                f"unknown top-level key {key!r}{did_you_mean(key, _TOP_KEYS)}; expected one of "
                f"{', '.join(_TOP_KEYS)}",
                loc.key(None, key) or loc.header(key),
            )
    base_dir = Path(base) if base is not None else Path.cwd()
    name = data.get("name", Path(source).stem if source.endswith(".toml") else "sweep")
    _expect(
        loc, isinstance(name, str) and bool(name.strip()), "name must be a non-empty string", None, "name"
    )
    description = data.get("description", "")
    _expect(loc, isinstance(description, str), "description must be a string", None, "description")
    scenarios = _parse_scenarios(loc, data, base_dir)
    seeds = _parse_seeds(loc, data)
    types = LearnConfig.field_types()
    learning = _parse_learning(loc, data, types)
    cross = _parse_cross(loc, data, types, learning)
    sweep = Sweep(
        name=name,
        description=description,
        scenarios=scenarios,
        seeds=seeds,
        learning=learning,
        cross=cross,
        base=base_dir,
        source=source,
        text=text,
        sha256=sha256_text(text),
    )
    if sweep.n_runs > MAX_RUNS:
        raise loc.error(
            f"the sweep has {sweep.n_runs:,} runs ({len(scenarios)} scenarios × "
            f"{sweep.n_runs // (len(scenarios) * len(seeds)):,} settings × {len(seeds)} seeds), more than "
            f"{MAX_RUNS}: split it "
            "into several files",
            loc.header("cross") or loc.key(None, "seeds"),
        )
    return sweep


def _toml(text: str, loc: _Locator) -> dict[str, Any]:
    """The TOML document, or a located syntax error."""
    _check_toml_nesting(text, loc.source)  # the TOML reader is recursive: refuse deep nesting first
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m:
            where: tuple[int, int] | None = (int(m.group(1)), int(m.group(2)))
            msg = msg[: m.start()].strip()
        elif "end of document" in msg:
            last = loc.lines[-1] if loc.lines else ""
            where = (max(len(loc.lines), 1), len(last) + 1)
            msg = msg.replace("(at end of document)", "(at end of file)").strip()
        else:
            where = None
        raise loc.error(f"TOML syntax error: {msg}", where) from None


def _expect(loc: _Locator, ok: bool, message: str, table: str | None, key: str) -> None:
    if not ok:
        raise loc.error(message, loc.value(table, key))


def _parse_scenarios(loc: _Locator, data: Mapping[str, Any], base: Path) -> tuple[tuple[str, Scenario], ...]:
    if "scenarios" not in data:
        raise loc.error(
            "missing the key 'scenarios' (a list of scenario files, relative to the sweep file, "
            'e.g. scenarios = ["../examples/reach_avoid_5x5.toml"])',
            None,
        )
    paths = data["scenarios"]
    _expect(
        loc,
        isinstance(paths, list) and bool(paths) and all(isinstance(s, str) for s in paths),
        f"scenarios must be a non-empty list of scenario file names, got {paths!r}",
        None,
        "scenarios",
    )
    out: list[tuple[str, Scenario]] = []
    for k, rel in enumerate(paths):
        where = loc.string_item(None, "scenarios", k)
        if rel in (p for p, _ in out):
            raise loc.error(f"scenario {rel!r} is listed twice", where)
        full = Path(rel) if Path(rel).is_absolute() else base / rel
        if not full.is_file():
            near = [
                *(q.name for q in base.glob("*.toml")),
                *(f"../{q.name}" for q in base.parent.glob("*.toml")),
                *(f"{q.parent.name}/{q.name}" for q in base.glob("*/*.toml")),
            ]
            raise loc.error(
                f"scenario file {rel!r} not found (looked for {str(full)!r})"
                f"{did_you_mean(rel, near)}; paths are relative to the sweep file's folder",
                where,
            )
        out.append((rel, load_scenario(full)))
    return tuple(out)


def _parse_seeds(loc: _Locator, data: Mapping[str, Any]) -> tuple[int, ...]:
    seeds = data.get("seeds", 1)
    where = loc.value(None, "seeds")
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds > MAX_RUNS:  # before range(seeds) becomes a tuple
            raise loc.error(f"seeds = {seeds:,} seeds: a sweep has at most {MAX_RUNS} runs", where)
        if seeds < 1:
            raise loc.error(
                f"seeds must be a positive number of seeds (0, 1, ...) or a list of seeds, got {seeds}", where
            )
        return tuple(range(seeds))
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**64 for s in seeds)
    ):
        raise loc.error(
            f"seeds must be a positive integer (that many seeds: 0, 1, ...) or a non-empty list of "
            f"non-negative integers below 2**64, got {_type_name(seeds)} {str(seeds)[:200]}",
            where,
        )
    dup = next((s for s in seeds if seeds.count(s) > 1), None)
    if dup is not None:
        raise loc.error(f"seed {dup} is listed twice", where)
    return tuple(seeds)


def _check_value(
    loc: _Locator, key: str, value: Any, types: tuple[type, ...], what: str, where: tuple[int, int] | None
) -> Any:
    """A setting's value, type- and range-checked against LearnConfig (ints widened to floats)."""
    if key == "slip":
        ok = isinstance(value, int | float) and not isinstance(value, bool) and 0.0 <= float(value) <= 1.0
        if not ok:
            raise loc.error(
                f"{what} must be a probability in [0, 1], got {_type_name(value)} {value!r}", where
            )
        return float(value)
    if not isinstance(value, types) or (isinstance(value, bool) and bool not in types):
        names = " or ".join(_type_name(t()) for t in types if t is not type(None))
        raise loc.error(f"{what} must be {names}, got {_type_name(value)} {value!r}", where)
    if float in types and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    try:
        LearnConfig().replace(**{key: value})
    except ValueError as exc:
        hint = did_you_mean(value, _CHOICES[key]) if key in _CHOICES and isinstance(value, str) else ""
        raise loc.error(f"{what}: {exc}{hint}", where) from None
    return value


def _unknown(loc: _Locator, table: str, key: str, types: Mapping[str, Any], extra: tuple[str, ...]) -> None:
    known = [*types, *extra]
    if key not in known:
        hint = " (slip can be crossed in [cross])" if key == "slip" else ""
        raise loc.error(
            f"[{table}]: unknown setting {key!r}{did_you_mean(key, known)}{hint}; the settings are "
            f"the [learning] fields of scenario files: {', '.join(known)}",
            loc.key(table, key),
        )


def _parse_learning(
    loc: _Locator, data: Mapping[str, Any], types: Mapping[str, tuple[type, ...]]
) -> tuple[tuple[str, Any], ...]:
    table = data.get("learning", {})
    if not isinstance(table, dict):
        raise loc.error("learning must be a table ([learning] section)", loc.value(None, "learning"))
    out = []
    for key, value in table.items():
        _unknown(loc, "learning", key, types, ())
        if isinstance(value, list):
            raise loc.error(
                f"[learning] {key} is one value for every run; to try several, put the list in [cross]",
                loc.value("learning", key),
            )
        out.append(
            (key, _check_value(loc, key, value, types[key], f"[learning] {key}", loc.value("learning", key)))
        )
    return tuple(out)


def _parse_cross(
    loc: _Locator,
    data: Mapping[str, Any],
    types: Mapping[str, tuple[type, ...]],
    learning: tuple[tuple[str, Any], ...],
) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    table = data.get("cross", {})
    if not isinstance(table, dict):
        raise loc.error(
            "cross must be a table ([cross] section: setting = [value, value, ...])", loc.value(None, "cross")
        )
    fixed = dict(learning)
    out = []
    for key, values in table.items():
        _unknown(loc, "cross", key, types, CROSS_EXTRA)
        where = loc.value("cross", key)
        if key in fixed:
            raise loc.error(f"[cross] {key} is also set in [learning]: keep one of the two", where)
        if not isinstance(values, list) or not values:
            raise loc.error(
                f"[cross] {key} must be a non-empty list of values to try, e.g. {key} = "
                f"[{_example(key, types)}], got {_type_name(values)} {values!r}",
                where,
            )
        checked = []
        for k, v in enumerate(values):
            item = (loc.string_item("cross", key, k) if isinstance(v, str) else None) or where
            value = _check_value(loc, key, v, types.get(key, (float,)), f"[cross] {key}[{k}]", item)
            if value in checked:
                raise loc.error(f"[cross] {key} lists {v!r} twice", item)
            checked.append(value)
        out.append((key, tuple(checked)))
    return tuple(out)


def _example(key: str, types: Mapping[str, tuple[type, ...]]) -> str:
    t = types.get(key, (float,))
    if bool in t:
        return "true, false"
    if str in t:
        return '"a", "b"'
    if float in t:
        return "0.1, 0.2"
    return "1, 2"
