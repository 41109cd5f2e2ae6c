"""What the README, results/README.md, examples/README.md and docs/ name exists: every `results/...`
path, every agent a `--agent` command names (loaded with the benchmark's own loader, nothing run),
every relative link and its anchor. And results/ keeps agents and records apart: a `joint-*` folder
is a loadable agent unless it lives under results/final-model-records/.
"""

from __future__ import annotations

import itertools
import re
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted([ROOT / "README.md", *(ROOT / "results").rglob("README.md"), ROOT / "examples" / "README.md",
                *(ROOT / "docs").rglob("*.md")])
RECORDS = ROOT / "results" / "final-model-records"

# a results/ path as the pages write it; braces ({0,1}) and globs (*) are expanded below
RESULTS_PATH = re.compile(r"(?<![\w/.-])results/[\w./*{},-]*")
# placeholders a page uses to describe a family of folders (NAME-seedK, <name>, STUDY/...)
PLACEHOLDER = re.compile(r"seedK|<|NAME|STUDY|\.\.\.|\[")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.S | re.M)


def rel(page: Path) -> str:
    return str(page.relative_to(ROOT))


def expand_braces(text: str) -> list[str]:
    """`a{0,1}b` -> [`a0b`, `a1b`], as the shell expands it."""
    parts = re.split(r"\{([^{}]*)\}", text)
    choices = [[p] if i % 2 == 0 else p.split(",") for i, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*choices)]


def named_paths(text: str) -> list[str]:
    """Every concrete results/ path in ``text`` (globs kept), placeholders left out."""
    out = []
    for match in RESULTS_PATH.finditer(text):
        path = match.group(0).rstrip(".,")
        if PLACEHOLDER.search(text[match.start():match.end() + 1]) or path in ("results/", "results"):
            continue
        out.extend(expand_braces(path))
    return out


def agent_args(text: str) -> list[str]:
    """The results/ folders that a `--agent` option names (up to the next option or line end)."""
    found = []
    for match in re.finditer(r"--agent((?:[ \t]+(?:\\\n[ \t]*)?(?!-)[^\s`'\"]+)+)", text):
        for word in match.group(1).replace("\\\n", " ").split():
            if word.startswith("results/") and not PLACEHOLDER.search(word):
                found.extend(expand_braces(word))
    return found


def resolve(path: str) -> list[Path]:
    if "*" in path:
        return sorted(ROOT.glob(path))
    return [ROOT / path] if (ROOT / path).exists() else []


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"<[^>]+>", "", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


@cache
def anchors(page: Path) -> set[str]:
    text = FENCE.sub("", page.read_text())
    seen: dict[str, int] = {}
    out = set(re.findall(r'<a id="([^"]+)"', text))
    for heading in re.findall(r"^#{1,6} (.+)$", text, re.M):
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f"{base}-{n}")
    return out


def test_the_pages_are_found():
    names = {rel(p) for p in PAGES}
    assert {"README.md", "results/README.md", "docs/README.md"} <= names


def test_docs_index_lists_every_page():
    index = ROOT / "docs" / "README.md"
    linked = {(index.parent / target.split("#")[0]).resolve() for target in LINK.findall(index.read_text())}
    pages = [p for p in PAGES if p.is_relative_to(ROOT / "docs") and p != index]
    assert [rel(p) for p in pages if p.resolve() not in linked] == []


@pytest.mark.parametrize("page", PAGES, ids=rel)
def test_every_results_path_exists(page):
    missing = [p for p in named_paths(page.read_text()) if not resolve(p)]
    assert missing == [], f"{rel(page)} names results/ paths that are not in the repository"


@pytest.mark.parametrize("page", PAGES, ids=rel)
def test_every_relative_link_resolves(page):
    broken = []
    for target in LINK.findall(FENCE.sub("", page.read_text())):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        dest = (page.parent / file).resolve() if file else page
        if not dest.exists():
            broken.append(target)
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(target)
    assert broken == [], f"{rel(page)}: links that resolve to nothing"


def agents_named(records: bool = False) -> list[str]:
    """The folders `--agent` commands name: the agents, or (``records``) those under the records."""
    paths = {str(p.relative_to(ROOT)) for page in PAGES for arg in agent_args(page.read_text())
             for p in resolve(arg)}
    return sorted(p for p in paths if (ROOT / p).parent.resolve() == RECORDS.resolve()) if records \
        else sorted(p for p in paths if (ROOT / p).parent.resolve() != RECORDS.resolve())


def test_records_are_named_only_by_the_command_a_report_was_generated_with():
    """A record keeps the rows of a model that is not committed: no page asks the reader to run it;
    only a generated report's first line (the command as it ran, after a retraining) names it."""
    assert agents_named(records=True), "the seed study's report names the final models it ran"
    for page in PAGES:
        for line in page.read_text().splitlines():
            named = [a for a in agent_args(line) if a.startswith("results/final-model-records/")]
            assert not named or line.startswith("Generated by `pma-gym benchmark`"), (rel(page), line[:120])


def test_the_readme_names_a_committed_agent():
    assert any(a.startswith("results/") for a in agent_args((ROOT / "README.md").read_text()))


@cache
def load(folder: str):
    from train.agent import AgentPolicy

    return AgentPolicy(ROOT / folder)


@pytest.mark.parametrize("folder", agents_named())
def test_every_agent_a_command_names_loads(folder):
    """Loaded the way `pma-gym benchmark --agent` loads it (model, statistics, rule), not run."""
    pytest.importorskip("stable_baselines3")
    policy = load(folder)
    assert policy.model.observation_space.shape[0] > 0


def test_folders_named_like_agents_are_agents():
    """A `joint-*` folder is loadable (its files checked by the loader, without torch), or a record."""
    from train.agent import agent_files

    folders = sorted(p for p in (ROOT / "results").glob("*/joint-*") if p.is_dir())
    assert len(folders) > 20
    for folder in folders:
        if folder.parent == RECORDS:
            assert not any((folder / m).exists() for m in ("model.zip", "best_model.zip")), \
                f"{folder.name} holds a model: it belongs with the agents, not the records"
            with pytest.raises(FileNotFoundError, match="holds no best_model.zip or model.zip"):
                agent_files(folder)
        else:
            model, _ = agent_files(folder)
            assert model.is_file()
