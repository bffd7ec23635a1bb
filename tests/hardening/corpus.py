"""The bad-input corpus of issue 13: hostile command lines for every subcommand, as data.

Used by tests/hardening/test_hardening_bad_inputs.py (in-process, asserting the error contract) and by
bench/hardening_bench.py (one process per case, measuring peak memory and time of every refusal). The
classes: deep or long formulas and files; output paths that cannot be written; numbers that pass a type
check but cannot work; huge worlds; weak messages (directories, symlink loops, byte-order marks, long
names, unknown flags).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
TINY = ROOT / "verify" / "cases" / "tiny_ok"
SC3 = str(EXAMPLES / "reach_avoid_3x3.toml")

TINY_TOML = (TINY / "scenario.toml").read_text()
TINY_POLICY = json.loads((TINY / "policy.json").read_text())


@dataclass(frozen=True)
class Env:
    """Where a case runs: its temporary folder and, when the case asks, hostile file systems."""

    tmp: Path
    ro: Path | None = None
    full: Path | None = None

    def __truediv__(self, name: str) -> Path:
        return self.tmp / name


@dataclass(frozen=True)
class Case:
    """One hostile command line: ``argv(env)``, the exit code, and phrases the error must contain."""

    id: str
    argv: Callable[[Env], list[str]]
    code: int = 2
    needles: tuple[str, ...] = ()
    files: dict[str, str | bytes] = field(default_factory=dict)  # written into env.tmp first
    setup: Callable[[Env], None] | None = None
    absent: tuple[str, ...] = ()  # names under env.tmp (or env.ro/env.full) that must not exist after
    needs: str = ""  # "ro" or "full": the case needs that file system
    group: str = ""  # the class of issue 13 the case belongs to (set from the corpus's headings)
    slow: bool = False  # seconds, not milliseconds (marked slow in the tests)


def scenario(**changes: str) -> str:
    """The tiny scenario with some lines replaced (``key="line"``) or appended (``extra="..."``)."""
    text = TINY_TOML
    for key, line in changes.items():
        if key == "extra":
            text += "\n" + line + "\n"
        elif key == "task":
            text = text.replace('task = "F goal & G !obs"', f"task = {json.dumps(line)}")
        elif key == "map":
            text = text.replace('map = [\n  "1..",\n  ".o.",\n  "..G",\n]', line)
        else:
            raise KeyError(key)
    return text


def policy(**changes: object) -> str:
    """The tiny policy as JSON with top-level keys or automaton keys (``automaton_x=``) replaced."""
    obj = json.loads(json.dumps(TINY_POLICY))
    for key, value in changes.items():
        if key.startswith("automaton_"):
            obj["automaton"][key[len("automaton_") :]] = value
        else:
            obj[key] = value
    return json.dumps(obj)


def learning(line: str) -> str:
    return scenario(extra=f"[learning]\n{line}")


def tr(formula: str, *more: str) -> Callable[[Env], list[str]]:
    return lambda e: ["translate", formula, *more]


def on(cmd: str, name: str, *more: str) -> Callable[[Env], list[str]]:
    """``ltlrl CMD ENV/NAME MORE...`` (``{tmp}`` in MORE is the case's folder)."""
    return lambda e: [cmd, str(e / name), *(m.replace("{tmp}", str(e.tmp)) for m in more)]


def learn_out(name: str, out: str, *more: str) -> Callable[[Env], list[str]]:
    return lambda e: [
        "learn",
        str(e / name) if name != "SC3" else SC3,
        "--out",
        _place(e, out),
        "--quiet",
        "--no-plots",
        *more,
    ]


def verify_policy(name: str, *more: str) -> Callable[[Env], list[str]]:
    return lambda e: ["verify", "--scenario", str(TINY / "scenario.toml"), "--policy", str(e / name), *more]


def _place(e: Env, path: str) -> str:
    return path.replace("{tmp}", str(e.tmp)).replace("{ro}", str(e.ro)).replace("{full}", str(e.full))


def outp(argv: list[str]) -> Callable[[Env], list[str]]:
    return lambda e: [_place(e, a) for a in argv]


def _mkdir(*names: str) -> Callable[[Env], None]:
    return lambda e: [(e / n).mkdir(parents=True) for n in names] and None


def _loop(name: str) -> Callable[[Env], None]:
    def make(e: Env) -> None:
        (e / name).parent.mkdir(parents=True, exist_ok=True)
        os.symlink(Path(name).name, e / name)

    return make


def _sparse(name: str, size: int) -> Callable[[Env], None]:
    """A file of ``size`` bytes that takes no disk space (it is refused by its size, before reading)."""

    def make(e: Env) -> None:
        with open(e / name, "wb") as fh:
            fh.truncate(size)

    return make


def _big_policy(name: str, size: int) -> Callable[[Env], None]:
    """A policy file of about ``size`` bytes of decisions whose last bracket is missing."""

    def make(e: Env) -> None:
        head = json.dumps({k: v for k, v in TINY_POLICY.items() if k != "decisions"})[:-1]
        one = json.dumps(TINY_POLICY["decisions"][0])
        (e / name).write_text(head + ', "decisions": [' + ", ".join([one] * (size // (len(one) + 2))) + "}")

    return make


def _fifo(name: str) -> Callable[[Env], None]:
    return lambda e: os.mkfifo(e / name)


def _big_map(rows: int, cols: int) -> str:
    body = ",\n".join(
        json.dumps("1" + "." * (cols - 2) + "G") if r == 0 else json.dumps("." * cols) for r in range(rows)
    )
    return f"map = [\n{body}\n]"


def _balanced(depth: int) -> str:
    """``(… & …) & (… & …)``: a formula ``depth`` deep with ``2 ** depth`` propositions."""
    text = "a"
    for _ in range(depth):
        text = f"({text}) & ({text})"
    return text


DEEP_X = "X " * 5000 + "goal"
_BIG_CROSS = "\n".join(f"{k} = {list(range(1, 11))}" for k in ("max_steps", "batch_size", "replay_size",
                                                              "q_init", "patience", "episode_length",
                                                              "check_every"))
DEEP_NOT = "! " * 5000 + "goal"
U_CHAIN = " U ".join(["goal"] * 5001)
AND_CHAIN = " & ".join(["goal"] * 5001)

_CASES: list[Case | str] = [  # a string starts a group: the class of issue 13 it tests
    "1. deep or long formulas",  # 1. deep or long formulas, in every command that reads one
    Case("translate-deep-X", tr(DEEP_X), needles=("formula nesting depth 5000 exceeds the limit 1000",)),
    Case("translate-deep-not", tr(DEEP_NOT), needles=("formula nesting depth 5000 exceeds the limit 1000",)),
    Case("translate-U-chain", tr(U_CHAIN), needles=("nesting depth 5000 exceeds the limit 1000",)),
    Case("translate-and-chain", tr(AND_CHAIN), needles=("nesting depth 5000 exceeds the limit 1000",)),
    Case("translate-deep-G-parens", tr("G(" * 3000 + "a" + ")" * 3000), needles=("nesting depth 3000",)),
    Case("translate-too-long", tr('"' + "x" * 300_000 + '"'), needles=("characters long; the limit is",)),
    Case(
        "translate-too-many-nodes",
        tr(_balanced(14)),  # 32 767 nodes, only 14 deep
        needles=("operators and propositions; the limit is",),
    ),
    Case("explain-deep-X", lambda e: ["explain", DEEP_X], needles=("formula nesting depth 5000",)),
    Case("explain-and-chain", lambda e: ["explain", AND_CHAIN], needles=("nesting depth 5000",)),
    Case("translate-json-deep", tr(DEEP_NOT, "--json"), needles=("nesting depth 5000",)),
    Case("translate-unbalanced", tr("(" * 5000 + "a"), needles=("this '(' is never closed", "position")),
    Case("translate-empty", tr(""), needles=("empty formula",)),
    Case("translate-bad-char", tr("F a ; G b"), needles=("unexpected character ';'", "position 4")),
    Case("translate-other-notation", tr("[] a => <> b"), needles=("write 'G' for 'globally'",)),
    Case("translate-nul", tr("F a\x00"), needles=("U+0000",)),
    Case("translate-huge-quoted-error", tr('"' + "y" * 150_000 + '" &'), needles=("missing operand", "…")),
    Case(
        "learn-deep-task",
        learn_out("deep.toml", "{tmp}/run"),
        files={"deep.toml": scenario(task=DEEP_X)},
        needles=("deep.toml", "formula nesting depth 5000"),
        absent=("run",),
    ),
    Case(
        "render-deep-task",
        on("render", "deep.toml"),
        files={"deep.toml": scenario(task=U_CHAIN)},
        needles=("deep.toml", "nesting depth 5000"),
    ),
    Case(
        "plan-deep-task",
        on("plan", "deep.toml"),
        files={"deep.toml": scenario(task=AND_CHAIN)},
        needles=("nesting depth 5000",),
    ),
    Case(
        "verify-deep-task",
        lambda e: ["verify", "--scenario", str(e / "deep.toml"), "--policy", str(TINY / "policy.json")],
        files={"deep.toml": scenario(task=DEEP_NOT)},
        needles=("deep.toml", "nesting depth 5000"),
    ),
    Case(
        "learn-task-unknown-prop-long",
        learn_out("long.toml", "{tmp}/run"),
        files={"long.toml": scenario(task="F " + "p" * 100_000)},
        needles=("does not define", "characters)"),
        absent=("run",),
    ),
    "1. deep TOML",  # TOML nesting
    Case(
        "render-toml-arrays-2000",
        on("render", "nest.toml"),
        files={"nest.toml": TINY_TOML + "\n[learning]\n" + "x = " + "[" * 2000 + "]" * 2000 + "\n"},
        needles=("nest.toml:", "nested 33 deep; at most 32"),
    ),
    Case(
        "render-toml-inline-5000",
        on("render", "nest.toml"),
        files={"nest.toml": "a = " + "{b = " * 5000 + "1" + "}" * 5000 + "\n" + TINY_TOML},
        needles=("nest.toml:1:", "arrays or inline tables nested"),
    ),
    Case(
        "learn-toml-nested-map",
        learn_out("nest.toml", "{tmp}/run"),
        files={"nest.toml": scenario(map="map = " + "[" * 100 + '"1.G"' + "]" * 100)},
        needles=("nested 33 deep",),
        absent=("run",),
    ),
    Case(
        "plan-toml-nested-in-string-ok",
        on("plan", "str.toml"),
        files={"str.toml": TINY_TOML.replace('name = "tiny"', 'name = "' + "[" * 100 + '"')},
        code=0,
    ),
    "3. numbers that cannot work",  # 3. numbers that pass the type check but cannot work
    Case(
        "learn-replay-1e12",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("replay_size = 1000000000000")},
        needles=("s.toml:", "replay_size must be at most 10000000"),
        absent=("run",),
    ),
    Case(
        "learn-batch-1e9",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("batch_size = 1000000000")},
        needles=("batch_size must be at most 100000",),
        absent=("run",),
    ),
    Case(
        "learn-batch-times-update",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("batch_size = 50000\nupdate_every = 50")},
        needles=("update_every * batch_size must be at most 100000",),
        absent=("run",),
    ),
    Case(
        "learn-accept-nan",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("accept_reward = nan")},
        needles=("accept_reward must be a finite number, got nan",),
        absent=("run",),
    ),
    Case(
        "learn-step-cost-inf",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("step_cost = -inf")},
        needles=("step_cost must be a finite number",),
        absent=("run",),
    ),
    Case(
        "learn-gamma-nan",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("gamma = nan")},
        needles=("gamma",),
        absent=("run",),
    ),
    Case(
        "learn-q-init-huge",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("q_init = 1e300")},
        needles=("q_init must be at most 1e+12 in size",),
        absent=("run",),
    ),
    Case(
        "learn-max-steps-1e30",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("max_steps = 9000000000000000000")},
        needles=("max_steps must be at most 1000000000",),
        absent=("run",),
    ),
    Case(
        "learn-int-too-big-for-toml",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("max_steps = 1" + "0" * 30)},
        needles=("s.toml:", "max_steps must be at most 1000000000"),
        absent=("run",),
    ),
    Case(
        "learn-episode-length-0",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("episode_length = 0")},
        needles=("episode_length must be a positive integer",),
        absent=("run",),
    ),
    Case(
        "learn-check-states-huge",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("check_max_states = 100000000000")},
        needles=("check_max_states must be at most",),
        absent=("run",),
    ),
    Case(
        "learn-optimal-budget-huge",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("optimal_budget = 100000000000000")},
        needles=("optimal_budget must be at most",),
        absent=("run",),
    ),
    Case(
        "learn-epsilon-decay-huge",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": learning("epsilon_decay_steps = 1000000000000000")},
        needles=("epsilon_decay_steps must be at most 1000000000000",),
        absent=("run",),
    ),
    Case(
        "learn-slip-nan",
        learn_out("s.toml", "{tmp}/run"),
        files={"s.toml": TINY_TOML.replace('name = "tiny"', 'name = "tiny"\nslip = nan')},
        needles=("slip must be a probability in [0, 1], got nan",),
        absent=("run",),
    ),
    Case(
        "learn-steps-1e30",
        learn_out("SC3", "{tmp}/run", "--steps", "1" + "0" * 30),
        needles=("argument --steps: expected a positive integer of at most 1,000,000,000",),
        absent=("run",),
    ),
    Case(
        "learn-steps-power",
        learn_out("SC3", "{tmp}/run", "--steps", "10^30"),
        needles=("argument --steps", "'10^30'"),
        absent=("run",),
    ),
    Case(
        "learn-max-steps-0",
        learn_out("SC3", "{tmp}/run", "--max-steps", "0"),
        needles=("argument --max-steps",),
        absent=("run",),
    ),
    Case(
        "learn-seed-negative",
        learn_out("SC3", "{tmp}/run", "--seed", "-1"),
        needles=("argument --seed", "non-negative"),
        absent=("run",),
    ),
    Case(
        "learn-seed-huge",
        learn_out("SC3", "{tmp}/run", "--seed", "9" * 40),
        needles=("below 2**64",),
        absent=("run",),
    ),
    Case(
        "learn-max-memory-word",
        learn_out("SC3", "{tmp}/run", "--max-memory", "lots"),
        needles=("argument --max-memory", "4G"),
        absent=("run",),
    ),
    Case(
        "learn-max-memory-too-small",
        learn_out("SC3", "{tmp}/run", "--max-memory", "1K"),
        needles=("more than --max-memory",),
        absent=("run",),
    ),
    Case(
        "plan-max-states-huge",
        lambda e: ["plan", SC3, "--max-states", "1" + "0" * 40],
        needles=("argument --max-states",),
    ),
    Case(
        "verify-max-states-huge",
        lambda e: ["verify", str(TINY), "--max-states", "1" + "0" * 20],
        needles=("--max-states must be a positive integer of at most",),
    ),
    Case(
        "bench-jobs-huge",
        lambda e: ["bench", "--quick", "--jobs", "1000000000", "--out", str(e / "b")],
        needles=("argument --jobs",),
        absent=("b",),
    ),
    Case(
        "bench-seeds-huge",
        lambda e: ["bench", "--seeds", "10000000", "--out", str(e / "b")],
        needles=("argument --seeds",),
        absent=("b",),
    ),
    "4. huge worlds",  # 4. huge worlds: refused up front
    Case(
        "render-map-too-many-cells",
        on("render", "big.toml"),
        files={"big.toml": scenario(map=_big_map(1001, 1000))},
        needles=("big.toml:", "1,001,000 cells); at most 1,000,000 cells"),
    ),
    Case(
        "learn-map-too-many-cells",
        learn_out("big.toml", "{tmp}/run"),
        files={"big.toml": scenario(map=_big_map(2000, 600))},
        needles=("at most 1,000,000 cells",),
        absent=("run",),
    ),
    Case(
        "plan-file-too-large",
        on("plan", "big.toml"),
        files={"big.toml": "# " + "x" * (3 * 2**20) + "\n"},
        needles=("big.toml", "may have at most 2 MiB"),
    ),
    Case(
        "verify-too-many-agents",
        lambda e: ["verify", "--scenario", str(e / "a.toml"), "--policy", str(TINY / "policy.json")],
        files={
            "a.toml": scenario(
                map='map = ["' + "." * 40 + '", "' + "." * 39 + 'G"]',
                extra="".join(f'[[agents]]\nname = "x{i}"\nstart = [0, {i}]\n' for i in range(1, 17)),
            )
        },
        needles=("17 agents are declared; at most 16",),
    ),
    Case(
        "learn-joint-states-overflow",
        learn_out("j.toml", "{tmp}/run"),
        files={
            "j.toml": scenario(
                map=_big_map(1000, 900),
                extra="".join(f'[[agents]]\nname = "x{i}"\nstart = [5, {i}]\n' for i in range(1, 4)),
            )
        },
        needles=("joint states; at most 2**62",),
        absent=("run",),
    ),
    Case(
        "render-picture-too-large",
        lambda e: ["render", str(e / "m.toml"), "-o", str(e / "m.png")],
        files={"m.toml": scenario(map=_big_map(300, 300))},
        needles=("too many to draw",),
        absent=("m.png",),
    ),
    "2. output paths",  # 2. output paths
    Case(
        "translate-o-parent-is-file",
        outp(["translate", "F a", "-o", "{tmp}/f.txt/x.svg"]),
        files={"f.txt": "x"},
        needles=("f.txt/x.svg", "is a file, not a folder"),
    ),
    Case(
        "translate-o-onto-dir",
        outp(["translate", "F a", "-o", "{tmp}/d.json"]),
        setup=_mkdir("d.json"),
        needles=("d.json", "it is a directory"),
    ),
    Case(
        "translate-o-symlink-loop",
        outp(["translate", "F a", "-o", "{tmp}/loop/x.hoa"]),
        setup=_loop("loop"),
        needles=("loop/x.hoa", "symlink loop"),
    ),
    Case(
        "translate-o-readonly",
        outp(["translate", "F a", "-o", "{ro}/x.json"]),
        needs="ro",
        needles=("x.json", "read-only"),
        absent=("{ro}/x.json",),
    ),
    Case(
        "translate-o-full-disk",
        outp(["translate", "G F a & G F b", "-o", "{full}/x.json"]),
        needs="full",
        needles=("x.json", "no space left on the device"),
        absent=("{full}/x.json",),
    ),
    Case(
        "translate-o-bad-suffix",
        outp(["translate", "F a", "-o", "{tmp}/x.txt"]),
        needles=("x.txt", "ending in"),
        absent=("x.txt",),
    ),
    Case(
        "explain-o-is-file",
        outp(["explain", "F a", "-o", "{tmp}/f.txt"]),
        files={"f.txt": "x"},
        needles=("f.txt", "a file of that name exists"),
    ),
    Case(
        "explain-o-readonly",
        outp(["explain", "F a", "-o", "{ro}/pics"]),
        needs="ro",
        needles=("pics", "read-only"),
        absent=("{ro}/pics",),
    ),
    Case(
        "render-o-parent-is-file",
        lambda e: ["render", SC3, "-o", str(e / "f.txt" / "x.png")],
        files={"f.txt": "x"},
        needles=("is a file, not a folder",),
    ),
    Case(
        "render-o-onto-dir",
        lambda e: ["render", SC3, "-o", str(e / "d.png")],
        setup=_mkdir("d.png"),
        needles=("d.png", "it is a directory"),
    ),
    Case(
        "render-o-full-disk",
        outp(["render", SC3, "-o", "{full}/x.png"]),
        needs="full",
        needles=("x.png", "no space left"),
        absent=("{full}/x.png",),
    ),
    Case(
        "verify-certificate-onto-dir",
        lambda e: ["verify", str(TINY), "--certificate", str(e / "c")],
        setup=_mkdir("c"),
        needles=("argument --certificate", "it is a directory"),
    ),
    Case(
        "verify-certificate-readonly",
        outp(["verify", str(TINY), "--certificate", "{ro}/c.json"]),
        needs="ro",
        needles=("c.json", "read-only"),
    ),
    Case(
        "verify-certificate-full",
        outp(["verify", str(TINY), "--certificate", "{full}/c.json"]),
        needs="full",
        needles=("c.json", "no space left"),
        absent=("{full}/c.json",),
    ),
    Case(
        "verify-dot-parent-is-file",
        lambda e: ["verify", str(TINY), "--dot", str(e / "f.txt" / "p.dot")],
        files={"f.txt": "x"},
        needles=("p.dot", "is a file, not a folder"),
    ),
    Case(
        "verify-o-symlink-loop",
        lambda e: ["verify", str(TINY), "-o", str(e / "loop" / "p.svg")],
        setup=_loop("loop"),
        needles=("p.svg", "symlink loop"),
    ),
    Case(
        "verify-plan-png-readonly",
        outp(["verify", str(TINY), "--plan-png", "{ro}/p.png"]),
        needs="ro",
        needles=("p.png", "read-only"),
    ),
    Case(
        "learn-out-readonly",
        outp(["learn", SC3, "--out", "{ro}/run", "--quiet"]),
        needs="ro",
        needles=("run", "read-only"),
        absent=("{ro}/run",),
    ),
    Case(
        "learn-out-full-disk",
        outp(["learn", SC3, "--out", "{full}/run", "--quiet", "--no-plots"]),
        needs="full",
        needles=("no space left on the device",),
        absent=("{full}/run",),
    ),
    Case(
        "learn-out-is-file",
        learn_out("SC3", "{tmp}/f.txt"),
        files={"f.txt": "x"},
        needles=("f.txt", "exists and is not a directory"),
    ),
    Case(
        "learn-out-below-file",
        learn_out("SC3", "{tmp}/f.txt/run"),
        files={"f.txt": "x"},
        needles=("is a file, not a folder",),
    ),
    Case(
        "learn-out-symlink-loop",
        learn_out("SC3", "{tmp}/loop/run"),
        setup=_loop("loop"),
        needles=("symlink loop",),
    ),
    Case(
        "learn-out-not-empty",
        learn_out("SC3", "{tmp}/run"),
        files={"run/keep.txt": "keep"},
        needles=("is not empty", "--force"),
    ),
    Case(
        "plan-out-is-file",
        lambda e: ["plan", SC3, "--out", str(e / "f.txt")],
        files={"f.txt": "x"},
        needles=("exists and is not a directory",),
    ),
    Case(
        "plan-out-readonly",
        outp(["plan", SC3, "--out", "{ro}/run"]),
        needs="ro",
        needles=("read-only",),
        absent=("{ro}/run",),
    ),
    Case(
        "plan-out-full",
        outp(["plan", SC3, "--out", "{full}/run"]),
        needs="full",
        needles=("no space left",),
        absent=("{full}/run",),
    ),
    Case(
        "bench-out-is-file",
        lambda e: ["bench", "--quick", "--out", str(e / "f.txt")],
        files={"f.txt": "x"},
        needles=("argument --out", "a file of that name exists"),
    ),
    Case(
        "bench-doc-onto-dir",
        lambda e: ["bench", "--quick", "--doc", str(e / "d"), "--out", str(e / "b")],
        setup=_mkdir("d"),
        needles=("argument --doc", "it is a directory"),
        absent=("b",),
    ),
    Case(
        "bench-report-only-nested-row",
        lambda e: ["bench", "--report-only", "--out", str(e / "b"), "--doc", str(e / "b" / "r.md")],
        files={"b/results.jsonl": "[" * 100_000 + "]" * 100_000 + "\n"},
        needles=("results.jsonl:1: not a JSON row",),
        absent=("b/r.md",),
    ),
    Case(
        "bench-report-only-row-not-object",
        lambda e: ["bench", "--report-only", "--out", str(e / "b"), "--doc", str(e / "b" / "r.md")],
        files={"b/results.jsonl": '{"scenario": "x"}\n[1, 2]\n'},
        needles=("results.jsonl:2: expected a JSON object per line",),
        absent=("b/r.md",),
    ),
    Case(
        "bench-report-only-meta-nested",
        lambda e: ["bench", "--report-only", "--out", str(e / "b"), "--doc", str(e / "b" / "r.md")],
        files={"b/results.jsonl": '{"scenario": "x"}\n', "b/meta.json": "[" * 100_000 + "]" * 100_000},
        needles=("meta.json", "nested too deeply"),
        absent=("b/r.md",),
    ),
    Case(
        "bench-report-only-components-not-a-list",
        lambda e: ["bench", "--report-only", "--out", str(e / "b"), "--doc", str(e / "b" / "r.md")],
        files={"b/results.jsonl": '{"scenario": "x"}\n', "b/meta.json": "{}", "b/components.json": "[1]"},
        needles=("components.json", "expected a JSON array of objects"),
        absent=("b/r.md",),
    ),
    Case(
        "bench-report-only-rows-not-utf8",
        lambda e: ["bench", "--report-only", "--out", str(e / "b"), "--doc", str(e / "b" / "r.md")],
        files={"b/results.jsonl": b'{"scenario": "x"}\n\xff\n'},
        needles=("results.jsonl", "not UTF-8 text (byte 0xff"),
        absent=("b/r.md",),
    ),
    Case(
        "sweep-report-only-meta-list",
        lambda e: ["sweep", str(EXAMPLES / "sweeps" / "gamma_options.toml"), "--report-only", "--out",
                   str(e / "s")],
        files={"s/results.jsonl": '{"scenario": "x"}\n', "s/meta.json": "[1, 2]"},
        needles=("meta.json", "expected a JSON object, got list"),
        absent=("s/report.md",),
    ),
    Case(
        "sweep-report-only-meta-wrong-shape",
        lambda e: ["sweep", str(EXAMPLES / "sweeps" / "gamma_options.toml"), "--report-only", "--out",
                   str(e / "s")],
        files={"s/results.jsonl": '{"scenario": "x"}\n', "s/meta.json": '{"cross": 5, "machine": 1}'},
        needles=("do not have the shape ltlrl writes", "edited?"),
        absent=("s/report.md",),
    ),
    Case(
        "bench-report-only-missing",
        lambda e: ["bench", "--report-only", "--out", str(e / "b")],
        needles=("results.jsonl does not exist",),
    ),
    Case(
        "show-o-onto-dir",
        lambda e: ["show", str(TINY), "-o", str(e / "d.html")],
        setup=_mkdir("d.html"),
        needles=("argument -o/--output", "it is a directory"),
    ),
    Case(
        "show-o-parent-is-file",
        lambda e: ["show", str(TINY), "-o", str(e / "f.txt" / "p.html")],
        files={"f.txt": "x"},
        needles=("is a file, not a folder",),
    ),
    Case(
        "show-o-full-disk",
        outp(["show", str(TINY), "-o", "{full}/p.html"]),
        needs="full",
        needles=("p.html", "no space left"),
        absent=("{full}/p.html",),
    ),
    Case(
        "show-deep-formula",
        lambda e: ["show", "--formula", DEEP_X, "-o", str(e / "p.html")],
        needles=("formula nesting depth 5000",),
        absent=("p.html",),
    ),
    Case(
        "sweep-toml-nested",
        lambda e: ["sweep", str(e / "s.toml"), "--out", str(e / "o")],
        files={"s.toml": "a = " + "[" * 3000 + "]" * 3000 + "\n"},
        needles=("s.toml:1:", "nested 33 deep"),
        absent=("o",),
    ),
    Case(
        "sweep-seeds-1e11",
        lambda e: ["sweep", str(e / "s.toml"), "--out", str(e / "o"), "--dry-run"],
        files={"s.toml": f'scenarios = ["{SC3}"]\nseeds = 100000000000\n'},
        needles=("s.toml:2:9", "a sweep has at most 100000 runs"),
        absent=("o",),
    ),
    Case(
        "sweep-seed-beyond-64-bits",
        lambda e: ["sweep", str(e / "s.toml"), "--out", str(e / "o"), "--dry-run"],
        files={"s.toml": f'scenarios = ["{SC3}"]\nseeds = [{2**64}]\n'},
        needles=("below 2**64",),
        absent=("o",),
    ),
    Case(
        "sweep-cross-10-million-settings",
        lambda e: ["sweep", str(e / "s.toml"), "--out", str(e / "o"), "--dry-run"],
        files={"s.toml": f'scenarios = ["{SC3}"]\nseeds = 1\n[cross]\n{_BIG_CROSS}\n'},
        needles=("10,000,000 runs", "more than 100000"),
        absent=("o",),
    ),
    Case(
        "sweep-out-full-disk",
        outp(["sweep", str(EXAMPLES / "sweeps" / "gamma_options.toml"), "--out", "{full}/sw", "--jobs", "1"]),
        needs="full",
        needles=("no space left on the device",),
        absent=("{full}/sw", "{full}/.sw.ltlrl-lock"),
    ),
    Case(
        "sweep-file-is-dir",
        lambda e: ["sweep", str(e / "s.toml"), "--out", str(e / "o")],
        setup=_mkdir("s.toml"),
        needles=("s.toml", "is a directory"),
        absent=("o",),
    ),
    Case(
        "sweep-out-is-file",
        lambda e: ["sweep", str(e / "s.toml"), "--out", str(e / "f.txt")],
        files={"s.toml": "", "f.txt": "x"},
        needles=("argument --out", "a file of that name exists"),
    ),
    "8. input paths and encodings",  # 8. weak messages: the path itself
    Case(
        "render-scenario-is-dir",
        on("render", "d.toml"),
        setup=_mkdir("d.toml"),
        needles=("d.toml", "is a directory (expected a scenario file"),
    ),
    Case(
        "render-scenario-loop",
        on("render", "l.toml"),
        setup=_loop("l.toml"),
        needles=("l.toml", "symlink loop"),
    ),
    Case("render-scenario-missing", on("render", "none.toml"), needles=("none.toml", "no such file")),
    Case(
        "show-scenario-loop",
        lambda e: ["show", str(e / "l.toml"), "-o", str(e / "p.html")],
        setup=_loop("l.toml"),
        needles=("l.toml", "symlink loop"),
        absent=("p.html",),
    ),
    Case(
        "show-scenario-fifo",
        lambda e: ["show", str(e / "p.toml"), "-o", str(e / "p.html")],
        setup=_fifo("p.toml"),
        needles=("p.toml", "not a regular file"),
        absent=("p.html",),
    ),
    Case(
        "show-scenario-missing",
        lambda e: ["show", str(e / "none.toml"), "-o", str(e / "p.html")],
        needles=("none.toml", "no such file (expected a scenario file"),
        absent=("p.html",),
    ),
    Case(
        "render-scenario-fifo",
        on("render", "p.toml"),
        setup=_fifo("p.toml"),
        needles=("p.toml", "not a regular file"),
    ),
    Case(
        "render-scenario-utf16",
        on("render", "u.toml"),
        files={"u.toml": TINY_TOML.encode("utf-16")},
        needles=("u.toml", "UTF-16"),
    ),
    Case(
        "render-scenario-latin1",
        on("render", "l.toml"),
        files={"l.toml": TINY_TOML.replace("A 3x3 room", "Ä room").encode("latin-1")},
        needles=("l.toml", "is not UTF-8 text: byte 0xc4 at line 1, column 3"),
    ),
    Case(
        "render-scenario-bom-ok",
        on("render", "b.toml"),
        files={"b.toml": b"\xef\xbb\xbf" + TINY_TOML.encode()},
        code=0,
    ),
    Case(
        "render-scenario-binary",
        on("render", "x.toml"),
        files={"x.toml": bytes(range(256)) * 4},
        needles=("x.toml", "not UTF-8"),
    ),
    Case(
        "render-scenario-empty", on("render", "e.toml"), files={"e.toml": ""}, needles=("e.toml", "missing")
    ),
    Case(
        "render-map-unknown-char",
        on("render", "m.toml"),
        files={"m.toml": scenario(map='map = ["1.G", ".x."]')},
        needles=("m.toml:", "unknown character 'x' at column 1"),
    ),
    Case(
        "render-map-unicode-digit",
        on("render", "m.toml"),
        files={"m.toml": scenario(map='map = ["1.G", ".٣."]')},
        needles=("unknown character '٣'",),
    ),
    Case(
        "render-long-region-name",
        on("render", "r.toml"),
        files={"r.toml": TINY_TOML + "\n[regions]\n" + "R" * 500_000 + ' = "Q"\n'},
        needles=("characters)",),
    ),
    Case(
        "render-long-key",
        on("render", "k.toml"),
        files={"k.toml": "k" * 1_000_000 + " = 1\n" + TINY_TOML},
        needles=("unknown top-level key", "(1000000 characters)"),
    ),
    Case("verify-rundir-missing", lambda e: ["verify", str(e / "nope")], needles=("is not a run directory",)),
    Case(
        "verify-rundir-is-file",
        lambda e: ["verify", str(e / "f.txt")],
        files={"f.txt": "x"},
        needles=("is not a run directory",),
    ),
    Case(
        "verify-rundir-policy-is-dir",
        lambda e: ["verify", str(e / "run")],
        files={"run/scenario.toml": TINY_TOML},
        setup=_mkdir("run/policy.json"),
        needles=("run/policy.json", "is a directory"),
    ),
    Case(
        "verify-rundir-scenario-loop",
        lambda e: ["verify", str(e / "run")],
        files={"run/policy.json": json.dumps(TINY_POLICY)},
        setup=_loop("run/scenario.toml"),
        needles=("run/scenario.toml", "symlink loop"),
    ),
    Case(
        "verify-rundir-lacks-both",
        lambda e: ["verify", str(e / "run")],
        setup=_mkdir("run"),
        needles=("lacks scenario.toml and policy.json",),
    ),
    "1/3/8. policy files",  # 1/3/8 policy files
    Case(
        "verify-policy-nested-100000",
        verify_policy("p.json"),
        files={"p.json": "[" * 100_000 + "]" * 100_000},
        needles=("p.json", "nested too deeply"),
    ),
    Case(
        "verify-policy-object-nested",
        verify_policy("p.json"),
        files={"p.json": '{"a":' * 100_000 + "1" + "}" * 100_000},
        needles=("nested too deeply",),
    ),
    Case(
        "verify-policy-1e9-states",
        verify_policy("p.json"),
        files={"p.json": policy(automaton_states=10**9)},
        needles=("p.json", "claims 1,000,000,000 states; at most 1,000,000"),
    ),
    Case(
        "verify-policy-accepting-list",
        verify_policy("p.json"),
        files={"p.json": policy(automaton_accepting=[[0]])},
        needles=("accepting[0] must be a state number",),
    ),
    Case(
        "verify-policy-aps-list",
        verify_policy("p.json"),
        files={"p.json": policy(automaton_aps=[["goal"]])},
        needles=("aps[0] must be a proposition name",),
    ),
    Case(
        "verify-policy-edge-bad-state",
        verify_policy("p.json"),
        files={"p.json": policy(automaton_edges=[[0, "true", [1]]])},
        needles=("edge #0 (0, 'true', [1])", "is not a state"),
    ),
    Case(
        "verify-policy-deep-guard",
        verify_policy("p.json"),
        files={"p.json": policy(automaton_edges=[[0, "!" * 999 + "zz", 0]])},
        needles=("guard mentions proposition 'zz'",),
    ),
    Case(
        "verify-policy-deeper-guard",
        verify_policy("p.json"),
        files={"p.json": policy(automaton_edges=[[0, "!" * 1001 + "goal", 0]])},
        needles=("formula nesting depth 1001 exceeds the limit 1000",),
    ),
    Case(
        "verify-policy-nan",
        verify_policy("p.json"),
        files={"p.json": json.dumps(TINY_POLICY).replace('"automaton": 0', '"automaton": NaN', 1)},
        needles=("p.json:1:", "NaN is not valid JSON"),
    ),
    Case(
        "verify-policy-duplicate-key",
        verify_policy("p.json"),
        files={"p.json": '{"schema": "ltlrl.policy/1", "schema": "x"}'},
        needles=("duplicate key 'schema'",),
    ),
    Case(
        "verify-policy-huge-int",
        verify_policy("p.json"),
        files={"p.json": json.dumps(TINY_POLICY).replace('"automaton": 0', '"automaton": ' + "9" * 5000, 1)},
        needles=("p.json",),
    ),
    Case(
        "verify-policy-long-agent",
        verify_policy("p.json"),
        files={"p.json": policy(agents=["a" * 10_000_000])},
        needles=("agent names have at most 256 characters", "(10000000 characters)"),
    ),
    Case(
        "verify-policy-deep-formula",
        verify_policy("p.json"),
        files={"p.json": policy(formula=DEEP_X)},
        needles=("formula nesting depth 5000",),
    ),
    Case(
        "verify-policy-is-dir",
        verify_policy("p.json"),
        setup=_mkdir("p.json"),
        needles=("p.json", "directory"),
    ),
    Case(
        "verify-policy-loop",
        verify_policy("p.json"),
        setup=_loop("p.json"),
        needles=("p.json", "symlink loop"),
    ),
    Case(
        "verify-policy-too-large",
        verify_policy("p.json"),
        setup=_sparse("p.json", 300 * 2**20),
        needles=("p.json", "may have at most 32 MiB"),
    ),
    Case(
        "verify-policy-31mib-broken-at-the-end",  # the costliest refusal: all of it is parsed first
        verify_policy("p.json"),
        setup=_big_policy("p.json", 31 * 2**20),
        needles=("p.json:1:", "not valid JSON"),
        slow=True,
    ),
    Case(
        "verify-policy-utf16",
        verify_policy("p.json"),
        files={"p.json": json.dumps(TINY_POLICY).encode("utf-16")},
        needles=("UTF-16",),
    ),
    Case(
        "verify-policy-bom-ok",
        verify_policy("p.json"),
        files={"p.json": b"\xef\xbb\xbf" + json.dumps(TINY_POLICY).encode()},
        code=0,
    ),
    "8. the command line",  # 8. the command line itself
    Case(
        "top-unknown-command",
        lambda e: ["lern", SC3],
        needles=("unknown command 'lern' (did you mean 'learn'?)",),
    ),
    Case(
        "top-unknown-command-far", lambda e: ["frobnicate"], needles=("unknown command 'frobnicate'", "learn")
    ),
    Case(
        "learn-unknown-flag",
        learn_out("SC3", "{tmp}/run", "--forse"),
        needles=(
            "ltlrl learn: error: unrecognized argument: --forse (did you mean '--force'?)",
            "usage: ltlrl learn",
        ),
        absent=("run",),
    ),
    Case("translate-unknown-flag", tr("F a", "--jsn"), needles=("usage: ltlrl translate", "--json")),
    Case(
        "verify-unknown-flag-value",
        lambda e: ["verify", str(TINY), "--certficate=x.json"],
        needles=("usage: ltlrl verify", "--certificate"),
    ),
    Case("plan-missing-scenario-arg", lambda e: ["plan"], needles=("usage: ltlrl plan", "SCENARIO.toml")),
    Case(
        "learn-missing-out",
        lambda e: ["learn", SC3],
        needles=("the following arguments are required: --out",),
    ),
    *(
        Case(
            f"{cmd}-unknown-flag-and-missing-arguments",
            lambda e, cmd=cmd: [cmd, "--bogus-flag"],
            needles=(f"ltlrl {cmd}: error: unrecognized argument: --bogus-flag", f"usage: ltlrl {cmd}"),
        )
        for cmd in ("translate", "explain", "learn", "plan", "render", "show", "sweep")
    ),
    Case(
        "top-unknown-flag-before-command",
        lambda e: ["--verbose", "learn", SC3],
        needles=("ltlrl: error: unrecognized argument: --verbose", "usage: ltlrl "),
    ),
    Case(
        "learn-max-memory-overflow",
        learn_out("SC3", "{tmp}/run", "--max-memory", "9" * 400 + "T"),
        needles=("argument --max-memory", "at most 1 EiB"),
        absent=("run",),
    ),
    Case(
        "verify-unknown-flag-abbreviation-ok-typo-not",
        lambda e: ["verify", str(TINY), "--optim", "--certifcate", str(e / "c.json")],
        needles=("unrecognized argument: --certifcate", "did you mean '--certificate'"),
        absent=("c.json",),
    ),
    Case(
        "verify-both-forms",
        lambda e: ["verify", str(TINY), "--scenario", SC3],
        needles=("give either RUN_DIR or --scenario and --policy",),
    ),
]


