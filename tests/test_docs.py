"""The docs as a user follows them: every relative link of README.md and docs/**/*.md reaches a file
of the repository (and its ``#anchor`` a heading there, as GitHub makes anchors), every documented
``python -m vinet_lightning…`` command names a subcommand and flags that the real parser of that
command line accepts (LightningCLI's lines are parsed by LightningCLI's own parser, their
``--config`` files must exist), and every ``make X`` names a target of the Makefile. One process,
no command is run."""

from __future__ import annotations

import argparse
import importlib
import json
import re
import shlex
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: LightningCLI's subcommands (lit/cli.py) and the SVM-PCA baseline beside them (__main__.py)
LIGHTNING_SUBCOMMANDS = ("fit", "validate", "test", "predict")
SVM_SUBCOMMAND = "svm"
SHELL_SEPARATORS = {"|", "||", "&&", ";", "&", ">", ">>", "2>", "2>&1", "<"}
FENCE = re.compile(r"^\s*(```|~~~)\s*([\w+-]*)")
SHELL_LANGS = {"", "bash", "sh", "shell", "console", "zsh"}


@dataclass(frozen=True)
class Snippet:
    """A piece of a page that may hold a command: one logical line of a shell code block, or the
    text of one inline code span."""

    page: Path
    line: int
    text: str
    in_block: bool

    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def doc_pages() -> list[Path]:
    """README.md and every page under docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def _split_fences(text: str) -> tuple[list[tuple[int, str, str]], list[tuple[int, str]]]:
    """``(code lines as (line number, language, text), prose lines as (line number, text))``;
    a prose line inside a fence is blanked so that paragraphs keep their line numbers."""
    code: list[tuple[int, str, str]] = []
    prose: list[tuple[int, str]] = []
    lang: str | None = None
    for n, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line)
        if m:
            lang = None if lang is not None else m.group(2).lower()
            prose.append((n, ""))
        elif lang is not None:
            code.append((n, lang, line))
            prose.append((n, ""))
        else:
            prose.append((n, line))
    return code, prose


def _paragraphs(prose: list[tuple[int, str]]) -> list[tuple[int, str]]:
    """Blank-line separated paragraphs as ``(first line number, text with its newlines)``."""
    out: list[tuple[int, str]] = []
    start, buf = 0, []
    for n, line in [*prose, (len(prose) + 1, "")]:
        if line.strip():
            if not buf:
                start = n
            buf.append(line)
        elif buf:
            out.append((start, "\n".join(buf)))
            buf = []
    return out


INLINE_CODE = re.compile(r"(?<!`)`([^`]+)`(?!`)")


def snippets(page: Path) -> list[Snippet]:
    """The shell lines of a page's code blocks (``\\`` continuations joined) and its inline code."""
    code, prose = _split_fences(page.read_text())
    out: list[Snippet] = []
    pending, first = "", 0
    for n, lang, line in code:
        if lang not in SHELL_LANGS:
            continue
        if not pending:
            first = n
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        out.append(Snippet(page, first, pending + line, True))
        pending = ""
    for start, para in _paragraphs(prose):
        for m in INLINE_CODE.finditer(para):
            line = start + para[: m.start()].count("\n")
            out.append(Snippet(page, line, " ".join(m.group(1).split()), False))
    return out


def _tokens(text: str) -> list[str]:
    try:
        return shlex.split(text, comments=True)
    except ValueError:  # an unbalanced quote in prose: words are enough to find a command
        return text.split("#", 1)[0].split()


def commands(snippet: Snippet) -> list[tuple[str, list[str]]]:
    """Every ``python -m vinet_lightning[.pkg] ARGS`` in a snippet as ``(module, args)``; the args
    end at a shell separator (`` | `` followed by an option is an alternative, not a pipe)."""
    toks = _tokens(snippet.text)
    found = []
    for i in range(len(toks) - 2):
        if re.fullmatch(r"python3?", toks[i]) and toks[i + 1] == "-m":
            module = toks[i + 2]
            if not re.fullmatch(r"vinet_lightning(\.\w+)*", module):
                continue
            args: list[str] = []
            for j in range(i + 3, len(toks)):
                tok = toks[j]
                if tok in SHELL_SEPARATORS:
                    nxt = toks[j + 1] if j + 1 < len(toks) else ""
                    if tok == "|" and nxt.startswith("-"):
                        continue
                    break
                args.append(tok)
            found.append((module, args))
    return found


def is_placeholder(tok: str) -> bool:
    """``RUN_ID``, ``B``, ``<name>``, ``…``: stands for what the user fills in."""
    return bool(
        re.fullmatch(r"[A-Z][A-Z0-9_]*", tok) or "<" in tok or tok.strip(".…") == "" or "…" in tok
    )


