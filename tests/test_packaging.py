"""The package as it ships: the PEP 561 marker, the licence, and the citation metadata (CFF 1.2.0).

The checks on ``CITATION.cff`` hold the parts of the CFF 1.2.0 schema that the file uses (required keys, the
keys each object may have, the enumerations), so a typo fails here as it would in ``cffconvert --validate``.
"""

import json
import re
from importlib import metadata, resources
from pathlib import Path

import pytest

import rmdijkstra

ROOT = Path(__file__).resolve().parents[1]
LICENSE = ROOT / "LICENSE"
CITATION = ROOT / "CITATION.cff"
PYPROJECT = ROOT / "pyproject.toml"
README = ROOT / "README.md"
CI = ROOT / ".ci" / "run"
# CI lays shared/ beside the clone, as it is beside every worktree; the paper's source is there.
PAPER = ROOT.parent / "shared" / "paper" / "rm-dijkstra.tex"

in_checkout = pytest.mark.skipif(not CITATION.exists(), reason="the checkout's files are not beside the tests")

# From the CFF 1.2.0 schema (https://citation-file-format.github.io/1.2.0/schema.json).
CFF_REQUIRED = {"authors", "cff-version", "message", "title"}
CFF_KEYS = CFF_REQUIRED | {
    "abstract", "commit", "contact", "date-released", "doi", "identifiers", "keywords", "license", "license-url",
    "preferred-citation", "references", "repository", "repository-artifact", "repository-code", "type", "url",
    "version",
}  # fmt: skip
PERSON_KEYS = {
    "address", "affiliation", "alias", "city", "country", "email", "family-names", "fax", "given-names",
    "name-particle", "name-suffix", "orcid", "post-code", "region", "tel", "website",
}  # fmt: skip
ENTITY_KEYS = {
    "address", "alias", "city", "country", "date-end", "date-start", "email", "fax", "location", "name", "orcid",
    "post-code", "region", "tel", "website",
}  # fmt: skip
REFERENCE_REQUIRED = {"authors", "title", "type"}
REFERENCE_TYPES = {
    "art", "article", "audiovisual", "bill", "blog", "book", "catalogue", "conference-paper", "conference", "data",
    "database", "dictionary", "edited-work", "encyclopedia", "film-broadcast", "generic", "government-document",
    "grant", "hearing", "historical-work", "legal-case", "legal-rule", "magazine-article", "manual", "map",
    "multimedia", "music", "newspaper-article", "pamphlet", "patent", "personal-communication", "proceedings",
    "report", "serial", "slides", "software-code", "software-container", "software-executable",
    "software-virtual-machine", "software", "sound-recording", "standard", "statute", "thesis", "unpublished",
    "video", "website",
}  # fmt: skip
EMAIL = re.compile(r"^[\S]+@[\S]+\.[\S]{2,}$")


def _pyproject() -> dict:
    tomllib = pytest.importorskip("tomllib", reason="tomllib is in the standard library from python 3.11")
    return tomllib.loads(PYPROJECT.read_text(encoding="utf-8"))


def _citation() -> dict:
    # PyYAML comes with dask (the dask extra); the stdlib-only check below runs without it.
    yaml = pytest.importorskip("yaml", reason="needs PyYAML (it comes with pip install 'rmdijkstra[dask]')")
    return yaml.safe_load(CITATION.read_text(encoding="utf-8"))


def test_py_typed_marker_is_beside_the_imported_package():
    marker = resources.files("rmdijkstra") / "py.typed"
    assert marker.is_file()
    assert marker.read_text() == ""  # PEP 561: empty for an inline-typed package ("partial\n" is for stub packages)


@in_checkout
def test_package_data_declares_py_typed():
    assert "py.typed" in _pyproject()["tool"]["setuptools"]["package-data"]["rmdijkstra"]


def test_the_installed_distribution_ships_py_typed_and_the_licence():
    dist = metadata.distribution("rmdijkstra")
    direct_url = json.loads(dist.read_text("direct_url.json") or "{}")
    if direct_url.get("dir_info", {}).get("editable"):
        pytest.skip("an editable install lists no package files; CI's pip install . does")
    if Path(dist.locate_file("rmdijkstra/__init__.py")).resolve() != Path(rmdijkstra.__file__).resolve():
        pytest.skip("the imported rmdijkstra is not the installed distribution's (PYTHONPATH)")
    files = {file.as_posix() for file in dist.files or ()}
    assert "rmdijkstra/py.typed" in files
    licences = [file for file in files if ".dist-info/" in file and file.endswith("/LICENSE")]
    assert len(licences) == 1, sorted(files - {f for f in files if f.startswith("rmdijkstra/")})
    assert dist.metadata.get_all("License-File") == ["LICENSE"]
    assert dist.metadata["License"] == "MIT"
    if LICENSE.exists():
        assert Path(dist.locate_file(licences[0])).read_text(encoding="utf-8") == LICENSE.read_text(encoding="utf-8")


