"""A tiny document model, written out as Markdown and as HTML.

The report is built once as a list of blocks (headings, paragraphs, tables, figures) and
rendered twice, so the two formats always say the same thing.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field


@dataclass
class Document:
    title: str
    blocks: list = field(default_factory=list)

    def heading(self, text: str, level: int = 2):
        self.blocks.append(("h", level, text))

    def para(self, text: str):
        self.blocks.append(("p", text))

    def bullets(self, items):
        self.blocks.append(("ul", list(items)))

    def table(self, header, rows, caption: str | None = None):
        self.blocks.append(("table", list(header), [list(r) for r in rows], caption))

    def figure(self, path: str, caption: str):
        self.blocks.append(("img", path, caption))

    # -- output -----------------------------------------------------------------------
    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif kind == "p":
                out += [b[1], ""]
            elif kind == "ul":
                out += [f"- {item}" for item in b[1]] + [""]
            elif kind == "table":
                _, header, rows, caption = b
                if caption:
                    out += [f"*{caption}*", ""]
                out.append("| " + " | ".join(map(str, header)) + " |")
                out.append("|" + "---|" * len(header))
                out += ["| " + " | ".join(map(str, r)) + " |" for r in rows]
                out.append("")
            elif kind == "img":
                out += [f"![{b[2]}]({b[1]})", "", f"*{b[2]}*", ""]
        return "\n".join(out)

    def html(self) -> str:
        e = html.escape
        out = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'>",
               f"<title>{e(self.title)}</title>",
               "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto;"
               "line-height:1.4}table{border-collapse:collapse;margin:1em 0}"
               "td,th{border:1px solid #bbb;padding:.2em .5em;text-align:right}"
               "th{background:#eee}img{max-width:100%}figcaption{font-style:italic}"
               "pre{background:#f4f4f4;padding:.5em}</style></head><body>",
               f"<h1>{e(self.title)}</h1>"]
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out.append(f"<h{b[1]}>{e(b[2])}</h{b[1]}>")
            elif kind == "p":
                out.append(f"<p>{_inline(b[1])}</p>")
            elif kind == "ul":
                out.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in b[1]) + "</ul>")
            elif kind == "table":
                _, header, rows, caption = b
                cap = f"<caption>{e(caption)}</caption>" if caption else ""
                head = "".join(f"<th>{e(str(h))}</th>" for h in header)
                body = "".join("<tr>" + "".join(f"<td>{_inline(str(c))}</td>" for c in r)
                               + "</tr>" for r in rows)
                out.append(f"<table>{cap}<tr>{head}</tr>{body}</table>")
            elif kind == "img":
                out.append(f"<figure><img src='{e(b[1])}' alt='{e(b[2])}'>"
                           f"<figcaption>{e(b[2])}</figcaption></figure>")
        out.append("</body></html>")
        return "\n".join(out)


def _inline(text: str) -> str:
    """Escape, then render **bold** and `code` as Markdown writes them."""
    import re
    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", t)
