"""mkdocs hooks: the generated parts of the SAQ documentation (``mkdocs.yml``: ``hooks``).

Committed pages hold markers; at build time ``on_page_markdown`` replaces each one:

* ``<!-- generated: NAME [ARG] -->`` -- a table or section built from the code:
  ``cli-summary``, ``cli-command CMD`` (one ``saq`` sub-command; the CLI page gets every
  command without a marker of its own appended, so a new command is never missing),
  ``laws``, ``ros-topics``, ``ros-layouts``, ``ros-modes``, ``ros-parameters``,
  ``modules`` (every module under ``src/*/``: first docstring line, line count) and
  ``results-index`` (every file in ``benchmarks/results/``);
* ``<!-- results: NAME -->`` -- ``benchmarks/results/NAME.json`` (written by a benchmark
  through ``benchmarks/results.py``) rendered with its script, arguments, date, machine
  and commit; ``<!-- results: NAME KEY -->`` -- one entry of its results.

An unknown marker, or a results marker whose file is missing, fails the build
(``PluginError``), so ``mkdocs build --strict`` in CI (``tests/test_docs.py``) catches it.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import json
import re
from pathlib import Path
from typing import Any

from mkdocs.exceptions import PluginError

# --------------------------------------------------------------------------------------
# The one place that names SAQ's modules.  Everything the docs read from SAQ goes
# through these dotted paths ("module:attribute"), imported lazily by ``_saq`` (the node
# modules import rclpy, which takes a moment).  When modules move, fix the paths here.
# --------------------------------------------------------------------------------------
SAQ = {
    "build_parser": "saq_sweep.cli:build_parser",  # the ``saq`` argparse parser
    "COMMANDS": "saq_sweep.cli:COMMANDS",  # sub-command -> module, in ``saq --help`` order
    "describe_laws": "saq_controller.laws.registry:describe_laws",  # ``saq laws --json``
    "LAWS": "saq_controller.laws.registry:LAWS",  # law name -> class
    "law_parameters": "saq_controller.node:law_parameters",  # a law's gain parameters (controller node)
    "protocol": "saq_plant.shared.protocol",  # topic names, types, layouts, mode codes
}
#: ROS node -> its parameter table (``name: (type, default, help, range or None)``).
SAQ_PARAMETER_TABLES = {
    "plant (`saq_plant`, executable `plant`)": "saq_plant.core:PLANT_PARAMETERS",
    "controller (`saq_controller`, executable `controller`)": "saq_controller.node:CONTROLLER_PARAMETERS",
    "sweep (`saq_sweep`, executable `sweep`)": "saq_sweep.nodes.sweep:SWEEP_PARAMETERS",
    "road (`saq_sweep`, executable `road`)":
        "saq_sweep.nodes.road_drive:ROAD_PARAMETERS",
    "replay (`saq_sweep`, executable `replay`)":
        "saq_sweep.nodes.replay:REPLAY_PARAMETERS",
    "live (`saq_sweep`, executable `live`)": "saq_sweep.nodes.live:LIVE_PARAMETERS",
}
# --------------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[2]
RESULTS_DIR = ROOT / "benchmarks" / "results"
SRC = ROOT / "src"

MARKER = re.compile(r"<!--\s*(generated|results):\s*([A-Za-z0-9_.\-]+)(?:\s+([A-Za-z0-9_.\-]+))?\s*-->")


def _saq(key: str) -> Any:
    paths = SAQ.get(key) or key
    errors = []
    for path in (p.strip() for p in paths.split("|")):
        module, _, attr = path.partition(":")
        try:
            mod = importlib.import_module(module)
            return getattr(mod, attr) if attr else mod
        except (ImportError, AttributeError) as exc:
            errors.append(f"{path}: {exc}")
    raise PluginError(f"docs/hooks/generate.py: cannot load {paths!r} ({'; '.join(errors)}); fix the path in SAQ "
                      "at the top of the hook")


def _cell(value: Any) -> str:
    text = "—" if value is None or value == "" else str(value)
    return text.replace("|", "\\|").replace("\n", " ")


def _table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _num(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


# -- the command line --------------------------------------------------------------------
def _subparsers() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser], dict[str, str]]:
    parser = _saq("build_parser")()
    for action in parser._actions:  # noqa: SLF001 - argparse keeps its sub-parsers here
        if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
            helps = {a.dest: a.help or "" for a in action._choices_actions}  # noqa: SLF001
            return parser, dict(action.choices), helps
    raise PluginError("docs: the saq parser has no sub-commands")


def _default(action: argparse.Action) -> str:
    if isinstance(action, (argparse._StoreTrueAction, argparse._StoreFalseAction)):  # noqa: SLF001
        return "off" if action.default is False else "on"
    if action.default is None or action.default is argparse.SUPPRESS or action.default == []:
        return ""
    if isinstance(action.default, (list, tuple)):
        return "`" + " ".join(_num(x) for x in action.default) + "`"
    return f"`{_num(action.default)}`"


def _help(action: argparse.Action, prog: str) -> str:
    text = action.help or ""
    if "%" in text:
        try:
            text = text % {**vars(action), "prog": prog,
                           "default": action.default if action.default is not argparse.SUPPRESS else ""}
        except (KeyError, TypeError, ValueError):
            pass
    if action.choices and not isinstance(action, argparse._SubParsersAction):  # noqa: SLF001
        text += (" " if text else "") + "(choices: " + ", ".join(f"`{c}`" for c in action.choices) + ")"
    return text


def cli_command(name: str) -> str:
    _, subs, helps = _subparsers()
    if name not in subs:
        raise PluginError(f"docs: cli-command {name!r}: no such saq sub-command (known: {', '.join(subs)})")
    sp = subs[name]
    out = []
    desc = sp.description or helps.get(name, "")
    if desc:
        out.append(desc.strip() + "\n")
    usage = sp.format_usage().strip()
    usage = usage[len("usage: "):] if usage.startswith("usage: ") else usage
    out.append("```text\n" + usage + "\n```\n")
    rows = []
    for action in sp._actions:  # noqa: SLF001
        if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:  # noqa: SLF001
            continue
        if action.option_strings:
            flag = ", ".join(f"`{o}`" for o in action.option_strings)
            if action.nargs != 0 and action.metavar:
                flag += f" `{action.metavar if isinstance(action.metavar, str) else ' '.join(action.metavar)}`"
        else:
            flag = f"`{action.metavar or action.dest}` (positional)"
        rows.append([flag, _help(action, f"saq {name}"), _default(action)])
    if rows:
        out.append(_table(["option", "meaning", "default"], rows))
    if sp.epilog:
        out.append("\n" + sp.epilog.strip() + "\n")
    return "\n".join(out)


def cli_summary(_: str | None = None) -> str:
    _, subs, helps = _subparsers()
    return _table(["command", "what it does"], [[f"[`saq {n}`](#saq-{n})", helps.get(n, "")] for n in subs])


# -- the laws ----------------------------------------------------------------------------
def laws(_: str | None = None) -> str:
    out = []
    for law in _saq("describe_laws")():
        out.append(f"### `{law['name']}` {{#law-{law['name']}}}\n")
        out.append(f"**{law['title']}** — {law['reference']}\n")
        factors = law["condition"]["factors"]
        sign = "−" if law["condition"]["sign"] < 0 and factors else ""
        phi = f"Φ = {sign}{' · '.join(factors)}" if factors else "no condition function"
        facts = [f"kind `{law['kind']}`", phi, "dissipative" if law["dissipative"] else "**not dissipative** (an actuator)",
                 "engines: " + ", ".join(law.get("engines", []))]
        if law.get("needs_frictionless"):
            facts.append("refuses guide friction")
        out.append("; ".join(facts) + ".\n")
        sig = ", ".join(f"{s['name']} = {s['symbol']} ({s['unit']})" for s in law["signals"])
        out.append(f"Signals read: {sig}.\n")
        if law["gains"]:
            out.append(_table(["flag", "symbol", "default", "range", "unit", "sets (SI)", "meaning"],
                              [[f"`{g['flag']}`", g["symbol"], _num(g["default"]),
                                f"[{_num(g['range'][0])}, {_num(g['range'][1])}]", g["unit"],
                                f"`{g['si_field']}` ({g['si_unit']})", g["help"]] for g in law["gains"]]))
        if law.get("table_a4"):
            roles = ", ".join(f"`{f}` = {s or 'the --damper setting'}" for f, s in law["table_a4"].items())
            out.append(f"\nTable A.4 damper models (`--damper`): {roles}.\n")
        out.append("")
    return "\n".join(out)


# -- the ROS interface -------------------------------------------------------------------
def _rst(text: str) -> str:
    """The protocol docstring's reST roles as markdown code spans."""
    text = re.sub(r":(?:data|func|class|mod|attr|meth):`~?([^`]+)`", r"`\1`", text)
    return text.replace("``", "`")


