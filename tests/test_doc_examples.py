"""The README's and the docs' examples, run as written (issue 24).

Every fenced block of ``README.md`` and of each ``docs/**/*.md`` (found when the tests are
collected, so pages added later are tested too) is one test, named ``FILE:LINE``:

* ```` ```python ```` blocks are executed, each file's in order in one namespace;
* ```` ```bash ```` / ```` ```sh ```` blocks are run line by line by bash, ``vrr ...`` as
  ``python3 -m vrr ...`` (this interpreter), a line ending in ``\\`` continued on the next;
  comment lines and ``make ...`` lines are not run;
* other fences (```` ```text ````, ```` ```console ````, ```` ```toml ````, none) are not run;
* a block whose preceding line is ``<!-- skip-test: reason -->`` is skipped with that reason;
* a block of any language whose preceding line is ``<!-- test-file: NAME -->`` is written to
  ``NAME`` in the file's folder (a spec or scene the next blocks use), not run.

Each file's blocks run in one temporary folder of their own, in the file's order, so a block
may use what an earlier one wrote (``vrr render ... -o road.exr``, then ``vrr simulate
road.exr``). The examples must therefore be small: a slow one gets the skip marker.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Fence languages run as Python, and as shell lines.
PYTHON_FENCES = ("python", "py", "python3")
SHELL_FENCES = ("bash", "sh", "shell")
#: One shell line may take this long (a small render is a few seconds; this catches a hang).
LINE_TIMEOUT_S = 300

_FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<ticks>`{3,}|~{3,})[ \t]*(?P<info>[^`\s]*)[^`]*$")
_SKIP = re.compile(r"^\s*<!--\s*skip-test\s*:\s*(?P<reason>.*?)\s*-->\s*$")
_FILE = re.compile(r"^\s*<!--\s*test-file\s*:\s*(?P<name>[\w./-]+?)\s*-->\s*$")


@dataclass(frozen=True)
class Block:
    """One fenced block of a Markdown file."""

    path: Path
    line: int  #: the opening fence's line number, from 1
    language: str
    code: str
    skip: str | None  #: the skip marker's reason, or None
    file: str | None = None  #: the test-file marker's file name, or None

    @property
    def name(self) -> str:
        return f"{self.path.relative_to(ROOT).as_posix()}:{self.line}"


def doc_files(root: Path = ROOT) -> list[Path]:
    """README.md and every Markdown page under docs/, sorted."""
    files = [root / "README.md"] if (root / "README.md").is_file() else []
    docs = root / "docs"
    if docs.is_dir():
        files += sorted(p for p in docs.rglob("*.md") if p.is_file())
    return files


def fenced_blocks(path: Path) -> list[Block]:
    """Every fenced block of ``path``, with its language and skip marker."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        opening = _FENCE.match(lines[i])
        if opening is None:
            i += 1
            continue
        ticks, indent = opening["ticks"], len(opening["indent"].expandtabs())
        body = []
        j = i + 1
        while j < len(lines):
            closing = re.match(r"^[ \t]*(`{3,}|~{3,})[ \t]*$", lines[j])
            if closing and closing.group(1)[0] == ticks[0] and len(closing.group(1)) >= len(ticks):
                break
            body.append(lines[j])
            j += 1
        previous = next((lines[k] for k in range(i - 1, -1, -1) if lines[k].strip()), "")
        marker, target = _SKIP.match(previous), _FILE.match(previous)
        code = textwrap.dedent("\n".join(line[indent:] if line[:indent].strip() == "" else line
                                         for line in body))
        blocks.append(Block(path, i + 1, opening["info"].lower(), code + "\n",
                            marker["reason"] if marker else None,
                            target["name"] if target else None))
        i = j + 1
    return blocks


def shell_commands(code: str) -> list[str]:
    """The lines of a shell block that are run (continuations joined; comments, make omitted)."""
    commands, pending = [], ""
    for raw in code.splitlines():
        line = pending + raw.strip()
        if line.endswith("\\"):
            pending = line[:-1].rstrip() + " "
            continue
        pending = ""
        if not line or line.startswith("#") or line == "make" or line.startswith("make "):
            continue
        commands.append(line)
    if pending.strip():
        commands.append(pending.strip())
    return commands


def _runnable() -> list[Block]:
    return [b for path in doc_files() for b in fenced_blocks(path)
            if b.language in PYTHON_FENCES + SHELL_FENCES or b.file is not None]


