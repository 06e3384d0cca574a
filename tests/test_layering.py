"""The package's stages import one way: a stage never imports a later one (module- and function-level).

hand_configs -> hands -> conventions -> session -> sim -> experts -> datasets -> policies -> eval / robots
-> bench -> cli; ``lerobot_get`` itself (``__init__``), ``paths``, ``files``, ``machine`` and ``jobs`` are below
everything, and ``errors`` below them too (every module raises the package's errors); eval and robots are one level,
and neither imports the other.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "lerobot_get"
# (level, stage): a module may import its own stage or any stage of a lower level.
STAGES = {"": 0, "paths": 0, "errors": -1, "files": 0, "machine": 0, "jobs": 0, "hands": 1, "conventions": 2,
          "session": 3, "sim": 4, "experts": 5, "datasets": 6, "policies": 7, "eval": 8, "robots": 8, "bench": 9,
          "cli": 10}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _imports(module: str, path: Path) -> set[str]:
    """Every lerobot_get module ``module`` imports, anywhere in the file."""
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against this module's package
                package = module.split(".")
                package = package if is_package else package[:-1]
                package = package[: len(package) - (node.level - 1)]
                base = ".".join(package + ([base] if base else []))
            found.add(base)
            # ``from pkg import name``: name may itself be a module
            found.update(f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in MODULES)
    return {m for m in found if m == "lerobot_get" or m.startswith("lerobot_get.")}


IMPORTS = {module: _imports(module, path) for module, path in MODULES.items()}


def _edges(importer_stage: str, imported_stage: str) -> list[str]:
    return sorted(f"{m} imports {i}" for m, imported in IMPORTS.items() if _stage(m) == importer_stage
                  for i in imported if _stage(i) == imported_stage)


def test_every_module_belongs_to_a_stage():
    unknown = sorted(m for m in MODULES if _stage(m) not in STAGES)
    assert not unknown, f"modules outside every stage (add them to STAGES in tests/test_layering.py): {unknown}"
    assert {"lerobot_get.conventions", "lerobot_get.session", "lerobot_get.sim.task",
            "lerobot_get.policies.get.processor_get", "lerobot_get.robots.leap_hand"} <= set(MODULES)


def test_no_stage_imports_a_later_one():
    bad = []
    for module, imported in IMPORTS.items():
        here = _stage(module)
        for target in imported:
            there = _stage(target)
            if there not in STAGES:
                bad.append(f"{module} imports {target}, which is no module of a known stage")
            elif STAGES[there] > STAGES[here] or (STAGES[there] == STAGES[here] and there != here):
                bad.append(f"{module} ({here or 'lerobot_get'}) imports {target} ({there})")
    assert not bad, "imports against the pipeline order:\n" + "\n".join(sorted(bad))


def test_benchmarks_live_in_one_stage_that_only_the_cli_imports():
    misplaced = sorted(m for m in MODULES if "bench" in m.split(".")[-1] and _stage(m) not in ("bench", "cli"))
    assert not misplaced, f"benchmarks outside lerobot_get.bench: {misplaced}"
    importers = {_stage(m) for m, imported in IMPORTS.items() for i in imported if _stage(i) == "bench"}
    assert importers <= {"bench", "cli"}, importers


def test_the_policy_does_not_import_the_simulator_nor_the_robot_the_policy():
    assert _edges("policies", "sim") == []
    assert _edges("robots", "policies") == []
    assert _edges("eval", "robots") == [] and _edges("robots", "eval") == []
    assert _edges("datasets", "policies") == []


@pytest.mark.parametrize("module", ["lerobot_get.conventions", "lerobot_get.session"])
def test_conventions_and_session_need_only_numpy_and_hands(module):
    third_party = set()
    for node in ast.walk(ast.parse(MODULES[module].read_text())):
        if isinstance(node, ast.Import):
            third_party.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            third_party.add(node.module.split(".")[0])
    assert third_party <= {"__future__", "numpy", "lerobot_get"}, third_party
    assert {_stage(m) for m in IMPORTS[module]} <= {"errors", "hands", "conventions"}  # errors: below every stage


def test_importing_them_loads_no_simulator_torch_or_lerobot():
    code = ("import sys, lerobot_get.conventions, lerobot_get.session; "
            "print(sorted(m for m in ('mujoco', 'gymnasium', 'torch', 'lerobot') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_demo_schema_and_the_envs_are_the_conventions_features():
    from lerobot_get.conventions import ACTION, ACTION_SHAPE, ENV_KEYS, OBSERVATION_FEATURES
    from lerobot_get.datasets.schema import FEATURES

    assert {k: f["shape"] for k, f in FEATURES.items()} == {**OBSERVATION_FEATURES, ACTION: ACTION_SHAPE}
    assert list(FEATURES) == [*OBSERVATION_FEATURES, ACTION]
    assert sorted(ENV_KEYS.values()) == sorted(OBSERVATION_FEATURES)


def test_importing_the_policy_loads_no_simulator():
    """GETPolicy needs no MuJoCo (LeRobot's own policy base imports gymnasium, so that one may be there)."""
    code = ("import sys, lerobot_get.policies.get; "
            "print(sorted(m for m in sys.modules if m == 'mujoco' or m.startswith('lerobot_get.sim')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
