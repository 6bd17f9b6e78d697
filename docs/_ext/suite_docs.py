"""Sphinx extension of the suite's documentation: pages generated from the code.

* ``.. config-reference::`` -- one table per config section, for every section the config
  schema enumerates (:data:`analysis.config.REQUIRED_SECTIONS`, then
  :data:`analysis.config.SECTION_CLASSES`): every key with its default, its quick-mode value
  and its allowed range.  The range is not written down anywhere but in the loader's rules,
  so it is *probed*: the key is set to a few out-of-range values and the messages of the
  :class:`analysis.config.ConfigError` raised for that key are listed.
* ``.. suite-run:: python -m analysis ARGS`` -- runs the command at build time (in this
  process, in ``docs/_build/tutorial/`` with the tutorial's config files copied there) and
  shows what it prints.  Content lines ``NAME = REGEX`` define *figures*: the first group
  of ``REGEX`` searched in the printed text.  ``:fig:`RUN.NAME``` puts a figure in the prose;
  a figure whose pattern finds nothing, or a ``:fig:`` naming no figure, is a build
  warning (an error under ``-W``).  So the page states what the commands print, whatever
  numbers the current code produces.

The tutorial test (``tests/docs/test_tutorial.py``) reads the same directives with
:func:`tutorial_runs` and runs the commands in the test suite.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import importlib
import io
import os
import re
import shlex
import shutil
import tomllib
import warnings
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import Directive, directives
from docutils.statemachine import StringList
from numpydoc.docscrape import NumpyDocString
from sphinx.util import logging
from sphinx.util.nodes import make_refnode

from analysis import cli
from analysis import config as cfg
from analysis.config import ConfigError, validate
from models.parameters import ReducedParams

LOG = logging.getLogger(__name__)
DOCS = Path(__file__).resolve().parent.parent
TUTORIAL_FILES = DOCS / "tutorial"
PROG = ("python", "-m", "analysis")

# -- the config reference ------------------------------------------------------------------


def _probes(default: Any) -> list[Any]:
    """Values of the default's type that a range rule may reject."""
    if isinstance(default, bool):
        return []
    if isinstance(default, int):
        return [-1, 0, 1, 2, 10**7]
    if isinstance(default, float):
        return [-1e6, -1.0, 0.0, 0.5, 1.0, 2.0, 1e6]
    if isinstance(default, (list, tuple)):
        d = [float(v) for v in default]
        return [[], d[:1], d[::-1], [-abs(v) - 1.0 for v in d], [0.0] * len(d),
                d + d[-1:], [1e6] * len(d)]
    if isinstance(default, str):
        return ["no-such-value"]
    return []


_GOT = re.compile(r",? got .*$|,? \(got .*$", re.DOTALL)


def key_rules(base: dict[str, Any], section: str, key: str, default: Any) -> list[str]:
    """The distinct messages the loader gives for out-of-range values of ``section.key``.

    Each probe replaces the key's value in the (valid) raw config ``base``; a message
    counts when it names this key (``section.key`` or ``section.key[i]``); the value it
    quotes (``got ...``) is cut off.
    """
    pattern = re.compile(rf"^(?:\w+\.)?{re.escape(key)}(\[\d+\])?: ")
    rules: list[str] = []
    for value in _probes(default):
        raw = copy.deepcopy(base)
        raw.setdefault(section, {})[key] = value
        try:
            validate(raw)
        except ConfigError as exc:
            msg = str(exc)
            head = f"{section}."
            if msg.startswith(head) or section in ("params",):
                m = pattern.match(msg[len(head):] if msg.startswith(head) else msg)
                if m:
                    rule = _GOT.sub("", msg[msg.index(": ") + 2:]).strip()
                    rule = (f"entries {rule}" if m.group(1) else rule)
                    if rule not in rules:
                        rules.append(rule)
    return rules


