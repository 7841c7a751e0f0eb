"""The pure core never imports the web layer."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "app"
FORBIDDEN = {
    "fastapi",
    "pydantic",
    "pydantic_settings",
    "jinja2",
    "plotly",
    "starlette",
    "uvicorn",
    "sqlalchemy",
    "app.web",
    "app.store",
}
CORE = ["physics", "measure", "calibrate", "diagnose"]


def imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import
                base = ".".join(path.relative_to(ROOT.parent).with_suffix("").parts[: -node.level])
                yield f"{base}.{node.module}" if node.module else base
            elif node.module:
                yield node.module


@pytest.mark.parametrize("package", CORE)
def test_core_imports_no_web_library(package):
    files = sorted((ROOT / package).rglob("*.py"))
    if package == "physics":
        assert files, "app/physics has no modules"
    for path in files:
        for name in imports(path):
            top = {name.split(".")[0], ".".join(name.split(".")[:2])}
            assert not (top & FORBIDDEN), f"{path.relative_to(ROOT.parent)} imports {name}"
