"""The hand-written policy.json in docs/reference.md is valid, and is the shipped golden case tiny_ok."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from ltlrl.envs import parse_scenario
from ltlrl.policy import policy_from_json, read_policy
from ltlrl.verify import verify_policy

ROOT = Path(__file__).resolve().parent.parent
DOC = (ROOT / "docs" / "reference.md").read_text(encoding="utf-8")
CASE = ROOT / "verify" / "cases" / "tiny_ok"


def _block(lang: str, start: str) -> str:
    for m in re.finditer(rf"```{lang}\n(.*?)```", DOC, re.S):
        if m.group(1).lstrip().startswith(start):
            return m.group(1)
    raise AssertionError(f"no ```{lang} block starting with {start!r} in docs/reference.md")


def test_doc_scenario_is_the_case_scenario() -> None:
    text = _block("toml", "# A 3x3 room")
    assert text == (CASE / "scenario.toml").read_text(encoding="utf-8")
    assert hashlib.sha256(text.encode()).hexdigest() in DOC


def test_doc_policy_is_the_case_policy_and_is_certified() -> None:
    obj = json.loads(_block("json", '{\n  "schema": "ltlrl.policy/1"'))
    doc_policy = policy_from_json(obj, source="docs/reference.md")
    assert doc_policy == read_policy(CASE / "policy.json")
    sc = parse_scenario(_block("toml", "# A 3x3 room"), source="tiny.toml")
    cert = verify_policy(sc, doc_policy, backend="builtin")
    assert cert.certified and cert.plan_cost == (4, 1)