def _attribute_docs(cls: type) -> dict[str, str]:
    """``{name: description}`` from the numpydoc ``Attributes``/``Parameters`` of ``cls``."""
    doc = NumpyDocString(cls.__doc__ or "")
    out: dict[str, str] = {}
    for part in ("Parameters", "Attributes"):
        for p in doc[part]:
            text = " ".join(p.desc).strip()
            for name in p.name.split(","):
                out.setdefault(name.strip(), text)
    return out


def _show(value: Any) -> str:
    if isinstance(value, tuple):
        value = list(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return f'"{value}"'
    return str(value).replace("'", '"')


@dataclasses.dataclass(frozen=True)
class KeyRow:
    """One config key in the reference."""

    key: str
    default: str
    quick: str
    rules: str
    description: str


def section_rows() -> list[tuple[str, str, list[KeyRow], type | None]]:
    """``(section, intro, rows, settings class)`` for every section the schema enumerates."""

    base = tomllib.loads(cfg.PAPER_CONFIG.read_text())
    paper = cfg.load(None)
    out: list[tuple[str, str, list[KeyRow], type | None]] = []
    param_docs = _attribute_docs(ReducedParams)
    for section, keys in cfg.REQUIRED_SECTIONS.items():
        optional = cfg.SIMULATION_OPTIONAL if section == "simulation" else {}
        rows = []
        for key in (*keys, *optional):
            default = base[section].get(key, optional.get(key))
            rules = key_rules(base, section, key, float(cfg.parse_number(default, key)))
            rows.append(KeyRow(key, _show(default), "same", "; ".join(rules) or "any",
                               param_docs.get(key, "") if section == "params" else ""))
        intro = ("Required; the values shown are the paper's (the packaged default config)."
                 if not optional else "Required (``t_final``); ``rtol`` and ``atol`` optional.")
        if section == "initial_state":
            intro += (" Jointly, the state must satisfy the nonholonomic constraint (9): "
                      f"``|-xdot sin psi + ydot cos psi| <= {cfg.CONSTRAINT_TOL}`` m/s "
                      "(:func:`analysis.config.check_initial_state`).")
        out.append((section, intro, rows, ReducedParams if section == "params" else None))
    for section, cls in cfg.SECTION_CLASSES.items():
        full, quick = cls.from_config(paper, False), cls.from_config(paper, True)
        docs = _attribute_docs(cls)
        rows = []
        for key, default in cls.defaults().items():
            qv = getattr(quick, key)
            qtext = "same" if qv == getattr(full, key) else _show(qv)
            rules = key_rules(base, section, key, default)
            rows.append(KeyRow(key, _show(default), qtext, "; ".join(rules) or "any",
                               docs.get(key, "")))
        intro = (cls.__doc__ or "").strip().split("\n")[0]
        out.append((section, intro, rows, cls))
    return out


class ConfigReference(Directive):
    """``.. config-reference::`` -- the tables of :func:`section_rows`."""

    has_content = False

    def _parse(self, text: str, owner: type | None = None) -> list[nodes.Node]:
        """``text`` parsed as reST; its references resolved as inside ``owner``'s docstring."""
        ref = self.state.document.settings.env.ref_context
        saved = dict(ref)
        if owner is not None:
            ref["py:module"], ref["py:class"] = owner.__module__, owner.__qualname__
        holder = nodes.paragraph()
        try:
            self.state.nested_parse(StringList([text]), 0, holder)
        finally:
            ref.clear()
            ref.update(saved)
        return holder.children

    def run(self) -> list[nodes.Node]:
        result: list[nodes.Node] = []
        for section, intro, rows, owner in section_rows():
            sec = nodes.section(ids=[f"config-{section}"])
            sec += nodes.title(text=f"[{section}]")
            sec += self._parse(intro, owner)
            table = nodes.table()
            cols = ("key", "default", "quick mode", "allowed (the loader's rules)", "meaning")
            group = nodes.tgroup(cols=len(cols))
            for width in (14, 14, 10, 28, 34):
                group += nodes.colspec(colwidth=width)
            head = nodes.thead()
            hrow = nodes.row()
            for c in cols:
                hrow += nodes.entry("", nodes.paragraph(text=c))
            head += hrow
            group += head
            body = nodes.tbody()
            for r in rows:
                row = nodes.row()
                row += nodes.entry("", nodes.paragraph("", "", nodes.literal(text=r.key)))
                row += nodes.entry("", nodes.paragraph("", "", nodes.literal(text=r.default)))
                row += nodes.entry("", nodes.paragraph(text=r.quick))
                row += nodes.entry("", nodes.paragraph(text=r.rules))
                row += nodes.entry("", *(self._parse(r.description, owner)
                                         if r.description else [nodes.paragraph()]))
                body += row
            group += body
            table += group
            sec += table
            result.append(sec)
        return result


# -- the tutorial's commands ---------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class TutorialRun:
    """One ``suite-run`` directive of a page: the command and the figures it defines.

    ``command`` is what the reader types: ``python -m analysis ARGS``, optionally ending in
    ``> FILE`` (stdout written to ``FILE`` in the working folder).  ``stream`` is the output
    shown and searched for figures (``stdout``, or ``stderr`` for an error message).
    """

    name: str
    command: str
    exit_code: int
    figures: dict[str, str]
    stream: str = "stdout"

    def _words(self) -> list[str]:
        words = shlex.split(self.command)
        if tuple(words[:3]) != PROG:
            raise ValueError(f"suite-run {self.name}: the command must start with "
                             f"'python -m analysis', got {self.command!r}")
        return words[3:]

    @property
    def argv(self) -> list[str]:
        words = self._words()
        return words[:-2] if self.redirect else words

    @property
    def redirect(self) -> str | None:
        words = self._words()
        return words[-1] if len(words) >= 2 and words[-2] == ">" else None


def parse_figures(lines: list[str], where: str) -> dict[str, str]:
    """``NAME = REGEX`` content lines -> ``{NAME: REGEX}`` (each with one group)."""
    figures: dict[str, str] = {}
    for line in lines:
        if not line.strip():
            continue
        name, sep, pattern = line.partition("=")
        if not sep or not name.strip().isidentifier():
            raise ValueError(f"{where}: a figure line is 'NAME = REGEX', got {line!r}")
        if re.compile(pattern.strip()).groups < 1:
            raise ValueError(f"{where}: figure {name.strip()}: the pattern needs one group")
        figures[name.strip()] = pattern.strip()
    return figures


_DIRECTIVE = re.compile(r"^\.\. suite-run:: (?P<cmd>.+)\n(?P<body>(?:(?:   .*)?\n)*)",
                        re.MULTILINE)


def tutorial_runs(page: Path) -> list[TutorialRun]:
    """The ``suite-run`` directives of ``page`` in order (what the tutorial test runs)."""
    runs = []
    for m in _DIRECTIVE.finditer(page.read_text()):
        body = [line[3:] for line in m.group("body").splitlines()]
        opts = {k: v.strip() for k, v in (re.match(r":(\w[\w-]*):(.*)", line).groups()
                                          for line in body if line.startswith(":"))}
        content = [line for line in body if line and not line.startswith(":")]
        name = opts.get("name", "")
        runs.append(TutorialRun(name, m.group("cmd").strip(), int(opts.get("exit", "0")),
                                parse_figures(content, f"{page.name}: {name}"),
                                opts.get("stream", "stdout")))
    return runs


def figure_value(text: str, pattern: str) -> str | None:
    """The first group of ``pattern`` in ``text`` (``None``: not printed)."""
    m = re.search(pattern, text, re.MULTILINE)
    return m.group(1) if m else None


def workdir(outdir: Path) -> Path:
    """The tutorial's working folder: its config files copied in, ``build/`` shared.

    ``build/`` (the suite's content-keyed caches) is a link to the checkout's ``build/``
    when there is one, so the docs build and the test suite reuse each other's results.
    """
    work = outdir / "tutorial-run"
    work.mkdir(parents=True, exist_ok=True)
    for f in TUTORIAL_FILES.glob("*.toml"):
        shutil.copyfile(f, work / f.name)
    cache = work / "build"
    shared = DOCS.parent / "build"
    if not cache.exists() and not cache.is_symlink():
        shared.mkdir(exist_ok=True)
        cache.symlink_to(os.path.relpath(shared.resolve(), work))
    return work


def run_command(argv: list[str], cwd: Path) -> tuple[int, str, str]:
    """``python -m analysis ARGV`` in this process, in ``cwd``: ``(status, stdout, stderr)``."""
    out, err = io.StringIO(), io.StringIO()
    here = Path.cwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = cli.main(argv)
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
    finally:
        os.chdir(here)
    return code, out.getvalue(), err.getvalue()


class SuiteRun(Directive):
    """``.. suite-run:: python -m analysis ARGS [> FILE]``.

    Options: ``:name:`` (figures are ``NAME.FIGURE``), ``:exit:`` (the expected status,
    default 0), ``:stream:`` (``stdout`` or ``stderr``), and for the display only
    ``:grep:`` (show the lines matching a regex) and ``:head:`` (show the first N lines).
    """

    required_arguments = 1
    final_argument_whitespace = True
    has_content = True
    option_spec = {"name": directives.unchanged_required, "exit": directives.nonnegative_int,
                   "stream": lambda a: directives.choice(a, ("stdout", "stderr")),
                   "grep": directives.unchanged_required, "head": directives.positive_int}

    def run(self) -> list[nodes.Node]:
        env = self.state.document.settings.env
        name = self.options.get("name", "")
        where = f"{env.docname}: suite-run {name}"
        try:
            spec = TutorialRun(name, self.arguments[0], self.options.get("exit", 0),
                               parse_figures(list(self.content), where),
                               self.options.get("stream", "stdout"))
            argv = spec.argv
        except ValueError as exc:
            raise self.error(str(exc)) from None
        outdir = Path(env.app.outdir).parent
        LOG.info("suite-run: %s", spec.command)
        work = workdir(outdir)
        code, out, err = run_command(argv, work)
        if spec.redirect:
            (work / spec.redirect).write_text(out)
        text = err if spec.stream == "stderr" else out
        text = text.replace(f"{work.resolve()}/", "").replace(f"{work}/", "")  # as the reader's
        if code != spec.exit_code:
            LOG.warning("%s: %r exited with %d, the page says %d", where, spec.command, code,
                        spec.exit_code, location=(env.docname, self.lineno))
        figures = getattr(env, "suite_figures", {})
        for fig, pattern in spec.figures.items():
            value = figure_value(text, pattern)
            if value is None:
                LOG.warning("%s: figure %s (%r) is not in what %r printed", where, fig,
                            pattern, spec.command, location=(env.docname, self.lineno))
            figures[f"{name}.{fig}"] = value
        env.suite_figures = figures
        block = nodes.literal_block(text=f"$ {spec.command}\n{self._shown(text, spec)}")
        block["language"] = "text"
        return [block]


    def _shown(self, text: str, spec: TutorialRun) -> str:
        if spec.redirect:
            return ""
        lines = text.rstrip().splitlines()
        shown = lines
        if "grep" in self.options:
            shown = [line for line in lines if re.search(self.options["grep"], line)]
        if "head" in self.options:
            shown = shown[:self.options["head"]]
        if len(shown) < len(lines):
            shown = [*shown, f"... ({len(lines)} lines in all; shown: "
                             f"{self._what_shown()})"]
        return "\n".join(shown)

    def _what_shown(self) -> str:
        parts = []
        if "grep" in self.options:
            parts.append(f"the lines matching {self.options['grep']!r}")
        if "head" in self.options:
            parts.append(f"the first {self.options['head']}")
        return ", ".join(parts)


def fig_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    """``:fig:`RUN.NAME``` -- a figure printed by an earlier ``suite-run`` of the page."""
    env = inliner.document.settings.env
    value = getattr(env, "suite_figures", {}).get(text)
    if value is None:
        msg = inliner.reporter.warning(f"figure {text!r}: no earlier suite-run printed it",
                                       line=lineno)
        return [inliner.problematic(rawtext, rawtext, msg)], [msg]
    return [nodes.literal(rawtext, value)], []


def check_docstring(app, what, name, obj, options, lines) -> None:
    """Report what numpydoc's parser objects to in a docstring (an unknown section, a
    section twice, ...) as a Sphinx warning; numpydoc itself only issues a Python warning."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            NumpyDocString("\n".join(lines))
        except ValueError as exc:
            LOG.warning("docstring of %s: %s", name, exc, type="numpydoc")
    for w in caught:
        LOG.warning("docstring of %s: %s", name, str(w.message).split(" in the docstring")[0],
                    type="numpydoc")


_BARS = re.compile(r"(?<![\\\w|])\|(?=[^\s|])([^|`\n]*?[^\s|\\])\|(?![\w|])")
_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")


def escape_bars(app, what, name, obj, options, lines) -> None:
    """``|x|`` in a docstring is an absolute value or a norm, not a substitution reference:
    escape the bars outside literals (a line of a grid table is left alone)."""
    for i, line in enumerate(lines):
        if line.lstrip().startswith(("|", "+-", "+=")):
            continue
        parts = _LITERAL.split(line)
        lines[i] = "".join(p if j % 2 else _BARS.sub(r"\\|\1\\|", p)
                           for j, p in enumerate(parts))


def _reset(app, env, docnames) -> None:
    env.suite_figures = {}


def setup(app) -> dict[str, Any]:
    app.add_directive("config-reference", ConfigReference)
    app.add_directive("suite-run", SuiteRun)
    app.add_role("fig", fig_role)
    app.connect("env-before-read-docs", _reset)
    app.connect("autodoc-process-docstring", check_docstring, priority=400)  # numpydoc: 500
    app.connect("autodoc-process-docstring", escape_bars, priority=450)
    app.connect("missing-reference", resolve_by_name)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}


# -- cross-references that name a real object without a page of its own --------------------


_MISSING = object()


def lookup(dotted: str) -> object:
    """The object ``dotted`` names (an importable module or an attribute of one; a dataclass
    field without a default is its ``Field``), or ``_MISSING``."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            fields = getattr(obj, "__dataclass_fields__", {})
            if name in fields:
                obj = fields[name]
            elif hasattr(obj, name):
                obj = getattr(obj, name)
            elif name in getattr(obj, "__annotations__", {}):
                obj = None
            else:
                return _MISSING
        return obj
    return _MISSING


def resolve_by_name(app, env, node, contnode):
    """Resolve a Python reference that Sphinx found no target for.

    1. A documented object whose dotted name ends with the target (a re-export such as
       ``analysis.config.PAPER_CONFIG``, a bare name used outside its module) gets a link;
       when several do, they must all be the same Python object (one re-exported).
    2. A target that names a real object of the suite without a documented entry of its
       own (a module constant outside ``__all__``, a dataclass field, a private helper) is
       shown as text.  It is looked up in the module and class where the reference stands,
       and as an attribute of the one documented object its first component names
       (``PeriodicOrbit.points``).
    3. Anything else -- a name that exists nowhere -- stays unresolved: a warning, hence an
       error under ``-W``.
    """
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.")
    domain = env.get_domain("py")

    def documented(name: str) -> list[str]:
        return [n for n in domain.objects if n == name or n.endswith("." + name)]

    found = documented(target)
    if found and len({id(lookup(n)) for n in found}) == 1:
        best = min(found, key=len)
        obj = domain.objects[best]
        return make_refnode(app.builder, node["refdoc"], obj.docname, obj.node_id, contnode,
                            best)
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = [p for p in (f"{module}.{cls}" if module and cls else None, module) if p]
    candidates = [f"{scope}.{target}" for scope in scopes] + [target]
    head, _, rest = target.partition(".")
    if rest:
        owners = documented(head)
        if len(owners) == 1:
            candidates.append(f"{owners[0]}.{rest}")
    if any(c.split(".")[0] in ("models", "analysis", "reports") and lookup(c) is not _MISSING
           for c in candidates):
        return contnode
    return None
