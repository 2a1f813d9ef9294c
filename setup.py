"""Packaging that pyproject.toml cannot say alone: the examples ship inside the wheel.

The repository's top-level ``experiments/``, ``models/`` and ``docs/`` folders stay canonical (no copy in
git); they are mapped to the packages ``equiv_bench._examples.experiments`` and
``equiv_bench._examples.models`` (and ``.docs``), with every sub-folder, so ``pip install`` puts them in the
package and ``equiv-bench examples DIR`` writes them out (:mod:`equiv_bench.examples`). Everything
else is in pyproject.toml.
"""

from setuptools import find_namespace_packages, find_packages, setup

#: Package name -> repository folder it is built from.
EXAMPLES = {
    "equiv_bench._examples.experiments": "experiments",
    "equiv_bench._examples.models": "models",
    "equiv_bench._examples.docs": "docs",  # the messages and help cite docs/*.md
}
#: What an example folder may hold.
EXAMPLE_FILES = ["*.yaml", "*.yml", "*.xml", "*.py", "*.stl", "*.obj", "*.png", "*.md"]

example_packages = [
    name for package, folder in EXAMPLES.items() for name in [package, *(f"{package}.{sub}" for sub in find_namespace_packages(where=folder))]
]
setup(
    # The page templates are a data folder (no __init__.py), listed so setuptools does not warn that it is left out.
    packages=[*find_packages(include=["equiv_bench", "equiv_bench.*"]), "equiv_bench.output.templates", *example_packages],
    package_dir=EXAMPLES,
    package_data={name: EXAMPLE_FILES for name in example_packages} | {"equiv_bench.output.templates": ["*.html"]},
)
