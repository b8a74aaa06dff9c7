#!/usr/bin/env python3
"""Mutation check of the force laws: flip an operator or a sign, run the tests, report who noticed.

    python tools/mutate.py --sample 40 --seed 1           # a seeded random sample
    python tools/mutate.py --list                         # every mutant, no test run
    python tools/mutate.py --sample 40 --json mutants.json
    python tools/mutate.py --target usv_mujoco/analysis/metrics.py:itae --tests tests/test_metrics.py --fast-only

Mutants (one change each, in the source text, formatting kept):
  * arithmetic: ``+`` ↔ ``-``, ``*`` ↔ ``/``;
  * sign: a unary minus removed;
  * comparison: ``<`` ↔ ``<=``, ``>`` ↔ ``>=``, ``==`` ↔ ``!=``, ``<`` ↔ ``>``.
They are made in the law functions of the force-law files: every
``@compiled`` function, and the record builders (``*_law``, the wave and
added-mass set-up) of ``usv_mujoco/physics/forces/*.py``, ``frames.py`` and the
composition in ``physics/kernel.py``. Validation code and messages are not mutated.

Each mutant is written into the file, then the tests run in two stages:
the law-focused tests (fast); if the mutant survives them, the whole suite
(``pytest -x``). A mutant is *killed* when a test fails, *timeout* when the
run exceeds ``--timeout`` (counted as killed), *survived* otherwise. The file
is restored after each mutant, also on Ctrl-C. Compiled code is cached in a
temporary folder per mutant (each mutant is a fresh numba compile, ~5 s).
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGETS = sorted((ROOT / "usv_mujoco" / "physics" / "forces").glob("*.py")) + [
    ROOT / "usv_mujoco" / "physics" / "frames.py",
    ROOT / "usv_mujoco" / "physics" / "kernel.py",
]
#: functions mutated besides the @compiled ones: the builders of the laws' parameter records
BUILDERS = re.compile(r"^(\w+_law|vessel_law)$")
BUILDER_CLASSES = {"WaveField": {"__init__"}, "AddedMass": {"__init__"}}
FAST_TESTS = ["tests/test_laws.py", "tests/test_kernel.py", "tests/test_physics.py", "tests/test_fossen3dof.py"]

SWAPS = {
    ast.Add: ("+", "-"),
    ast.Sub: ("-", "+"),
    ast.Mult: ("*", "/"),
    ast.Div: ("/", "*"),
}
COMPARE_SWAPS = {
    ast.Lt: [("<", "<="), ("<", ">")],
    ast.LtE: [("<=", "<")],
    ast.Gt: [(">", ">="), (">", "<")],
    ast.GtE: [(">=", ">")],
    ast.Eq: [("==", "!=")],
    ast.NotEq: [("!=", "==")],
}


@dataclass
class Mutant:
    path: str  # relative to the repository
    line: int  # 1-based
    start: int  # byte offset in the file
    end: int
    old: str
    new: str
    function: str
    status: str = ""
    killed_by: str = ""
    seconds: float = 0.0

    @property
    def label(self) -> str:
        return f"{self.path}:{self.line} {self.function}: {self.old!r} -> {self.new!r}"


def _offsets(source: bytes) -> list[int]:
    starts = [0]
    for i, b in enumerate(source):
        if b == 0x0A:
            starts.append(i + 1)
    return starts


def _mutated_functions(tree: ast.Module, only: set[str] | None = None):
    """(qualified name, node) of each function whose body is a law (or each function named in ``only``)."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            compiled = any(isinstance(d, ast.Name) and d.id == "compiled" for d in node.decorator_list)
            if (node.name in only) if only is not None else (compiled or BUILDERS.match(node.name)):
                yield node.name, node
        elif isinstance(node, ast.ClassDef) and only is not None:
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and f"{node.name}.{item.name}" in only:
                    yield f"{node.name}.{item.name}", item
        elif isinstance(node, ast.ClassDef) and node.name in BUILDER_CLASSES:
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and item.name in BUILDER_CLASSES[node.name]:
                    yield f"{node.name}.{item.name}", item


def _gap(source: bytes, offsets: list[int], a: ast.AST, b: ast.AST) -> tuple[int, int]:
    start = offsets[a.end_lineno - 1] + a.end_col_offset
    end = offsets[b.lineno - 1] + b.col_offset
    return start, end