BLOCKS = _runnable()


class _FileState:
    """One file's temporary folder and Python namespace, shared by its blocks in order."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.namespace: dict = {"__name__": "__doc_example__"}


@pytest.fixture(scope="module")
def file_states(tmp_path_factory) -> dict[Path, _FileState]:
    states: dict[Path, _FileState] = {}

    def state(path: Path) -> _FileState:
        if path not in states:
            states[path] = _FileState(tmp_path_factory.mktemp(path.stem))
        return states[path]

    return state  # type: ignore[return-value]


def _shell_environment() -> dict[str, str]:
    env = dict(os.environ)
    # the examples' vrr is this checkout's, whatever is installed
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    env["VRR_DOC_PYTHON"] = sys.executable
    return env


def run_shell(command: str, folder: Path) -> subprocess.CompletedProcess:
    """``command`` run by bash in ``folder``, with ``vrr`` meaning this Python's ``-m vrr``."""
    script = 'vrr() { "$VRR_DOC_PYTHON" -m vrr "$@"; }\n' + command + "\n"
    return subprocess.run(["bash", "-c", script], cwd=folder, env=_shell_environment(),
                          capture_output=True, text=True, timeout=LINE_TIMEOUT_S, check=False)


@pytest.mark.parametrize("block", BLOCKS, ids=[b.name for b in BLOCKS])
def test_doc_example_runs(block: Block, file_states, monkeypatch) -> None:
    if block.skip is not None:
        pytest.skip(f"skip-test: {block.skip}")
    state = file_states(block.path)
    if block.file is not None:
        target = state.folder / block.file
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(block.code, encoding="utf-8")
        return
    if block.language in SHELL_FENCES:
        for command in shell_commands(block.code):
            done = run_shell(command, state.folder)
            assert done.returncode == 0, (
                f"{block.name}: `{command}` exited {done.returncode}\n"
                f"stdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}")
        return
    monkeypatch.chdir(state.folder)
    monkeypatch.syspath_prepend(str(ROOT))
    exec(compile(block.code, block.name, "exec"), state.namespace)  # noqa: S102


class TestExtraction:
    """The extractor itself, on a page written here (so the test of the tests can fail)."""

    PAGE = textwrap.dedent("""\
        # page

        ```python
        x = 1
        ```

        <!-- skip-test: too slow -->
        ```sh
        vrr render road -o road.exr
        ```

        * a list item:

          ```bash
          # a comment
          make demo
          vrr eye list \\
              --help
          ```

        ```text
        not run
        ```

        ````python
        y = x + 1  # ``` inside a four-tick fence
        ````

        <!-- test-file: spec/study.toml -->
        ```toml
        a = 1
        ```
        """)

    def test_blocks_languages_markers_and_lines(self, tmp_path):
        page = tmp_path / "page.md"
        page.write_text(self.PAGE, encoding="utf-8")
        blocks = fenced_blocks(page)
        assert [(b.line, b.language, b.skip, b.file) for b in blocks] == [
            (3, "python", None, None), (8, "sh", "too slow", None), (14, "bash", None, None),
            (21, "text", None, None), (25, "python", None, None), (30, "toml", None,
                                                                  "spec/study.toml")]
        assert blocks[0].code == "x = 1\n"
        assert blocks[2].code.startswith("# a comment\n")  # the list's indent removed
        assert shell_commands(blocks[2].code) == ["vrr eye list --help"]
        assert "```" in blocks[4].code

    def test_docs_pages_are_found_as_they_appear(self, tmp_path):
        (tmp_path / "README.md").write_text("r", encoding="utf-8")
        assert doc_files(tmp_path) == [tmp_path / "README.md"]
        (tmp_path / "docs" / "guide").mkdir(parents=True)
        (tmp_path / "docs" / "guide" / "a.md").write_text("a", encoding="utf-8")
        (tmp_path / "docs" / "index.md").write_text("i", encoding="utf-8")
        assert doc_files(tmp_path) == [tmp_path / "README.md", tmp_path / "docs/guide/a.md",
                                       tmp_path / "docs/index.md"]

    def test_a_failing_line_fails(self, tmp_path):
        assert run_shell("vrr eye show no-such-eye", tmp_path).returncode != 0
        assert run_shell("vrr eye list", tmp_path).returncode == 0