def clean_args(args: list[str]) -> list[str]:
    """Optional parts written ``[--flag VALUE]`` lose their brackets (their flags are checked);
    ellipses go."""
    out = []
    for tok in args:
        tok = tok.strip("[]")
        if tok and tok.strip(".…"):
            out.append(tok)
    return out


# --- argparse command lines ---------------------------------------------------------------


@cache
def cli_module(module: str):
    """Where ``python -m MODULE`` builds its parser: the package's arguments.py, else its
    ``__main__`` (or the module itself, for a module run with -m) — the first with a
    ``build_parser()`` (or ``_parser()``)."""
    for name in (f"{module}.arguments", f"{module}.__main__", module):
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and (name == exc.name or name.startswith(exc.name + ".")):
                continue
            raise
        if any(callable(getattr(mod, fn, None)) for fn in ("build_parser", "_parser")):
            return mod
    raise LookupError(
        f"python -m {module}: no such command line, or it builds its parser inside main() "
        "(expose it as build_parser())"
    )


@cache
def argparse_parser(module: str) -> argparse.ArgumentParser:
    """The real parser of ``python -m MODULE``."""
    mod = cli_module(module)
    build = getattr(mod, "build_parser", None) or mod._parser
    return build()


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action
    return None


def _values_taken(action: argparse.Action, rest: list[str]) -> int:
    """How many of the tokens after an option its action consumes."""
    nargs = action.nargs
    if nargs == 0:
        return 0
    if isinstance(nargs, int):
        return nargs
    values = 0
    for tok in rest:
        if tok.startswith("-") and not re.fullmatch(r"-\d.*", tok):
            break
        values += 1
        if nargs in (None, "?"):
            break
    return values


def check_argparse(module: str, args: list[str]) -> list[str]:
    """Problems of ``python -m MODULE ARGS`` against its parser: an unknown subcommand (every one
    of ``a|b`` alternatives), an option the (sub)command does not accept."""
    parser = argparse_parser(module)
    toks = clean_args(args)
    implied = getattr(cli_module(module), "with_default_command", None)
    if implied is not None and toks:  # e.g. deploy: `build` when the first argument is an option
        toks = implied(toks)
    problems, cur, prog, i = [], parser, module, 0
    while i < len(toks):
        tok = toks[i]
        if tok.startswith("-") and tok != "-":
            flag = tok.split("=", 1)[0]
            action = cur._option_string_actions.get(flag)
            if action is None:
                problems.append(f"{prog}: no option {flag}")
                i += 1
                continue
            i += 1 + (0 if "=" in tok else _values_taken(action, toks[i + 1 :]))
            continue
        sub = _subparsers(cur)
        if sub is not None:
            if is_placeholder(tok):
                return problems  # NAME [ARGS]: what follows depends on the name
            alts = tok.split("|")
            bad = [a for a in alts if a not in sub.choices]
            if bad:
                problems.append(
                    f"{prog}: no subcommand {'|'.join(bad)} (has {', '.join(sub.choices)})"
                )
                return problems
            cur, prog = sub.choices[alts[0]], f"{prog} {alts[0]}"
        i += 1
    return problems


# --- LightningCLI command lines ------------------------------------------------------------


@cache
def lightning_parser():
    from vinet_lightning.lit.cli import build_parser

    return build_parser()


def check_lightning(args: list[str]) -> list[str]:
    """Problems of ``python -m vinet_lightning SUB ARGS``: the subcommand, each ``--config`` file,
    and the whole line parsed by LightningCLI's own parser (nothing instantiated)."""
    from vinet_lightning.lit.cli import parse_check

    toks = clean_args(args)
    if not toks or toks[0].startswith("-"):
        return []  # the CLI named, no command written
    subs = toks[0].split("|")
    bad = [s for s in subs if s not in (*LIGHTNING_SUBCOMMANDS, SVM_SUBCOMMAND)]
    if bad:
        return [f"vinet_lightning: no subcommand {'|'.join(bad)}"]
    problems = []
    for i, tok in enumerate(toks[:-1]):
        if tok == "--config" and not is_placeholder(toks[i + 1]):
            if not (ROOT / toks[i + 1]).is_file():
                problems.append(f"--config {toks[i + 1]}: no such file")
    if problems or len(subs) > 1 or len(toks) == 1:
        return problems
    rest = [t for t in toks[1:] if not is_placeholder(t)] if subs[0] == SVM_SUBCOMMAND else toks[1:]
    if subs[0] == SVM_SUBCOMMAND:  # its parser is fit's plus an `svm` group (lit/svm_run.py)
        keys = {t.lstrip("-").split(".")[0].split("=")[0] for t in rest if t.startswith("--")}
        fit = lightning_parser()._subcommands_action.choices["fit"]
        known = {a.dest.split(".")[0] for a in fit._actions} | {"svm", "config"}
        return [f"vinet_lightning svm: no option --{k}" for k in sorted(keys - known)]
    err = parse_check(lightning_parser(), [subs[0], *rest])
    return [f"vinet_lightning {subs[0]}: {err}"] if err else []


