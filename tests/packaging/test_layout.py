"""The installed layout: every package of the tree ships, agents install as
``tracked_env.agents`` (no bare top-level ``agents``), and the layers import only
downwards (physics and terrain -> design -> envs -> agents)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

REPO = Path(__file__).resolve().parents[2]


def _setuptools() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_folder_is_listed_for_the_wheel():
    listed = set(_setuptools()["packages"])
    on_disk = {
        ".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "tracked_env").rglob("__init__.py")
    }
    on_disk |= {
        ".".join(("tracked_env",) + p.parent.relative_to(REPO).parts)
        for p in (REPO / "agents").rglob("__init__.py")
    }
    assert listed == on_disk


def test_agents_install_under_the_project_name():
    setuptools = _setuptools()
    assert setuptools["package-dir"] == {"tracked_env.agents": "agents"}
    assert not any(p == "agents" or p.startswith("agents.") for p in setuptools["packages"])


# layer -> the imports its modules must never make (a prefix match on the module name)
BANNED = {
    "tracked_env/physics": (
        "gymnasium",
        "matplotlib",
        "torch",
        "stable_baselines3",
        "tracked_env.envs",
        "tracked_env.design",
        "tracked_env.baselines",
        "tracked_env.agents",
    ),
    "tracked_env/terrain": (
        "gymnasium",
        "matplotlib",
        "torch",
        "stable_baselines3",
        "tracked_env.envs",
        "tracked_env.design",
        "tracked_env.baselines",
        "tracked_env.agents",
    ),
    "tracked_env/design": (
        "gymnasium",
        "torch",
        "stable_baselines3",
        "tracked_env.envs",
        "tracked_env.baselines",
        "tracked_env.agents",
    ),
    "tracked_env/envs": ("torch", "stable_baselines3", "tracked_env.agents"),
    "tracked_env/commands": ("torch", "stable_baselines3", "tracked_env.agents"),
}


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
    return names


@pytest.mark.parametrize("layer", sorted(BANNED))
def test_a_layer_imports_only_downwards(layer):
    for path in sorted((REPO / layer).rglob("*.py")):
        for name in _imports(path):
            assert not any(name == b or name.startswith(b + ".") for b in BANNED[layer]), (
                f"{path.relative_to(REPO)} imports {name}"
            )


def test_the_core_cli_never_imports_the_agents():
    code = (
        "import sys\nimport tracked_env\nfrom tracked_env import cli\n"
        "cli.build_parser('predict')\nprint('\\n'.join(sys.modules))"
    )
    loaded = set(
        subprocess.run(
            [sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=REPO
        ).stdout.split()
    )
    # only the light command modules are imported, for their one-line help
    assert {m for m in loaded if m.startswith("tracked_env.agents")} <= {
        "tracked_env.agents",
        "tracked_env.agents.commands",
        "tracked_env.agents.commands.train",
        "tracked_env.agents.commands.evaluate",
        "tracked_env.agents.commands.tune",
        "tracked_env.agents.commands.study",
    }
    assert "torch" not in loaded and "stable_baselines3" not in loaded
