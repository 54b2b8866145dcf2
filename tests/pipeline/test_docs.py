"""The documentation builds with Sphinx, nitpicky and warnings as errors, and the README's links resolve."""
import os
import re
import runpy
import subprocess
import sys

import pytest

pytestmark = pytest.mark.pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DOCS = os.path.join(ROOT, "docs")
README = os.path.join(ROOT, "README.md")
#: the topic pages of docs/ (index.md's toctree)
PAGES = ("index", "numerics", "step-solvers", "validation", "convergence", "well_posedness", "performance",
         "pipeline", "study", "robustness", "layout", "measurements", "api")
#: modules whose API pages must exist, and an object each page must document
API_OBJECTS = {
    "solver.alg.problem": "solver.alg.problem.ViscoplasticProblem.solve",
    "solver.alg.settings": "solver.alg.settings.AlgorithmSettings",
    "solver.collapse.simulation": "solver.collapse.simulation.CollapseSimulation",
    "solver.io.archive": "solver.io.archive.open_result",
    "solver.physics.constitutive": "solver.physics.constitutive.yield_limit",
    "solver.verification.cavity": "solver.verification.cavity.alg_profile",
    "study.claims": "study.claims.Claim",
}


@pytest.fixture(scope="module")
def html(tmp_path_factory):
    """The HTML build of docs/ in a fresh folder (about 25 s)."""
    out = tmp_path_factory.mktemp("docs")
    done = subprocess.run([sys.executable, "-m", "sphinx", "-E", "-W", "-n", "--keep-going", "-b", "html",
                           "-d", str(out / "doctrees"), DOCS, str(out / "html")],
                          capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    assert "WARNING" not in done.stderr and "ERROR" not in done.stderr, done.stderr[-4000:]
    return out / "html"


def test_the_docs_build_nitpicky_without_warnings_and_have_every_page(html):
    for page in PAGES:
        assert (html / f"{page}.html").is_file(), page
    # the step solvers' figure and the gallery are copied
    assert (html / "_images" / "step-solvers.png").is_file()


def test_the_api_reference_documents_every_module(html):
    for module, name in API_OBJECTS.items():
        page = html / "_api" / f"{module}.html"
        assert page.is_file(), module
        assert f'id="{name}"' in page.read_text(encoding="utf-8"), name
    modules = {path.stem for path in (html / "_api").glob("*.html")}
    expected = {os.path.relpath(path, ROOT)[:-3].replace(os.sep, ".").removesuffix(".__init__")
                for package in ("solver", "study") for path in _python_files(os.path.join(ROOT, package))}
    assert expected - {"solver.__main__"} <= modules


def test_a_page_links_to_the_api(html):
    """The model-in-the-code table's cross-references resolved to the API pages."""
    numerics = (html / "numerics.html").read_text(encoding="utf-8")
    assert 'href="_api/solver.physics.constitutive.html#solver.physics.constitutive.yield_limit"' in numerics


def _python_files(folder):
    for directory, _, files in os.walk(folder):
        yield from (os.path.join(directory, name) for name in files if name.endswith(".py"))


def test_only_external_packages_references_are_ignored():
    """nitpick_ignore_regex matches numpy's and DOLFINx's names, never the project's."""
    patterns = runpy.run_path(os.path.join(DOCS, "conf.py"))["nitpick_ignore_regex"]

    def ignored(kind, target):
        return any(re.fullmatch(k, kind) and re.fullmatch(t, target) for k, t in patterns)

    for target in ("numpy.ndarray", "np.ndarray", "dolfinx.fem.Function", "ufl.Form", "petsc4py.PETSc.Mat",
                   "mpi4py.MPI.Comm", "typing.Optional"):
        assert ignored("py:class", target), target
    for target in ("solver.alg.problem.ViscoplasticProblem", "solver.nothing", "study.claims.Nothing", "Scenario",
                   "numpyish.Thing"):
        assert not ignored("py:class", target), target


def slug(heading):
    """GitHub's anchor of a Markdown heading (MyST's myst_heading_anchors makes the same)."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def headings(path):
    text = re.sub(r"```.*?```", "", open(path, encoding="utf-8").read(), flags=re.S)
    return {slug(match.group(1)) for match in re.finditer(r"^#{1,6} (.*)$", text, re.M)}


def broken_links(page):
    """The relative links of a Markdown file whose file or heading does not exist."""
    broken = []
    for target in re.findall(r"\]\(([^)\s]+)\)", open(page, encoding="utf-8").read()):
        if re.match(r"[a-z]+:", target):
            continue
        name, _, anchor = target.partition("#")
        path = os.path.normpath(os.path.join(os.path.dirname(page), name)) if name else page
        if not os.path.isfile(path) or (anchor and path.endswith(".md") and anchor not in headings(path)):
            broken.append(target)
    return broken


def test_the_readme_is_short_and_its_links_resolve():
    text = open(README, encoding="utf-8").read()
    assert len(text.splitlines()) <= 300
    links = re.findall(r"\]\((docs/[^)\s]+)\)", text)
    assert len(links) >= 10 and {"docs/index.md", "docs/measurements.md"} <= {link.split("#")[0] for link in links}
    assert broken_links(README) == []


def test_the_docs_pages_links_resolve_on_github_too():
    """Links between the pages, with their anchors as GitHub spells them (Sphinx accepts other spellings)."""
    for name in os.listdir(DOCS):
        if name.endswith(".md"):
            assert broken_links(os.path.join(DOCS, name)) == [], name


def test_the_readme_names_only_paths_and_modules_that_exist():
    sys.path.insert(0, os.path.join(DOCS, "_ext"))
    try:
        import module_paths
    finally:
        sys.path.remove(os.path.join(DOCS, "_ext"))
    assert module_paths.missing("solver/alg/nothing.py, tests/nothing/ and solver.alg.nothing.Thing") == [
        (0, "solver/alg/nothing.py"), (23, "tests/nothing/"), (42, "solver.alg.nothing.Thing")]
    assert module_paths.missing(open(README, encoding="utf-8").read()) == []