def check_command(module: str, args: list[str]) -> list[str]:
    if module == "vinet_lightning":
        return check_lightning(args)
    try:
        argparse_parser(module)
    except LookupError as exc:
        return [str(exc)]
    except Exception as exc:  # a parser that cannot be built is a broken command line
        return [f"python -m {module}: its parser cannot be built: {type(exc).__name__}: {exc}"]
    return check_argparse(module, args)


def documented_commands() -> list[tuple[Snippet, str, list[str]]]:
    return [(s, m, a) for p in doc_pages() for s in snippets(p) for m, a in commands(s)]


def test_every_documented_command_and_flag_exists():
    found = documented_commands()
    assert len(found) > 50, "the docs should document the command lines"
    problems = [
        f"{s.where()}: python -m {m} {' '.join(a)}\n    {msg}"
        for s, m, a in found
        for msg in check_command(m, a)
    ]
    assert not problems, "documented commands the real parsers refuse:\n" + "\n".join(problems)


def test_the_command_check_refuses_a_made_up_flag_and_subcommand():
    found = documented_commands()
    sim = next(a for _, m, a in found if m == "vinet_lightning.sim" and a[:1] == ["dataset"])
    assert check_command("vinet_lightning.sim", sim) == []
    assert check_command("vinet_lightning.sim", [*sim, "--no-such-flag", "3"]) == [
        "vinet_lightning.sim dataset: no option --no-such-flag"
    ]
    assert "no subcommand datasett" in check_command("vinet_lightning.sim", ["datasett"])[0]
    deploy = next(a for _, m, a in found if m == "vinet_lightning.deploy" and "--model" in a)
    assert check_command("vinet_lightning.deploy", deploy) == []  # `build` implied
    assert check_command("vinet_lightning.deploy", ["--modle", "vinet@champion"]) == [
        "vinet_lightning.deploy build: no option --modle"
    ]
    assert "no such command line" in check_command("vinet_lightning.no_such_pkg", ["x"])[0]


def test_the_command_check_parses_lightning_lines_with_their_configs():
    configs = ["--config", "conf/experiment/cls5.yaml", "--config", "conf/profile/cpu_smoke.yaml"]
    line = ["fit", *configs]
    assert check_command("vinet_lightning", line) == []
    (bad,) = check_command("vinet_lightning", [*line, "--model.net.no_such_key", "4"])
    assert "no_such_key" in bad
    assert check_command("vinet_lightning", ["fit", "--config", "conf/no_such.yaml"]) == [
        "--config conf/no_such.yaml: no such file"
    ]
    assert check_command("vinet_lightning", ["fitt"]) == ["vinet_lightning: no subcommand fitt"]


def test_commands_are_found_in_blocks_inline_and_across_continuations(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "Run `python -m vinet_lightning.sim record --world grass\n--seed 1` first.\n\n"
        "```bash\npython -m vinet_lightning.nav fit --catalog x \\\n    --out y   # a comment --z\n"
        "python -m vinet_lightning.runtime --bundle B --replay LOG | --sim X\n```\n"
    )
    got = [(s.line, s.in_block, m, a) for s in snippets(page) for m, a in commands(s)]
    assert got == [
        (5, True, "vinet_lightning.nav", ["fit", "--catalog", "x", "--out", "y"]),
        (7, True, "vinet_lightning.runtime", ["--bundle", "B", "--replay", "LOG", "--sim", "X"]),
        (1, False, "vinet_lightning.sim", ["record", "--world", "grass", "--seed", "1"]),
    ]


def test_every_documented_bench_script_exists():
    """``python bench/X.py`` in the docs names a script bench/ holds (the studies' analyses moved
    to ``python -m vinet_lightning.sweep.analysis``)."""
    found = [
        (s, tok)
        for page in doc_pages()
        for s in snippets(page)
        for tok in _tokens(s.text)
        if re.fullmatch(r"bench/[\w.]+\.py", tok)
    ]
    assert found
    missing = [f"{s.where()}: {tok}" for s, tok in found if not (ROOT / tok).is_file()]
    assert not missing, "bench scripts the docs name but bench/ lacks:\n" + "\n".join(missing)


# --- make targets --------------------------------------------------------------------------


def make_targets() -> set[str]:
    text = (ROOT / "Makefile").read_text()
    return set(re.findall(r"^([A-Za-z0-9_.-]+)\s*:(?!=)", text, re.M))


def documented_make_targets() -> list[tuple[Snippet, str]]:
    out = []
    for page in doc_pages():
        for s in snippets(page):
            toks = _tokens(s.text)
            for i, tok in enumerate(toks[:-1]):
                if tok == "make" and (i == 0 or toks[i - 1] in SHELL_SEPARATORS):
                    target = next((t for t in toks[i + 1 :] if "=" not in t), None)
                    if target and not target.startswith("-"):
                        out.append((s, target))
    return out


