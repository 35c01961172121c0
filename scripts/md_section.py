#!/usr/bin/python3
"""Replaces one `## ` section of a Markdown file (or appends it), keeping the others.

usage: md_section.py FILE "## Title" < new_section_text
The new text must start with the same `## Title` line; the old section runs from
its title to the next `## ` line (or the end).
"""
import os
import sys

path, title = sys.argv[1], sys.argv[2].strip()
new = sys.stdin.read().rstrip("\n") + "\n"
if not new.startswith(title + "\n"):
    sys.exit(f"md_section: the new text must start with '{title}'")
old = open(path).read().splitlines(keepends=True) if os.path.exists(path) else []
out, i, placed = [], 0, False
while i < len(old):
    if old[i].rstrip("\n") == title:
        i += 1
        while i < len(old) and not old[i].startswith("## "):
            i += 1
        if out and out[-1].strip():
            out.append("\n")
        out.append(new + ("\n" if i < len(old) else ""))
        placed = True
        continue
    out.append(old[i])
    i += 1
if not placed:
    if out and out[-1].strip():
        out.append("\n")
    out.append(new)
text = "".join(out)
if not text.endswith("\n"):
    text += "\n"
open(path, "w").write(text)