def _protocol_topic_docs() -> dict[str, str]:
    doc = _saq("protocol").__doc__ or ""
    m = re.search(r"^Topics\n=+\n(.*?)(?=^\S[^\n]*\n=+\n|\Z)", doc, flags=re.S | re.M)
    body = m.group(1) if m else ""
    entries: dict[str, str] = {}
    current = None
    for line in body.splitlines():
        head = re.match(r"^``(/[^`]+)``\s*\(``([^`]+)``\)\s*$", line)
        if head:
            current = head.group(1)
            entries[current] = ""
        elif current and line.startswith("    "):
            entries[current] += line.strip() + "\n" if line.strip() else "\n"
        elif current and not line.strip():
            entries[current] += "\n"
        else:
            current = None
    return {k: _rst(v).strip() for k, v in entries.items()}


def ros_topics(_: str | None = None) -> str:
    p = _saq("protocol")
    types = dict(getattr(p, "GRAPH_TOPICS", {}))
    names = [v for k, v in vars(p).items() if k.startswith("TOPIC_") and isinstance(v, str)]
    docs = _protocol_topic_docs()
    recorded = set(types)
    stamped = set(getattr(p, "STAMPED_TOPICS", ()))
    rows = [[f"`{n}`", f"`{types[n]}`" if n in types else "— (see the pacing section)", "yes" if n in recorded else "no",
             "yes" if n in stamped else "no"] for n in names]
    out = [_table(["topic", "type", "recorded in bags", "stamped (sim time)"], rows)]
    out.append("\nWhat each topic carries (the protocol module's own description):\n")
    for n in names:
        if n in docs:
            out.append(f"`{n}`\n:   " + docs[n].replace("\n\n", "\n\n    ").replace("\n", "\n    ") + "\n")
    return "\n".join(out)


