#!/usr/bin/env python
"""Check that the project's text cites only what the repository holds, and reads as a reference.

    python scripts/check_docs.py [--root DIR] [--json]

Three checks, each finding printed as ``file:line: what``; the exit status is 1 when there is any:

* **paths**: in README.md and docs/*.md, every backticked path whose first part is a top-level entry of
  the repository (``flexland_env/...``, ``scripts/...``, ``docs/...``) or that names a Markdown file, and
  every Markdown link or image target, exists (relative to the repository, or for links to the page's
  own folder). ``*`` in a path is a glob; ``path::test`` and ``path:line`` are cut at the colon. Paths
  starting with ``../`` (data kept outside the repository) and URLs are not checked.
* **modules**: in README.md and docs/*.md, every backticked dotted name starting with ``flexland_env.``
  or ``agents.`` resolves to a module file, and its first name after the module is defined there
  (``def``, ``class`` or an assignment at the start of a line) or is a submodule.
* **citations**: in the Python, YAML and Markdown files of the package, agents, scripts, configs and
  tests, every Markdown page cited by name exists in the repository (in docs/ or at its root).
* **history**: README, the docs pages (but the changelog), the package, agents, scripts and configs say
  nothing of how the work was organised (work sessions, helpers, issue numbers) and cite no absolute
  path of a machine; nor do the result records (JSON, CSV) under docs/.
"""

from __future__ import annotations

import argparse
import glob
import json
import re
import sys
from pathlib import Path

BACKTICK = re.compile(r"`([^`\n]+)`")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
PATH_CHARS = re.compile(r"^[A-Za-z0-9_.\-*/]+$")
DOTTED = re.compile(r"^(flexland_env|agents)(\.[A-Za-z_][A-Za-z0-9_]*)+$")
MD_CITE = re.compile(r"(?<![A-Za-z0-9_.-])((?:[A-Za-z0-9_.-]+/)*[A-Z][A-Za-z0-9_]*\.md)\b")
HISTORY = re.compile(r"\bsessions? [0-9]+|\bsession's|\bhelper[- ]?[0-9]+|\bhelpers?'|\bhelper (session|who)"
                     r"|\bissues? #?[0-9]+", re.IGNORECASE)
ABSOLUTE = re.compile(r"(^|[\s\\`\"'(=])/(tmp|home|root|mnt|srv|opt|work)/[A-Za-z0-9_.-]+")
CODE_DIRS = ("flexland_env", "agents", "scripts", "configs", "tests")
HISTORY_DIRS = ("flexland_env", "agents", "scripts", "configs")
CODE_SUFFIXES = (".py", ".yaml", ".yml", ".md", ".toml")
#: files that name missing pages on purpose: this checker and its test
SELF = ("scripts/check_docs.py", "tests/test_check_docs.py")


def doc_pages(root: Path) -> list[Path]:
    pages = [root / "README.md"] if (root / "README.md").is_file() else []
    return pages + sorted((root / "docs").glob("*.md"))


def code_files(root: Path, folders: tuple[str, ...]) -> list[Path]:
    files = []
    for folder in folders:
        files += [p for p in sorted((root / folder).rglob("*")) if p.is_file() and p.suffix in CODE_SUFFIXES
                  and "__pycache__" not in p.parts and ".egg-info" not in str(p)]
    return files


def _exists(root: Path, base: Path, target: str) -> bool:
    for folder in (root, base):
        pattern = str(folder / target)
        if ("*" in target and glob.glob(pattern)) or Path(pattern).exists():
            return True
    return False


def _module_name_resolves(root: Path, dotted: str) -> bool:
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        stem = root.joinpath(*parts[:cut])
        source = stem / "__init__.py" if stem.is_dir() else stem.with_suffix(".py")
        if not source.is_file():
            continue
        if cut == len(parts):
            return True
        name = parts[cut]
        text = source.read_text(encoding="utf-8", errors="replace")
        defined = re.compile(rf"^\s*(def|class)\s+{name}\b|^\s*{name}\s*(:[^=\n]*)?=|\bimport\b[^\n]*\b{name}\b",
                             re.MULTILINE)
        return bool(defined.search(text)) or (stem / f"{name}.py").is_file() or (stem / name).is_dir()
    return False


