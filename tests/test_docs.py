"""Every documentation reference in the code points into docs/, and the API page is complete."""

import re
from pathlib import Path

import phantom_ctrl

DOCS = Path("docs")
SOURCES = [p for d in ("phantom_ctrl", "identification", "tests", "benchmarks")
           for p in sorted(Path(d).rglob("*.py")) if p.name != "test_docs.py"]
REF = re.compile(r"docs/([\w-]+\.md)((?:,? §[\d.]+)*)")
TITLED = re.compile(r'docs/([\w-]+\.md), "([^"]+)"')


def _headings(page):
    return [h.strip() for h in re.findall(r"^#+ (.+)$", (DOCS / page).read_text(), flags=re.M)]


def _references():
    for path in SOURCES:
        text = path.read_text()
        for m in REF.finditer(text):
            yield path, m.group(1), re.findall(r"§([\d.]+)", m.group(2))
        for m in TITLED.finditer(text):
            yield path, m.group(1), " ".join(m.group(2).split())


def test_references_name_a_page_and_a_section_that_exist():
    refs = list(_references())
    assert len(refs) >= 28  # the docstrings cite design, algorithms and the PHANToM model
    for path, page, where in refs:
        assert (DOCS / page).is_file(), f"{path}: docs/{page} does not exist"
        heads = _headings(page)
        if isinstance(where, str):  # a section cited by its title
            assert any(where.lower() in h.lower() for h in heads), f"{path}: {page} '{where}'"
        for sec in where if isinstance(where, list) else []:
            assert any(h.startswith(f"{sec}. ") or h.startswith(f"{sec} ") for h in heads), (
                f"{path}: docs/{page} has no section §{sec}")


def test_no_reference_points_outside_the_repository():
    for path in SOURCES:
        text = path.read_text()
        for bad in ("DESIGN §", "reference/phantom-model", "../shared"):
            assert bad not in text, f"{path} cites {bad!r}"
        assert not re.search(r"(?<!docs/)\b(algorithms|phantom-model|design)\.md", text), path


def test_api_reference_documents_every_public_top_level_name():
    page = (DOCS / "api" / "index.md").read_text()
    documented = set(re.findall(r"^::: ([\w.]+)$", page, flags=re.M))
    for name in phantom_ctrl.__all__:
        if name == "__version__":
            continue
        module = getattr(phantom_ctrl, name).__module__
        assert f"{module}.{name}" in documented, name


def test_every_experiment_page_shows_a_committed_figure():
    for page in sorted((DOCS / "experiments").glob("*.md")):
        if page.name == "index.md":
            continue
        images = re.findall(r"!\[[^\]]*\]\(\.\./img/([\w.-]+\.png)\)", page.read_text())
        assert images, page
        for image in images:
            assert (DOCS / "img" / image).stat().st_size > 1000, image