def ros_layouts(_: str | None = None) -> str:
    p = _saq("protocol")
    rows = []
    for key, value in vars(p).items():
        if key.startswith("_") or not key.isupper():
            continue
        if isinstance(value, tuple) and value and all(isinstance(v, str) for v in value):
            rows.append([f"`{key}`", ", ".join(f"`{v}`" for v in value)])
        elif hasattr(value, "items") and key.endswith("_FIELDS"):
            for n, fields in value.items():
                rows.append([f"`{key}[{n}]`", ", ".join(f"`{v}`" for v in fields)])
    return _table(["constant (`protocol`)", "array entries, in order"], rows)


def ros_modes(_: str | None = None) -> str:
    p = _saq("protocol")
    mode_enum = getattr(p, "DamperMode")
    by_value: dict[int, list[str]] = {}
    for name, member in mode_enum.__members__.items():
        by_value.setdefault(int(member), []).append(name)
    setting = dict(getattr(p, "SETTING_OF_MODE", {}))
    rows = [[str(v), ", ".join(f"`{n}`" for n in names), setting.get(v, "")] for v, names in sorted(by_value.items())]
    return _table(["code", "`DamperMode` names", "Table A.4 setting (`table_a4` plant)"], rows)


def _param_rows(table: dict[str, tuple]) -> list[list[Any]]:
    rows = []
    for name, spec in table.items():
        typ, default, help_, rng = (tuple(spec) + (None,) * 4)[:4]
        tname = getattr(typ, "__name__", str(typ))
        rows.append([f"`{name}`", tname, f"`{default!r}`" if isinstance(default, str) else f"`{_num(default)}`",
                     "" if rng is None else f"[{_num(rng[0])}, {_num(rng[1])}]", help_])
    return rows