@in_checkout
def test_licence_is_the_mit_text_that_pyproject_names():
    text = LICENSE.read_text(encoding="utf-8")
    assert _pyproject()["project"]["license"] == {"text": "MIT"}
    assert text.splitlines()[:3] == ["MIT License", "", "Copyright (c) 2026 the rmdijkstra developers"]
    for clause in (
        "Permission is hereby granted, free of charge, to any person obtaining a copy",
        "The above copyright notice and this permission notice shall be included in all",
        'THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR',
    ):
        assert clause in text.splitlines()


@in_checkout
def test_citation_top_level_keys_without_a_yaml_parser():
    text = CITATION.read_text(encoding="utf-8")
    keys = re.findall(r"^([A-Za-z-]+):", text, flags=re.M)
    assert len(keys) == len(set(keys)), keys
    assert CFF_REQUIRED <= set(keys) <= CFF_KEYS, set(keys) ^ CFF_KEYS
    assert re.search(r"^cff-version: 1\.2\.0$", text, flags=re.M)


def _check_authors(authors) -> None:
    assert isinstance(authors, list) and authors
    for author in authors:
        allowed = ENTITY_KEYS if "name" in author else PERSON_KEYS
        assert set(author) <= allowed, set(author) - allowed
        assert all(isinstance(value, str) and value for value in author.values()), author
        if "email" in author:
            assert EMAIL.match(author["email"]), author["email"]


@in_checkout
def test_citation_holds_the_cff_1_2_0_schema():
    cff = _citation()
    assert CFF_REQUIRED <= set(cff) <= CFF_KEYS
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software"
    _check_authors(cff["authors"])
    reference = cff["preferred-citation"]
    assert REFERENCE_REQUIRED <= set(reference)
    assert reference["type"] in REFERENCE_TYPES
    _check_authors(reference["authors"])


@in_checkout
def test_citation_names_the_package_as_pyproject_does():
    cff, project = _citation(), _pyproject()["project"]
    assert (cff["title"], cff["version"], cff["license"]) == (project["name"], project["version"], "MIT")
    assert cff["keywords"] == project["keywords"]


@in_checkout
@pytest.mark.skipif(not PAPER.exists(), reason="the paper's source (shared/paper) is not beside the checkout")
def test_preferred_citation_is_the_paper_as_its_source_names_it():
    tex = PAPER.read_text(encoding="utf-8")
    title = re.search(r"\\title\{(.*)\}", tex).group(1)
    byline = re.search(r"\\author\{(.*?)\\thanks", tex, flags=re.S).group(1)
    names = [name.strip() for name in re.sub(r"~|\\IEEEmembership\{\}", " ", byline).split(",")]
    emails = re.findall(r"\(email: (\S+?)\)", tex)
    reference = _citation()["preferred-citation"]
    assert reference["title"] == title
    cited = [f"{author['given-names']} {author['family-names']}" for author in reference["authors"]]
    assert cited == names == ["Yu Zhang", "Xiao-Song Yang"]
    assert [author["email"] for author in reference["authors"]] == emails


@in_checkout
@pytest.mark.skipif(not CI.exists(), reason="the checkout's .ci/run is not beside the tests")
def test_ci_runs_the_checks_that_the_readme_tells_contributors_to_run():
    section = README.read_text(encoding="utf-8").split("\n## Contributing\n", 1)[1].split("\n## ", 1)[0]
    commands = [
        line.split("  #")[0].strip()
        for block in re.findall(r"```bash\n(.*?)```", section, flags=re.S)
        for line in block.splitlines()
        if line.startswith(("ruff ", "mypy "))
    ]
    assert commands == [
        "ruff check src tests benchmarks",
        "ruff format --check src tests benchmarks",
        "mypy src/rmdijkstra",
    ]
    ci = CI.read_text(encoding="utf-8").splitlines()
    assert all(command in ci for command in commands)
    tests = [i for i, line in enumerate(ci) if re.search(r"\bpytest\b", line) and not line.startswith("#")]
    assert tests and ci.index(commands[-1]) < tests[0]  # the checks fail in a minute, before the suite's ten
    lint = _pyproject()["project"]["optional-dependencies"]["lint"]
    assert [requirement.split(">=")[0] for requirement in lint] == ["ruff", "mypy"]  # lower bounds only
    assert any('pip install ".[lint' in line for line in ci)  # CI installs them itself
