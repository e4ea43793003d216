"""The installed package must carry every config group and asset that the source tree has."""

import fnmatch
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # the standard library's from Python 3.11; the package allows 3.10

ROOT = Path(__file__).resolve().parents[1]


def _package_of(folder: Path) -> str:
    """The import name setuptools gives a data folder: conf/ ships as esparkour.conf."""
    if folder.is_relative_to(ROOT / "conf"):
        return ".".join(("esparkour", "conf") + folder.relative_to(ROOT / "conf").parts)
    return ".".join(folder.relative_to(ROOT).parts)


def test_every_config_and_asset_file_ships_in_a_listed_package():
    """A folder left out of `packages` makes setuptools warn at install, and its future versions drop the files."""
    table = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages, data = set(table["packages"]), table["package-data"]
    files = [*(ROOT / "conf").rglob("*.yaml"), *(ROOT / "esparkour").rglob("*.xml")]
    assert files
    for path in files:
        package = _package_of(path.parent)
        assert package in packages, f"pyproject.toml [tool.setuptools] packages misses {package} ({path.name})"
        globs = data.get(package, []) + data.get("*", [])
        assert any(fnmatch.fnmatch(path.name, g) for g in globs), f"no package-data glob of {package} takes {path.name}"
    parents = {p.rsplit(".", 1)[0] for p in packages if "." in p}
    assert parents <= packages, f"packages lists children of unlisted {sorted(parents - packages)}"


def _lock() -> dict[str, str]:
    rows = [
        line.split("==")
        for line in (ROOT / "requirements.lock").read_text().splitlines()
        if line and not line.startswith("#")
    ]
    return {name.lower(): version for name, version in rows}


def test_the_lock_file_pins_every_package_that_moves_results_as_pyproject_does():
    """The README's commands install from requirements.lock; a pin there that differs from pyproject.toml's, or a
    package that moves results left unpinned, would make a fresh install measure other figures than the model cards."""
    from esparkour.versions import PINNED

    lock = _lock()
    assert "torch" in lock and lock["torch"].startswith("2.13.0"), "the CPU build on local disk"
    for spec in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]:
        if "==" in spec:
            name, version = spec.split("==")
            assert lock[name.strip().lower()].split("+")[0] == version.strip(), (
                f"{name}: pyproject {version}, lock {lock[name.lower()]}"
            )
    assert all(name in lock for name in PINNED), [name for name in PINNED if name not in lock]


def test_versions_name_every_package_that_moves_results_as_installed():
    from importlib import metadata

    from esparkour.versions import PINNED, versions

    found = versions()
    assert {name: found[name] for name in PINNED} == {name: metadata.version(name) for name in PINNED}
    assert found["esparkour"] == metadata.version("esparkour")


def test_ci_runs_exactly_the_readmes_test_command_and_both_commands_install_from_the_lock():
    block = (ROOT / "README.md").read_text().split("```bash\n", 1)[1].split("```", 1)[0]
    commands = [line for line in block.splitlines() if line and not line.startswith("#")]
    assert len(commands) == 2 and all("pip install -q -r requirements.lock" in c for c in commands)
    assert commands[1] in (ROOT / ".ci" / "run").read_text()
