"""Every code block of README.md and docs/ runs as written, or its page says why not.

The pages are read with Sybil. A ``python`` block runs in its page's namespace; a ``bash``
block runs command by command in one empty working folder that every page shares (as a user
following the pages in order): ``phantom-ctrl …`` and ``python -m …`` in this process
(their ``main``, as the installed command calls it), anything else in a shell. A ``yaml`` or
``c`` block whose first line names a file (``# my_robot.yaml``, ``/* net_demo.c */``) is
written to that file. HTML comments before a block, visible in the page's source:

- ``<!-- skip: next "reason" -->`` (Sybil's): the block is not run; the reason is the test's
  skip reason and is listed in the session's summary;
- ``<!-- test-with: --set KEY=VALUE … -->``: the block's phantom_ctrl commands run with
  these arguments appended (the short form of a long job, where the page says so).

A command already run in the shared folder is not run again (a later page that repeats a
step, such as the learn command that docs/export.md starts from, reuses its outputs).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import runpy
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from unittest import SkipTest

import pytest
from sybil import Document, Sybil
from sybil.evaluators.skip import Skipper
from sybil.parsers.markdown import PythonCodeBlockParser, SkipParser
from sybil.parsers.markdown.lexers import FencedCodeBlockLexer

import phantom_ctrl

ROOT = Path(__file__).resolve().parents[1]
# the order a newcomer reads them in; every page of docs/ is here (a test checks it)
PAGES = ["README.md", "docs/index.md", "docs/getting-started.md", "docs/learn_from_logs.md",
         "docs/export.md", "docs/replay.md", "docs/design.md", "docs/algorithms.md",
         "docs/phantom-model.md", "docs/benchmarks.md", *sorted(
             str(p.relative_to(ROOT)) for p in (ROOT / "docs" / "experiments").glob("*.md")),
         "docs/api/index.md", "docs/api/subpackages.md"]
TEST_WITH = re.compile(r"<!--\s*test-with:(?P<args>[^<>]*)-->\s*\Z")
FILE_LINE = re.compile(r"^(?:#|//|/\*)\s*(?P<name>[\w.-]+\.(?:yaml|c|h))\s*(?:\*/)?\s*$")
LANGUAGES = {"python", "bash", "yaml", "c", "xml", "text"}  # yaml, c: files; xml, text: shown


@dataclass(frozen=True)
class Shell:
    """A bash block: its commands and the arguments its page appends to them."""

    source: str
    extra: tuple[str, ...]


def _bash_blocks(document: Document):
    for region in FencedCodeBlockLexer("bash")(document):
        before = TEST_WITH.search(document.text[:region.start])
        extra = tuple(shlex.split(before.group("args"))) if before else ()
        region.parsed = Shell(str(region.lexemes["source"]), extra)
        region.evaluator = _run_shell
        yield region


def _file_blocks(document: Document):
    for region in FencedCodeBlockLexer(r"yaml|c")(document):
        source = str(region.lexemes["source"])
        match = FILE_LINE.match(source.splitlines()[0]) if source.strip() else None
        if match:
            region.parsed = (match.group("name"), source)
            region.evaluator = _write_file
            yield region


SYBIL = Sybil(parsers=[PythonCodeBlockParser(), _bash_blocks, _file_blocks, SkipParser()])


# ------------------------------------------------------------------------------ evaluators
@dataclass
class Folder:
    """The working folder every page shares, and the commands already run in it."""

    path: Path
    done: set[tuple[str, ...]] = field(default_factory=set)


FOLDER: list[Folder] = []  # set by the module's fixture, read by the evaluators


def _write_file(example) -> None:
    name, source = example.parsed
    (FOLDER[0].path / name).write_text(source)


def _commands(source: str):
    """The block's commands: continuation lines joined, comments dropped, ``&&`` split."""
    for line in source.replace("\\\n", " ").splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            yield from (part.strip() for part in line.split("&&"))


def _phantom_ctrl(argv: list[str]) -> tuple[str, list[str]] | None:
    """(module, args) of a command that runs phantom_ctrl's own code in this process."""
    if argv[0] == "phantom-ctrl":
        return "phantom_ctrl.commands", argv[1:]
    if argv[:2] == ["python", "-m"] and argv[2].split(".")[0] in ("phantom_ctrl",
                                                                  "identification"):
        return argv[2], argv[3:]
    return None


def _in_process(module: str, args: list[str]) -> int:
    """Run ``module`` as ``python -m`` does (``phantom-ctrl``: its entry point, main(argv))."""
    argv = sys.argv
    sys.argv = [module, *args]
    try:
        if module == "phantom_ctrl.commands":
            from phantom_ctrl.commands import main

            return main(args)
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        return 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 1
    finally:
        sys.argv = argv
    return 0