def ros_parameters(_: str | None = None) -> str:
    out = []
    header = ["parameter", "type", "default", "range", "meaning"]
    for node, path in SAQ_PARAMETER_TABLES.items():
        out.append(f"### {node}\n")
        out.append(_table(header, _param_rows(_saq(path))))
        if "controller" in node:
            law_params = _saq("law_parameters")
            rows = [[f"`{name}`", ", ".join(f"`{k}`" for k in law_params(cls)) or "none"]
                    for name, cls in _saq("LAWS").items()]
            out.append("\nThen the chosen law's gains, declared after `law` is read, each with the registry's "
                       "default and range ([Control laws](laws.md)):\n")
            out.append(_table(["law", "gain parameters"], rows))
    return "\n".join(out)


# -- the module map (from the source tree, not the installed packages) -------------------
def _module_rows() -> list[tuple[str, str, str, int]]:
    rows = []
    for pkg_dir in sorted(p for p in SRC.glob("*/*") if p.is_dir() and (p / "__init__.py").exists()):
        for path in sorted(pkg_dir.rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            rel = path.relative_to(pkg_dir.parent)
            parts = list(rel.with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            text = path.read_text(encoding="utf-8", errors="replace")
            try:
                doc = ast.get_docstring(ast.parse(text)) or ""
            except SyntaxError:
                doc = "(does not parse)"
            first = next((ln.strip() for ln in doc.splitlines() if ln.strip()), "")
            rows.append((pkg_dir.name, ".".join(parts), _rst(first), len(text.splitlines())))
    return rows


def modules(_: str | None = None) -> str:
    rows = _module_rows()
    if not rows:
        raise PluginError(f"docs: no modules found under {SRC}")
    out = []
    for pkg in dict.fromkeys(r[0] for r in rows):
        mine = [r for r in rows if r[0] == pkg]
        out.append(f"## `{pkg}` ({len(mine)} modules, {sum(r[3] for r in mine)} lines)\n")
        out.append(_table(["module", "lines", "what (first docstring line)"], [[f"`{m}`", n, d] for _, m, d, n in mine]))
    return "\n".join(out)


# -- benchmark results -------------------------------------------------------------------
def _load_results(name: str) -> dict[str, Any]:
    path = RESULTS_DIR / f"{name}.json"
    if not path.is_file():
        raise PluginError(f"docs: results marker {name!r}: {path.relative_to(ROOT)} does not exist (run its "
                          "benchmark, or remove the marker)")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise PluginError(f"docs: {path.relative_to(ROOT)}: not JSON ({exc})") from exc


def _render_value(key: str, value: Any, depth: int) -> str:
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        cols = list(dict.fromkeys(k for row in value for k in row))
        return f"**{key}**\n\n" + _table(cols, [[_fmt(row.get(c)) for c in cols] for row in value])
    if isinstance(value, dict):
        return _render_dict(value, depth + 1, title=key)
    return ""


def _fmt(value: Any) -> str:
    if isinstance(value, list):
        return ", ".join(_fmt(v) for v in value)
    if value is None:
        return "—"
    return _num(value)


def _render_dict(data: dict[str, Any], depth: int = 0, title: str | None = None) -> str:
    scalars = [[k, _fmt(v)] for k, v in data.items()
               if not (isinstance(v, dict) or (isinstance(v, list) and v and all(isinstance(x, dict) for x in v)))]
    out = [f"**{title}**\n"] if title else []
    if scalars:
        out.append(_table(["setting", "value"], scalars))
    for k, v in data.items():
        part = _render_value(k, v, depth)
        if part:
            out.append(part)
    return "\n".join(out)


def results(name: str, key: str | None = None) -> str:
    """The results file ``name``: its provenance and every result; with ``key``, one
    entry of its results (a table or section) under a one-line provenance (the page
    shows the whole file's header once, with a marker without a key)."""
    rec = _load_results(name)
    if key is not None:
        data = rec.get("results") or {}
        if key not in data:
            raise PluginError(f"docs: results marker {name!r}: no entry {key!r} in benchmarks/results/{name}.json "
                              f"(entries: {', '.join(data)})")
        where = f"*From `benchmarks/results/{name}.json`, entry `{key}` (commit `{(rec.get('commit') or 'unknown')[:12]}`, " \
                f"{rec.get('date', '?')}).*\n\n"
        value = data[key]
        body = _render_value(key, value, 0) if isinstance(value, (list, dict)) else _table(["setting", "value"],
                                                                                           [[key, _fmt(value)]])
        return where + body + "\n"
    m = rec.get("machine") or {}
    commit = rec.get("commit") or "unknown"
    dirty = " (working tree with uncommitted changes)" if rec.get("tree_dirty") else ""
    args = " ".join(rec.get("args") or [])
    env = " ".join(f"{k}={v}" for k, v in (rec.get("env") or {}).items())
    cmd = f"{env + ' ' if env else ''}python {rec.get('script', '?')}{' ' + args if args else ''}"
    machine = ", ".join(str(x) for x in (m.get("cpu_model"), f"{m.get('cpu_count')} CPUs", m.get("platform"),
                                         f"Python {m.get('python')}") if x)
    load = m.get("loadavg_at_end")
    head = (f"!!! info \"`benchmarks/results/{name}.json`\"\n"
            f"    Written by `{rec.get('script', '?')}` on {rec.get('date', '?')}, commit `{commit[:12]}`{dirty}.  \n"
            f"    Command: `{cmd}`  \n"
            f"    Machine: {machine}" + (f"; load average at the end {', '.join(_num(x) for x in load)}" if load else "")
            + ".\n")
    return head + "\n" + _render_dict(rec.get("results") or {}) + "\n"


def results_index(_: str | None = None) -> str:
    rows = []
    for path in sorted(RESULTS_DIR.glob("*.json")):
        rec = json.loads(path.read_text(encoding="utf-8"))
        rows.append([f"`{path.name}`", f"`{rec.get('script')}`", " ".join(rec.get("args") or []) or "—",
                     rec.get("date"), (rec.get("commit") or "unknown")[:12]])
    if not rows:
        return "No results files yet.\n"
    return _table(["file", "written by", "arguments", "date (UTC)", "commit"], rows)


GENERATORS = {
    "cli-summary": cli_summary,
    "cli-command": cli_command,
    "laws": laws,
    "ros-topics": ros_topics,
    "ros-layouts": ros_layouts,
    "ros-modes": ros_modes,
    "ros-parameters": ros_parameters,
    "modules": modules,
    "results-index": results_index,
}


def expand(markdown: str, page_path: str = "") -> str:
    """``markdown`` with every marker replaced (the hook's work, callable without mkdocs)."""
    seen_commands: set[str] = set()

    def sub(m: re.Match[str]) -> str:
        kind, name, arg = m.group(1), m.group(2), m.group(3)
        if kind == "results":
            return results(name, arg)
        if name not in GENERATORS:
            raise PluginError(f"docs: {page_path}: unknown marker 'generated: {name}' (known: {', '.join(GENERATORS)})")
        if name == "cli-command":
            if not arg:
                raise PluginError(f"docs: {page_path}: 'generated: cli-command' needs a command name")
            seen_commands.add(arg)
        return GENERATORS[name](arg)

    out = MARKER.sub(sub, markdown)
    if seen_commands:  # the CLI page: every command gets its reference, marked or not
        missing = [c for c in _saq("COMMANDS") if c not in seen_commands]
        if missing:
            out += "\n## Other commands\n\n" + "\n".join(f"### `saq {c}` {{#saq-{c}}}\n\n" + cli_command(c)
                                                         for c in missing)
    return out


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    return expand(markdown, page.file.src_uri)