def check_paths(root: Path) -> list[str]:
    top = {p.name for p in root.iterdir()}
    findings = []
    for page in doc_pages(root):
        rel = page.relative_to(root)
        for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            for target in LINK.findall(line):
                if re.match(r"^[a-z]+:", target) or target.startswith("#"):
                    continue
                target = target.split("#")[0]
                if not _exists(root, page.parent, target):
                    findings.append(f"{rel}:{number}: link to a missing file: {target}")
            for token in BACKTICK.findall(line):
                token = token.strip().split("::")[0]
                token = re.sub(r":[0-9]+$", "", token)
                if not PATH_CHARS.match(token) or token.startswith(("../", "/")):
                    continue
                first = token.split("/")[0]
                if not (("/" in token and first in top) or token.endswith(".md")):
                    continue
                if not _exists(root, page.parent, token.rstrip("/")):
                    findings.append(f"{rel}:{number}: cites a path the repository does not hold: {token}")
    return findings


def check_modules(root: Path) -> list[str]:
    findings = []
    for page in doc_pages(root):
        rel = page.relative_to(root)
        for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            for token in BACKTICK.findall(line):
                token = token.strip().split("(")[0]
                if DOTTED.match(token) and not _module_name_resolves(root, token):
                    findings.append(f"{rel}:{number}: names what the package does not define: {token}")
    return findings


def check_citations(root: Path) -> list[str]:
    findings = []
    for path in code_files(root, CODE_DIRS):
        rel = path.relative_to(root)
        if rel.as_posix() in SELF:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            for cited in MD_CITE.findall(line):
                candidates = (cited,) if "/" in cited else (cited, f"docs/{cited}")
                if cited.startswith("../") or not any((root / p).is_file() for p in candidates):
                    findings.append(f"{rel}:{number}: cites a file the repository does not hold: {cited}")
    return findings


def check_history(root: Path) -> list[str]:
    files = [p for p in doc_pages(root) if p.name != "CHANGELOG.md"] + code_files(root, HISTORY_DIRS)
    records = [p for p in sorted((root / "docs").rglob("*")) if p.suffix in (".json", ".csv") and p.is_file()]
    findings = []
    for path in files + records:
        rel = path.relative_to(root)
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if path in files and HISTORY.search(line):
                findings.append(f"{rel}:{number}: narrates how the work was organised: {line.strip()[:100]}")
            if ABSOLUTE.search(line):
                findings.append(f"{rel}:{number}: cites an absolute path of a machine: {line.strip()[:100]}")
    return findings


CHECKS = {"paths": check_paths, "modules": check_modules, "citations": check_citations, "history": check_history}


def run_checks(root: Path) -> dict[str, list[str]]:
    """Every check's findings (lists of ``file:line: what``) for the repository at ``root``."""
    root = Path(root).resolve()
    if not (root / "README.md").is_file() and not (root / "docs").is_dir():
        raise ValueError(f"--root {root} holds neither README.md nor docs/: not a checkout of the repository")
    return {name: check(root) for name, check in CHECKS.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1],
                        help="repository to check (default: the one holding this script)")
    parser.add_argument("--json", action="store_true", help="print the findings as one JSON object")
    args = parser.parse_args(argv)
    try:
        findings = run_checks(args.root)
    except ValueError as error:
        parser.error(str(error))
    if args.json:
        print(json.dumps(findings, indent=2))
    else:
        for lines in findings.values():
            for line in lines:
                print(line)
        total = sum(map(len, findings.values()))
        print(f"{total} finding(s)" if total else "docs check: clean", file=sys.stderr)
    return 1 if any(findings.values()) else 0


if __name__ == "__main__":
    raise SystemExit(main())