def _run_shell(example) -> None:
    shell: Shell = example.parsed
    folder = FOLDER[0]
    for command in _commands(shell.source):
        argv = shlex.split(command, comments=True)
        own = _phantom_ctrl(argv)
        if own is None:
            env = dict(os.environ, PYTHONPATH=os.pathsep.join(
                [str(Path(phantom_ctrl.__file__).parents[1]), os.environ.get("PYTHONPATH", "")]))
            run = subprocess.run(command, shell=True, cwd=folder.path, env=env, text=True,
                                 capture_output=True, timeout=300)
            status, printed = run.returncode, run.stdout + run.stderr
        else:
            key = tuple(argv) + shell.extra
            if key in folder.done:
                continue
            out = io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
                status = _in_process(own[0], [*own[1], *shell.extra])
            printed = out.getvalue()
            folder.done.add(key)
        assert status == 0, f"{command!r} exited with status {status}:\n{printed[-3000:]}"


# ---------------------------------------------------------------------------------- pages
def _documents() -> dict[str, Document]:
    return {page: SYBIL.parse(ROOT / page) for page in PAGES if (ROOT / page).is_file()}


DOCUMENTS = _documents()


def _blocks():
    """(page, line, example) of every block the pages run (the skip markers are not blocks)."""
    for page, document in DOCUMENTS.items():
        for example in document.examples():
            if isinstance(example.region.evaluator, Skipper):
                continue
            yield page, example.line, example


BLOCKS = {f"{page}:{line}": example for page, line, example in _blocks()}


@dataclass
class Outcome:
    """What running a block gave: None (ran), a skip reason, or the exception."""

    skipped: str | None = None
    error: BaseException | None = None


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """Runs a page's examples in order the first time one of its blocks is asked for."""
    FOLDER[:] = [Folder(tmp_path_factory.mktemp("docs"))]
    results: dict[str, Outcome] = {}
    done: set[str] = set()

    def outcome(key: str) -> Outcome:
        page = key.rpartition(":")[0]
        if page not in done:
            done.add(page)
            with _cwd(FOLDER[0].path):
                for example in DOCUMENTS[page].examples():
                    results[f"{page}:{example.line}"] = _evaluate(example)
        return results[key]

    yield outcome
    FOLDER.clear()


@contextlib.contextmanager
def _cwd(path: Path):
    before = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(before)


def _evaluate(example) -> Outcome:
    try:
        example.evaluate()
    except SkipTest as exc:
        return Outcome(skipped=str(exc))
    except Exception as exc:  # noqa: BLE001 - reported by the block's own test
        return Outcome(error=exc)
    return Outcome()


@pytest.mark.parametrize("key", list(BLOCKS))
def test_block(key, pages):
    result = pages(key)
    if result.skipped is not None:
        pytest.skip(f"{key}: not run: {result.skipped}")
    if result.error is not None:
        raise result.error


# ------------------------------------------------------------------------ the markers
def test_every_page_of_the_site_is_read():
    site = {str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md")}
    assert site | {"README.md"} == set(PAGES)


@pytest.mark.parametrize("page", PAGES)
def test_every_block_is_run_or_marked_with_a_reason(page):
    text = (ROOT / page).read_text()
    fences = re.findall(r"^[ \t]*```(\S*)", text, flags=re.M)[::2]  # opening fences
    assert set(fences) <= LANGUAGES, f"{page}: blocks of another language: {set(fences)}"
    n_run = sum(1 for lang in fences if lang in ("python", "bash"))
    assert sum(1 for k in BLOCKS if k.startswith(f"{page}:")
               and not isinstance(BLOCKS[k].parsed, tuple)) == n_run, page
    for marker in re.findall(r"^[ \t]*<!--\s*skip:(.*?)-->", text, flags=re.S | re.M):
        assert re.fullmatch(r'\s*next\s+"[^"]{10,}"\s*', marker), (
            f"{page}: a skip marker needs a reason in quotes: {marker!r}")


def test_the_shipped_sample_logs_are_what_their_command_writes(pages):
    """docs/learn_from_logs.md's ``phantom-ctrl sim --config sample_log --out sample_logs``
    (run by that page's test in the shared folder) writes the logs the package ships."""
    import numpy as np

    from phantom_ctrl.learn import read_joint_log
    from phantom_ctrl.resources import sample_log, sample_logs

    page = "docs/learn_from_logs.md"
    key = next(k for k, ex in BLOCKS.items() if k.startswith(page) and isinstance(
        ex.parsed, Shell) and "sample_log --out sample_logs" in ex.parsed.source)
    assert pages(key).error is None and pages(key).skipped is None
    assert sample_logs() == ["phantom_sample.csv", "phantom_sample_bag"]
    names = ("theta1", "theta2", "theta3")
    for name in sample_logs():
        shipped = read_joint_log(sample_log(name), names, "/joint_states")
        written = read_joint_log(FOLDER[0].path / "sample_logs" / name, names,
                                 "/joint_states")
        assert shipped.t.size == written.t.size == 2000
        np.testing.assert_allclose(written.t, shipped.t, rtol=0, atol=1e-9)
        for a, b in ((written.q, shipped.q), (written.tau_cmd, shipped.tau_cmd)):
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9)
    assert sum(f.stat().st_size for f in sample_log("phantom_sample_bag").iterdir()) \
        + sample_log("phantom_sample.csv").stat().st_size < 400_000  # [bytes]
