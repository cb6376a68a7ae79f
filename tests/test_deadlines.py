"""The deadline rule of tests/README.md, checked on the tests' own source (issue 36).

A timeout the product enforces in a test is derived from a baseline measured in the same test
(``timeout_for``) or is ``HANG_ONLY_S``; never a number of seconds written into the command.
A ``time.sleep`` waits inside a loop that polls for a condition, never as a fixed delay
before a check; a sleep that is the point of the test (a signal at a chosen moment after the
child's readiness, a child that waits to be killed) says so on its line: ``# deliberate:``.
"""
import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
TIMEOUT_OPTIONS = ("--step-timeout", "--point-timeout")
FILES = sorted(p for p in TESTS.rglob("test_*.py"))


def _literal_seconds(node) -> bool:
    return isinstance(node, ast.Constant) and (
        isinstance(node.value, (int, float)) and not isinstance(node.value, bool)
        or isinstance(node.value, str) and node.value.replace(".", "", 1).isdigit())


def _problems(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tree = ast.parse(text)
    loops = {id(n) for loop in ast.walk(tree) if isinstance(loop, (ast.While, ast.For))
             for n in ast.walk(loop)}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.List, ast.Tuple)) or isinstance(node, ast.Call):
            items = node.elts if not isinstance(node, ast.Call) else node.args
            for a, b in zip(items, items[1:]):
                if isinstance(a, ast.Constant) and a.value in TIMEOUT_OPTIONS and \
                        _literal_seconds(b):
                    out.append(f"{path.name}:{b.lineno}: {a.value} {b.value!r} (absolute; use "
                               "timeout_for(baseline) or HANG_ONLY_S)")
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
                node.func.attr == "sleep" and id(node) not in loops and \
                "# deliberate:" not in lines[node.lineno - 1]:
            out.append(f"{path.name}:{node.lineno}: time.sleep outside a polling loop")
    return out


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(TESTS)) for p in FILES])
def test_no_absolute_deadline_and_no_bare_sleep(path):
    problems = _problems(path)
    assert not problems, "\n".join(problems)


def test_the_rule_catches_what_it_forbids(tmp_path):
    bad = tmp_path / "test_bad.py"
    bad.write_text('import time\ncli("run", "--step-timeout", "3")\nr = ["--point-timeout", 8]\n'
                   "time.sleep(1.0)\nwhile x:\n    time.sleep(0.1)\n"
                   "time.sleep(2)  # deliberate: the moment under test\n")
    found = _problems(bad)
    assert len(found) == 3 and "time.sleep outside" in found[-1], found