def _grouped(items: list[Case | str]) -> list[Case]:
    group, cases = "", []
    for item in items:
        if isinstance(item, str):
            group = item
        else:
            cases.append(replace(item, group=group))
    return cases


CASES: list[Case] = _grouped(_CASES)


def mount_tmpfs(where: Path, options: str) -> bool:
    """Mount a small tmpfs at ``where`` (root only); False when the system does not allow it."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        return False
    where.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
                          capture_output=True, timeout=30)
    return proc.returncode == 0


def umount(where: Path) -> None:
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        subprocess.run(["umount", "-l", str(where)], capture_output=True, timeout=30)



def mount_full(where: Path) -> bool:
    """Mount a 64 KiB tmpfs at ``where`` and fill it to its last bytes (root only; False otherwise)."""
    if not mount_tmpfs(where, "size=64k"):
        return False
    fd = os.open(where / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        with contextlib.suppress(OSError):  # until ENOSPC
            while True:
                os.write(fd, b"\0" * 512)
    finally:
        os.close(fd)
    return True


def prepare(case: Case, env: Env) -> list[str]:
    """Create the case's files in ``env`` and return its command line (without the program name)."""
    for name, content in case.files.items():
        p = env / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8")
    if case.setup is not None:
        case.setup(env)
    return case.argv(env)


def place(env: Env, path: str) -> Path:
    """A path of ``absent`` (``{ro}/x`` or ``{full}/x`` or a name in the case folder)."""
    return Path(_place(env, path)) if path.startswith("{") else env / path
