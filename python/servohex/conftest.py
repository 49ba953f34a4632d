"""Setup of the docstring examples, which pytest runs as tests
(``pytest --doctest-modules --pyargs servohex``, see scripts/test): each example runs in a
fresh temporary directory of its own, so that the files it writes never land in the
working directory."""

from pathlib import Path

import pytest

# running these modules is running the command line
collect_ignore = ["__main__.py", "cli/__main__.py"]


@pytest.fixture(autouse=True)
def _in_temporary_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