def test_every_documented_make_target_exists():
    targets = make_targets()
    found = documented_make_targets()
    assert {"demo", "test", "sweep", "mlflow-ui"} <= {t for _, t in found}
    missing = [f"{s.where()}: make {t}" for s, t in found if t not in targets]
    assert not missing, "make targets the Makefile lacks:\n" + "\n".join(missing)


# --- links ---------------------------------------------------------------------------------

LINK = re.compile(r"!?\[([^\]]*)\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: link targets dropped, lower case, punctuation removed
    (letters, digits, ``_``, ``-`` and spaces stay), spaces → ``-``."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    _, prose = _split_fences(page.read_text())
    seen: dict[str, int] = {}
    out = set()
    for _, line in prose:
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            slug = github_anchor(m.group(1))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def links(page: Path) -> list[tuple[int, str]]:
    """``(line, target)`` of every markdown link of a page outside code."""
    _, prose = _split_fences(page.read_text())
    out = []
    for n, line in prose:
        for m in LINK.finditer(INLINE_CODE.sub("", line)):
            out.append((n, m.group(2)))
    return out


def link_problem(page: Path, target: str) -> str | None:
    """Why a link of ``page`` does not resolve, or None."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
        return None
    path, _, anchor = target.partition("#")
    dest = (page.parent / path).resolve() if path else page
    try:
        dest.relative_to(ROOT)
    except ValueError:
        return f"{target}: outside the repository"
    if not dest.exists():
        return f"{target}: no such file"
    if anchor and dest.suffix == ".md" and anchor not in anchors(dest):
        return f"{target}: {dest.relative_to(ROOT)} has no heading #{anchor}"
    return None


def test_every_relative_link_and_anchor_resolves():
    problems = [
        f"{page.relative_to(ROOT)}:{n}: {msg}"
        for page in doc_pages()
        for n, target in links(page)
        if (msg := link_problem(page, target))
    ]
    assert not problems, "links that lead nowhere:\n" + "\n".join(problems)


def test_the_link_check_refuses_a_missing_file_and_heading(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "a.md").write_text("# The house: one floor — `artifacts/`\n\n## Two\n## Two\n")
    page = tmp_path / "b.md"
    page.write_text("see [a](a.md#the-house-one-floor--artifacts) and [t](a.md#two-1)\n")
    assert [link_problem(page, t) for _, t in links(page)] == [None, None]
    assert link_problem(page, "a.md#three") == "a.md#three: a.md has no heading #three"
    assert link_problem(page, "c.md") == "c.md: no such file"
    assert link_problem(page, "../outside.md") == "../outside.md: outside the repository"
    assert link_problem(page, "https://example.org/x") is None


@pytest.mark.parametrize("page", doc_pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_page_is_reachable_from_the_readme(page):
    """Each docs page is linked from README.md or from a page the README links."""
    readme = ROOT / "README.md"
    reached, todo = {readme}, [readme]
    while todo:
        cur = todo.pop()
        for _, target in links(cur):
            path = target.partition("#")[0]
            dest = (cur.parent / path).resolve() if path else cur
            if dest.suffix == ".md" and dest.exists() and dest not in reached:
                reached.add(dest)
                todo.append(dest)
    assert page in reached, f"{page.relative_to(ROOT)} is linked from no page the README reaches"


def test_the_readme_quotes_the_demo_figures_of_its_result_file():
    """What ``make demo`` shows is read from bench/results/demo_time.json: each step's seconds,
    the total and the model's figures; the bundle size from bench/results/bundle_size_demo.json."""
    readme = (ROOT / "README.md").read_text()
    demo = json.loads((ROOT / "bench" / "results" / "demo_time.json").read_text())
    rows = {
        int(m.group(1)): m.group(2) for m in re.finditer(r"^\| (\d+) .*\| (\d+) \|$", readme, re.M)
    }
    assert rows == {s["step"]: str(s["seconds"]) for s in demo["steps"]}
    flat = " ".join(readme.split())
    minutes, seconds = divmod(demo["total_s"], 60)
    assert f"{demo['total_s']} s in all ({minutes} min {seconds} s" in flat
    fig = demo["figures"]
    assert f"val/acc {fig['val_acc']:.3f}" in flat
    assert f"test/acc {fig['test_acc_unknown']:.3f}" in flat
    assert f"majority baseline {fig['test_majority_baseline']:.3f}" in flat
    size = json.loads((ROOT / "bench" / "results" / "bundle_size_demo.json").read_text())
    assert f"bundle is {size['total_mb']:.1f} MB" in flat


def test_the_readme_is_a_front_door():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 200
