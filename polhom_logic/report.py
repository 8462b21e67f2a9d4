"""One page to look at: an output folder of ``polhom run``, ``reuse``, ``lifelong``, ``hierarchy`` or ``chores`` as HTML.

:func:`write_report` reads what the command wrote — ``results.json`` and ``results.md``,
the learning curves and covered regions (PNG), the skill files of ``general/`` (each
lattice node with its rules) and the command that made the folder (``command.txt``) — and
writes one self-contained ``report.html``: images are embedded as data, nothing is
fetched, no script runs. Nothing in the folder is executed: JSON and skill files are read
by the project's strict readers, Markdown is rendered by a small renderer of the subset
the commands write (headings, paragraphs, lists, tables, inline code), every text escaped.

References
----------
S. Rajendran, "Autonomous abstraction of policies based on policy homomorphism", PhD
thesis, UT Arlington, 2009: Chapter 7 (the experiments' tables and learning curves),
Section 6.1 (the generalisation lattice).
"""

from __future__ import annotations

import base64
import html
import json
import re
from pathlib import Path

from ._io import atomic_write_text, read_json
from .exceptions import ParameterError

__all__ = ["write_report", "render_markdown", "COMMAND_FILE"]

#: The file a command writes into its output folder with the command line that made it.
COMMAND_FILE = "command.txt"

_STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #1b1b1b; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: .6em 0; font-size: 12.5px; }
th, td { border: 1px solid #ccc; padding: 3px 6px; text-align: left; vertical-align: top; }
th { background: #f2f2f2; } code, pre { background: #f6f6f6; font-size: 12.5px; }
pre { padding: .6em; overflow-x: auto; } figure { display: inline-block; margin: .5em 1em .5em 0; }
figcaption { font-size: 12px; color: #555; } img { max-width: 100%; border: 1px solid #e4e4e4; }
details { margin: .4em 0; } summary { cursor: pointer; }
"""


def _inline(text: str) -> str:
    """Escaped text with ``code`` spans and **bold**."""
    out = html.escape(text, quote=False)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", out)


def _cells(line: str) -> list[str]:
    body = line.strip()[1:-1] if line.strip().endswith("|") else line.strip()[1:]
    cells, cur, i = [], "", 0
    while i < len(body):                      # "\|" is a literal bar inside a cell (rules write |DTR|)
        if body[i] == "\\" and i + 1 < len(body) and body[i + 1] == "|":
            cur += "|"
            i += 2
            continue
        if body[i] == "|":
            cells.append(cur.strip())
            cur = ""
        else:
            cur += body[i]
        i += 1
    cells.append(cur.strip())
    return cells


def render_markdown(text: str, images: dict | None = None) -> str:
    """The Markdown the commands write (headings, paragraphs, lists, tables, ``code``, images) as HTML.

    Parameters
    ----------
    text : str
    images : dict of str to str, optional
        Image path (as written in ``![alt](path)``) -> a ``data:`` URI; images not in it
        are left out (a report fetches nothing).

    Returns
    -------
    str

    Examples
    --------
    >>> print(render_markdown("# E1\\n\\n| a | b |\\n|---|---|\\n| `x` | 1 < 2 |"))
    <h2>E1</h2>
    <table><thead><tr><th>a</th><th>b</th></tr></thead><tbody><tr><td><code>x</code></td><td>1 &lt; 2</td></tr></tbody></table>
    """
    images = images or {}
    out, para, lines = [], [], text.splitlines()

    def flush():
        if para:
            out.append(f"<p>{_inline(' '.join(para))}</p>")
            para.clear()
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            flush()
        elif line.startswith("#"):
            flush()
            level = min(len(line) - len(line.lstrip("#")) + 1, 4)        # the page's own title is the only h1
            out.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
        elif line.lstrip().startswith("|"):
            flush()
            rows = []
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            body = [r for r in rows[1:] if not all(re.fullmatch(r":?-+:?", c) for c in r)]
            head = "".join(f"<th>{_inline(c)}</th>" for c in rows[0])
            tbody = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in body)
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{tbody}</tbody></table>")
            continue
        elif re.match(r"\s*[-*] ", line):
            flush()
            items = []
            while i < len(lines) and re.match(r"\s*[-*] ", lines[i]):
                item = re.sub(r"^\s*[-*] ", "", lines[i])
                items.append(f"<li>{_inline(item)}</li>")
                i += 1
            out.append("<ul>" + "".join(items) + "</ul>")
            continue
        elif re.fullmatch(r"\s*(!\[[^\]]*\]\([^)]+\)\s*)+", line):
            flush()
            for alt, path in re.findall(r"!\[([^\]]*)\]\(([^)]+)\)", line):
                if path in images:
                    out.append(_figure(images[path], alt))
        else:
            para.append(line.strip())
        i += 1
    flush()
    return "\n".join(out)


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _figure(uri: str, caption: str) -> str:
    return f'<figure><img src="{uri}" alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}</figcaption></figure>'


def _gain(value) -> str:
    return "—" if value is None else f"{value:.3f}"


def _lattice_section(skill_file: Path) -> str:
    from .abstraction import load_skill
    from .rules import to_text
    gp = load_skill(skill_file)
    parts = [f"<h3>{html.escape(gp.name or skill_file.stem)} <small>({html.escape(skill_file.name)})</small></h3>"]
    g = gp.lattice()
    rows = "".join(
        f"<tr><td>{html.escape(n)}</td><td>{d['level']}</td><td>{html.escape(', '.join(d['policies']))}</td>"
        f"<td>{d['abstract_states']}</td><td>{d['added']}</td><td>{_gain(d['gain'])}</td></tr>"
        for n, d in g.nodes(data=True))
    parts.append("<table><thead><tr><th>node</th><th>level</th><th>policies</th><th>abstract states</th>"
                 f"<th>its own</th><th>utility gain</th></tr></thead><tbody>{rows}</tbody></table>")
    own = {"top": list(gp.states)} | {n.id: list(n.states) for n in gp.levels}
    for node, states in own.items():
        body = "".join(f"<tr><td>{html.escape(b.id)}</td><td>{html.escape(str(b.action) if b.action else 'goal')}</td>"
                       f"<td><code>{html.escape(to_text(gp.ruleset.rules[b.id]))}</code></td></tr>"
                       for b in states if b.id in gp.ruleset.rules)
        parts.append(f"<details><summary>node {html.escape(node)}: {len(states)} abstract states and their rules"
                     f"</summary><table><thead><tr><th>state</th><th>action</th><th>rule</th></tr></thead>"
                     f"<tbody>{body}</tbody></table></details>")
    return "\n".join(parts)


def write_report(folder, out=None) -> Path:
    """Write ``report.html``: every table, curve, region and lattice node of one output folder, on one page.

    Parameters
    ----------
    folder : str or os.PathLike
        An output folder of ``polhom run``, ``reuse``, ``lifelong``, ``hierarchy`` or
        ``chores`` (it holds ``results.json``).
    out : str or os.PathLike, optional
        Where to write (default ``folder/report.html``), atomically.

    Returns
    -------
    pathlib.Path
        The report.

    Raises
    ------
    ParameterError
        ``folder`` is not an output folder (no ``results.json``), naming it.

    Examples
    --------
    >>> import tempfile, json, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "results.json").write_text(json.dumps({"experiment": "E1", "seed": 0, "runs": 1}))
    >>> _ = (d / "results.md").write_text("# E1\\n\\nA table:\\n\\n| a |\\n|---|\\n| 1 |\\n")
    >>> p = write_report(d)
    >>> p.name, "<table>" in p.read_text(), "http" in p.read_text().replace("http-equiv", "")
    ('report.html', True, False)
    """
    folder = Path(folder)
    if not (folder / "results.json").is_file():
        raise ParameterError(f"folder: expected an output folder of polhom run, reuse, lifelong, hierarchy or chores "
                             f"(with results.json), got {str(folder)!r}")
    results = read_json(folder / "results.json", ParameterError)
    md = (folder / "results.md").read_text(encoding="utf-8") if (folder / "results.md").is_file() else ""
    pngs = sorted(p for p in folder.rglob("*.png") if p.is_file())
    uris = {str(p.relative_to(folder)): _data_uri(p) for p in pngs}
    shown = set()
    title = f"{results.get('experiment', 'polhom')}: {folder.name}"
    parts = [f"<h1>{html.escape(title)}</h1>"]
    command = folder / COMMAND_FILE
    cmd = command.read_text(encoding="utf-8").strip() if command.is_file() else None
    parts.append("<h2>Command and settings</h2>"
                 + (f"<pre>{html.escape(cmd)}</pre>" if cmd else "<p>The command was not recorded in this folder.</p>"))
    settings = {k: v for k, v in results.items() if isinstance(v, (str, int, float, bool)) or k in ("learner", "seconds")}
    parts.append("<table><tbody>" + "".join(f"<tr><th>{html.escape(k)}</th><td><code>{html.escape(json.dumps(v))}</code>"
                                             f"</td></tr>" for k, v in settings.items()) + "</tbody></table>")
    if md:
        referenced = set(re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md))
        shown |= referenced & set(uris)
        parts.append("<h2>Results</h2>" + render_markdown(md, uris))
    curves = [k for k in uris if Path(k).name.startswith("curves_") and k not in shown]
    if curves:
        parts.append("<h2>Learning curves</h2><p>Mean greedy return over runs with its 95% bootstrap interval.</p>"
                     + "".join(_figure(uris[k], Path(k).stem) for k in curves))
        shown |= set(curves)
    skills = sorted(p for p in (folder / "general").glob("*.json")) if (folder / "general").is_dir() else []
    if skills:
        parts.append("<h2>General policies: the lattice, each node's rules, the covered regions</h2>")
        for s in skills:
            parts.append(_lattice_section(s))
            for k in [k for k in uris if k.startswith(f"general/{s.stem}_") and k not in shown]:
                parts.append(_figure(uris[k], Path(k).stem))
                shown.add(k)
    rest = [k for k in uris if k not in shown]
    if rest:
        parts.append("<h2>Other figures</h2>" + "".join(_figure(uris[k], k) for k in rest))
    parts.append("<h2>All results (results.json)</h2><details><summary>show</summary><pre>"
                 + html.escape(json.dumps(results, indent=1, ensure_ascii=False)) + "</pre></details>")
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; style-src 'unsafe-inline'\">"
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>\n" + "\n".join(parts)
            + "\n</body></html>\n")
    target = Path(out) if out is not None else folder / "report.html"
    atomic_write_text(target, page)
    return target