def find_mutants(path: Path, only: set[str] | None = None) -> list[Mutant]:
    source = path.read_bytes()
    offsets = _offsets(source)
    tree = ast.parse(source)
    rel = path.relative_to(ROOT).as_posix()
    out: list[Mutant] = []

    def add(start: int, end: int, old: str, new: str, line: int, fn: str) -> None:
        out.append(Mutant(rel, line, start, end, old, new, fn))

    for name, fn in _mutated_functions(tree, only):
        body = fn.body[1:] if fn.body and isinstance(fn.body[0], ast.Expr) and isinstance(
            fn.body[0].value, ast.Constant) else fn.body  # fmt: skip
        for stmt in body:
            for node in ast.walk(stmt):
                if isinstance(node, ast.JoinedStr):
                    continue
                if isinstance(node, ast.BinOp) and type(node.op) in SWAPS:
                    s, e = _gap(source, offsets, node.left, node.right)
                    old, new = SWAPS[type(node.op)]
                    gap = source[s:e].decode()
                    i = gap.find(old)
                    if i >= 0 and gap.count(old) == 1:
                        add(s + i, s + i + len(old), old, new, node.lineno, name)
                elif isinstance(node, ast.AugAssign) and type(node.op) in SWAPS:
                    s, e = _gap(source, offsets, node.target, node.value)
                    old, new = SWAPS[type(node.op)]
                    gap = source[s:e].decode()
                    i = gap.find(old + "=")
                    if i >= 0:
                        add(s + i, s + i + len(old), old, new, node.lineno, name)
                elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
                    s = offsets[node.lineno - 1] + node.col_offset
                    if source[s : s + 1] == b"-":
                        add(s, s + 1, "-", "", node.lineno, name)
                elif isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in COMPARE_SWAPS:
                    s, e = _gap(source, offsets, node.left, node.comparators[0])
                    gap = source[s:e].decode()
                    for old, new in COMPARE_SWAPS[type(node.ops[0])]:
                        m = re.search(r"(?<![<>=!])" + re.escape(old) + r"(?![<>=])", gap)
                        if m:
                            add(s + m.start(), s + m.end(), old, new, node.lineno, name)
    return out


def apply(m: Mutant) -> bytes:
    path = ROOT / m.path
    original = path.read_bytes()
    assert original[m.start : m.end].decode() == m.old, m.label
    mutated = original[: m.start] + m.new.encode() + original[m.end :]
    ast.parse(mutated)  # still valid Python
    path.write_bytes(mutated)
    return original


def run_tests(tests: list[str], timeout: float, env: dict[str, str]) -> tuple[str, str]:
    """('killed' | 'survived' | 'timeout', first failing test)."""
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not browser", *tests]
    try:
        r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return "timeout", ""
    if r.returncode == 0:
        return "survived", ""
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", r.stdout, flags=re.M)
    return "killed", failed[0] if failed else f"exit {r.returncode}"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--sample", type=int, default=0, help="test a seeded random sample of N mutants (0 = all)")
    p.add_argument("--seed", type=int, default=1, help="seed of the sample (default 1)")
    p.add_argument("--list", action="store_true", help="list the mutants and exit")
    p.add_argument("--timeout", type=float, default=900.0, help="seconds per test run (default 900)")
    p.add_argument("--fast-only", action="store_true", help="only the law-focused tests, not the whole suite")
    p.add_argument("--json", type=Path, help="write the results here")
    p.add_argument(
        "--target",
        action="append",
        default=[],
        metavar="FILE:FUNC[,FUNC]",
        help="mutate these functions (Class.method too) instead of the force laws; repeatable",
    )
    p.add_argument(
        "--tests",
        action="append",
        default=[],
        metavar="TESTFILE",
        help="with --target: the focused tests run first (default: the laws' tests)",
    )
    args = p.parse_args(argv)

    if args.target:
        targets = []
        for item in args.target:
            file, _, names = item.partition(":")
            targets.append((ROOT / file, set(filter(None, names.split(","))) or None))
        mutants = [m for path, only in targets for m in find_mutants(path, only)]
    else:
        mutants = [m for path in TARGETS for m in find_mutants(path)]
    fast_tests = args.tests or FAST_TESTS
    if args.list:
        for m in mutants:
            print(m.label)
        print(f"{len(mutants)} mutants")
        return 0
    chosen = random.Random(args.seed).sample(mutants, args.sample) if 0 < args.sample < len(mutants) else mutants
    print(f"{len(chosen)} of {len(mutants)} mutants (seed {args.seed})", flush=True)

    def stop(signum, _frame):
        raise KeyboardInterrupt

    # Ctrl-C and SIGTERM (also when started in the background, where SIGINT is ignored) restore the file
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    done: list[Mutant] = []
    try:
        for i, m in enumerate(chosen, 1):
            cache = tempfile.mkdtemp(prefix="usv-mutant-")
            env = dict(os.environ, USV_MUJOCO_CACHE_DIR=cache)
            env.pop("USV_MUJOCO_NO_NUMBA", None)
            start = time.perf_counter()
            original = apply(m)
            try:
                m.status, m.killed_by = run_tests(fast_tests, args.timeout, env)
                if m.status == "survived" and not args.fast_only:
                    m.status, m.killed_by = run_tests([], args.timeout, env)
            finally:
                (ROOT / m.path).write_bytes(original)
                shutil.rmtree(cache, ignore_errors=True)
            m.seconds = time.perf_counter() - start
            done.append(m)
            print(f"[{i}/{len(chosen)}] {m.status:8s} {m.label}  {m.killed_by}  ({m.seconds:.0f} s)", flush=True)
    except KeyboardInterrupt:
        print("interrupted: the mutated file was restored; results so far below", file=sys.stderr)
    killed = sum(m.status in ("killed", "timeout") for m in done)
    survivors = [m for m in done if m.status == "survived"]
    if done:
        print(f"\nkilled {killed} of {len(done)} ({100 * killed / len(done):.0f} %)")
    for m in survivors:
        print(f"SURVIVED {m.label}")
    if args.json:
        report = {"seed": args.seed, "total": len(mutants), "results": [asdict(m) for m in done]}
        args.json.write_text(json.dumps(report, indent=1))
    return 0 if not survivors else 1


if __name__ == "__main__":
    sys.exit(main())
