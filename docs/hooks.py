"""MkDocs hooks of the rac docs site (mkdocs.yml: ``hooks: [docs/hooks.py]``).

- ``on_config``: every top-level page of docs/ that the nav does not list (the guides other
  work adds: arm.md, task_space.md, adaptation.md, faults.md, ...) is added under "Guides",
  titled by its first heading, so that no page is left out of the site.
- ``on_page_markdown``:
  - ``api/cpp.md``: the ``<!-- cpp-api -->`` marker becomes the C++ API reference, generated
    from the header comments of cpp/include/rac (:func:`cpp_api_markdown`);
  - ``changelog.md``: the ``<!-- changelog -->`` marker becomes CHANGELOG.md;
  - ``tutorials/*.md``: the tutorial is executed while the site is built: its ```python
    blocks run in order in one fresh namespace, in a temporary folder, and each block is
    followed by what it printed and the figures it left open (embedded PNG). A block that
    raises stops the build with the page and block named.
"""

from __future__ import annotations

import base64
import contextlib
import io
import os
import re
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FENCE = re.compile(r"^```([\w+-]*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)


# ---- nav ------------------------------------------------------------------------------------

def _nav_paths(nav) -> set:
    out = set()
    for item in nav or []:
        if isinstance(item, dict):
            for v in item.values():
                out |= _nav_paths(v) if isinstance(v, list) else {v}
        elif isinstance(item, str):
            out.add(item)
    return out


def _title(path: Path) -> str:
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    return path.stem.replace("_", " ")


def on_config(config, **kwargs):
    docs = Path(config["docs_dir"])
    listed = _nav_paths(config["nav"])
    spec = config.get("exclude_docs")

    def excluded(name: str) -> bool:
        return bool(spec is not None and hasattr(spec, "match_file") and spec.match_file(name))

    extra = [p for p in sorted(docs.glob("*.md")) if p.name not in listed and not excluded(p.name)]
    if extra:
        for item in config["nav"]:
            if isinstance(item, dict) and "Guides" in item:
                item["Guides"].extend({_title(p): p.name} for p in extra)
                break
        else:
            config["nav"].append({"Guides": [{_title(p): p.name} for p in extra]})
    return config


# ---- C++ API from the headers ------------------------------------------------------------------

def _esc(text: str) -> str:
    """Header prose as Markdown text: code spans (`...`) kept, everything else literal."""
    def lit(t: str) -> str:
        return (t.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace("*", r"\*")
                .replace("_", r"\_").replace("[", r"\[").replace("]", r"\]").replace("`", r"\`"))

    parts = text.split("`")
    if len(parts) % 2 == 0:  # an unpaired backtick: no code spans at all
        return lit(text).replace("|", r"\|")
    for k in range(0, len(parts), 2):  # outside code spans
        parts[k] = lit(parts[k])
    return "`".join(parts).replace("|", r"\|")


_DECL_NAME = re.compile(r"(?:struct|class|enum class|enum|using|namespace)\s+(\w+)|(\w+)\s*(?:\(|=|;|\{|$)")
_SCOPE = re.compile(r"^\s*(?:template\s*<[^>]*>\s*)?(struct|class|enum class)\s+(\w+)")


def parse_header(text: str) -> dict:
    """Header comment, documented declarations (``///`` above) and documented members
    (``///<`` after) of one header."""
    lines = text.splitlines()
    head = []
    for ln in lines:
        if ln.startswith("//"):
            head.append(ln[2:].removeprefix(" ") if not ln.startswith("///") else ln[3:].strip())
        elif ln.strip() == "" and not head:
            continue
        else:
            break
    items, members = [], {}
    doc: list[str] = []
    scope = None
    i = 0
    while i < len(lines):
        ln = lines[i]
        s = ln.strip()
        m = _SCOPE.match(ln)
        if m:
            scope = m.group(2)
        if s.startswith("///") and not s.startswith("///<"):
            doc.append(s[3:].strip())
            i += 1
            continue
        if "///<" in ln and scope:
            code, _, comment = ln.partition("///<")
            code = code.strip().rstrip(",;").strip()
            if code:
                members.setdefault(scope, []).append((code, comment.strip()))
        if doc and s and not s.startswith("//"):
            decl = [s]
            j = i
            while not re.search(r"[{;]\s*$|\)\s*(const\s*)?(noexcept\s*)?$", decl[-1]) and j + 1 < len(lines) and len(decl) < 6:
                j += 1
                decl.append(lines[j].strip())
            d = " ".join(decl)
            d = re.sub(r"\s*\{.*$", "", d).rstrip(";").strip()
            items.append((d, " ".join(doc)))
            doc = []
        elif not s.startswith("///"):
            doc = [] if s else doc
        i += 1
    return {"head": "\n".join(head).strip("\n"), "items": items, "members": members}


def cpp_api_markdown(root: Path = ROOT) -> str:
    """The C++ API page: per header, its header comment (the formula or recursion it
    implements) and every documented declaration and member."""
    inc = root / "cpp" / "include"
    headers = sorted(inc.rglob("*.hpp"), key=lambda p: (p.parent != inc / "rac", str(p)))
    out = []
    for h in headers:
        rel = h.relative_to(inc).as_posix()
        info = parse_header(h.read_text(encoding="utf-8"))
        out.append(f"## `{rel}`\n")
        if info["head"]:
            out.append("```text\n" + info["head"] + "\n```\n")
        if info["items"]:
            out += [f"- `{decl}`: {_esc(doc)}" for decl, doc in info["items"]]
            out.append("")
        for scope, mem in info["members"].items():
            out.append(f"**`{scope}` members**\n\n| member | meaning |\n|---|---|")
            out += [f"| `{code.replace('|', '&#124;')}` | {_esc(doc)} |" for code, doc in mem]
            out.append("")
    return "\n".join(out) + "\n"


# ---- tutorials ------------------------------------------------------------------------------------

def run_python_blocks(markdown: str, where: str) -> str:
    """Run the ```python blocks of ``markdown`` in one namespace; return the markdown with
    each block's printed output and open figures inserted after it."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns: dict = {"__name__": "__main__"}
    pieces, last = [], 0
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="rac-docs-") as tmp:
        os.chdir(tmp)
        try:
            for k, m in enumerate(FENCE.finditer(markdown)):
                pieces.append(markdown[last:m.end()])
                last = m.end()
                if m.group(1) != "python":
                    mark = re.search(r"<!--\s*test-file:\s*(\S+)\s*-->\s*$", markdown[:m.start()].rstrip("\n"))
                    if mark:  # a file the next blocks read (a URDF, a TOML file)
                        with open(mark.group(1), "w", encoding="utf-8") as fh:
                            fh.write(m.group(2))
                    continue
                buf = io.StringIO()
                t0 = time.perf_counter()
                try:
                    with contextlib.redirect_stdout(buf):
                        exec(compile(m.group(2), f"{where} (block {k + 1})", "exec"), ns)
                except Exception as exc:
                    raise RuntimeError(f"{where}: python block {k + 1} raised:\n{traceback.format_exc()}") from exc
                extra = []
                text = buf.getvalue().rstrip()
                if text:
                    extra.append("```text\n" + text + "\n```")
                for num in plt.get_fignums():
                    png = io.BytesIO()
                    plt.figure(num).savefig(png, format="png", dpi=80)
                    data = base64.b64encode(png.getvalue()).decode()
                    extra.append(f"![figure {num} drawn by the block above](data:image/png;base64,{data})")
                plt.close("all")
                dt = time.perf_counter() - t0
                if extra:
                    pieces.append(f"\n\n*Output (run when the site was built, {dt:.1f} s):*\n\n" + "\n\n".join(extra))
        finally:
            os.chdir(cwd)
    pieces.append(markdown[last:])
    return "".join(pieces)


def on_page_markdown(markdown, page, config, files, **kwargs):
    src = page.file.src_uri
    if src == "api/cpp.md":
        return markdown.replace("<!-- cpp-api -->", cpp_api_markdown())
    if src == "changelog.md":
        text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
        text = re.sub(r"^# .*\n", "", text, count=1)
        return markdown.replace("<!-- changelog -->", text)
    if src.startswith("tutorials/"):
        return run_python_blocks(markdown, src)
    return markdown
