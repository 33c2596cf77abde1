#!/usr/bin/env python3
"""The documentation stays inside the repository and its links resolve.

  check_links.py SOURCE_DIR                      links and outside references (unit.docs.links)
  check_links.py SOURCE_DIR --catalog ARMADA     the catalog table of docs/architecture.md equals
                                                 `ARMADA catalog --followers 4` (unit.docs.catalog)

Links: every relative Markdown link in README.md and docs/**/*.md — inline `[text](target)`,
images, and reference definitions `[id]: target` — must name a file or folder of the
repository, and a `#anchor` must name a heading of the target file (GitHub's heading ids:
lower case, punctuation dropped, spaces as hyphens, -1, -2, ... for repeats). Links inside
code spans and fenced code blocks are not links. Absolute URLs (http:, https:, mailto:) are
not checked.

Outside references: no tracked file (git ls-files; without git, every file under SOURCE_DIR
but .git) other than this script contains the two strings in FORBIDDEN, which pointed at
material outside the repository.

Exit 0 when everything holds; 1 with one line per problem otherwise (FILE:LINE: ...).
"""
import argparse
import os
import re
import subprocess
import sys
import unicodedata

# Written split so that this script does not match itself; it is excluded anyway.
FORBIDDEN = ["../" + "shared", "/work/" + "shared"]
# Link targets that are announced but not in the repository yet: they may be missing, and
# are checked like any other file once they exist.
PENDING = {
}
CATALOG_BEGIN = "<!-- BEGIN armada catalog --followers 4 -->"
CATALOG_END = "<!-- END armada catalog --followers 4 -->"

SELF = os.path.abspath(__file__)


def repo_files(root):
    """Tracked files (relative paths), or every file when this is not a git checkout."""
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z"], capture_output=True, check=True).stdout
        files = [f for f in out.decode("utf-8", "surrogateescape").split("\0") if f]
        if files:
            return files
    except (OSError, subprocess.CalledProcessError):
        pass
    files = []
    for d, dirs, names in os.walk(root):
        dirs[:] = [x for x in dirs if x != ".git" and not x.startswith("build")]
        for n in names:
            files.append(os.path.relpath(os.path.join(d, n), root))
    return files


def slug(text, seen):
    """GitHub's id for a heading `text`; `seen` counts ids already given in the file."""
    t = re.sub(r"<[^>]+>", "", text)                      # inline HTML
    t = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", t)      # links: their text
    t = t.replace("`", "").strip().lower()
    out = []
    for ch in t:
        cat = unicodedata.category(ch)
        if ch in " -_" or cat[0] in "LN" or cat == "Mn":
            out.append("-" if ch == " " else ch)
    s = "".join(out)
    n = seen.get(s, 0)
    seen[s] = n + 1
    return s if n == 0 else f"{s}-{n}"


FENCE = re.compile(r"^\s*(```|~~~)")


def strip_code(line):
    """The line with code spans blanked (same length, so columns stay)."""
    return re.sub(r"(`+)(.+?)\1", lambda m: " " * len(m.group(0)), line)


def headings(path):
    ids, seen, fenced = set(), {}, False
    with open(path, encoding="utf-8") as f:
        for line in f:
            if FENCE.match(line):
                fenced = not fenced
                continue
            if fenced:
                continue
            m = re.match(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if m:
                ids.add(slug(m.group(2), seen))
            for a in re.finditer(r"<a\s+(?:name|id)=\"([^\"]+)\"", line):
                ids.add(a.group(1))
    return ids


INLINE = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
REFDEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")


def links(path):
    """(line number, target) of every link outside code."""
    fenced = False
    with open(path, encoding="utf-8") as f:
        for no, line in enumerate(f, 1):
            if FENCE.match(line):
                fenced = not fenced
                continue
            if fenced:
                continue
            text = strip_code(line)
            for m in INLINE.finditer(text):
                yield no, m.group(1)
            m = REFDEF.match(text)
            if m:
                yield no, m.group(1)


def check_links(root, files):
    problems = []
    tracked = set(files)
    dirs = set()
    for f in files:
        d = os.path.dirname(f)
        while d:
            dirs.add(d)
            d = os.path.dirname(d)
    docs = [f for f in files if f == "README.md" or (f.startswith("docs/") and f.endswith(".md"))]
    anchors = {}
    for doc in sorted(docs):
        for no, target in links(os.path.join(root, doc)):
            if not target or re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target):
                continue  # empty, or an absolute URL (http:, mailto:, ...)
            where = f"{doc}:{no}"
            path, _, anchor = target.partition("#")
            if path:
                rel = os.path.normpath(path.lstrip("/") if path.startswith("/")
                                       else os.path.join(os.path.dirname(doc), path))
                rel = rel.replace(os.sep, "/")
                if rel.startswith("../") or rel == "..":
                    problems.append(f"{where}: link '{target}' leaves the repository")
                    continue
                exists = rel in tracked or rel in dirs or rel == "."
                if not exists:
                    if rel in PENDING and not os.path.exists(os.path.join(root, rel)):
                        continue
                    problems.append(f"{where}: link '{target}': no file or folder '{rel}' in the repository")
                    continue
            else:
                rel = doc
            if anchor:
                if not rel.endswith(".md") or rel in dirs:
                    continue  # anchors into source files (#L10) are GitHub's, not headings
                if rel not in anchors:
                    anchors[rel] = headings(os.path.join(root, rel))
                if anchor not in anchors[rel]:
                    problems.append(f"{where}: link '{target}': no heading '#{anchor}' in {rel}")
    return problems, len(docs)


def check_outside(root, files):
    problems = []
    needles = [s.encode() for s in FORBIDDEN]
    for f in files:
        p = os.path.join(root, f)
        if os.path.abspath(p) == SELF or not os.path.isfile(p):
            continue
        with open(p, "rb") as fh:
            data = fh.read()
        for n in needles:
            at = data.find(n)
            if at >= 0:
                line = data.count(b"\n", 0, at) + 1
                problems.append(f"{f}:{line}: refers outside the repository ('{n.decode()}')")
    return problems


def check_catalog(root, armada):
    doc = os.path.join(root, "docs", "architecture.md")
    text = open(doc, encoding="utf-8").read()
    if CATALOG_BEGIN not in text or CATALOG_END not in text:
        return [f"docs/architecture.md: the markers {CATALOG_BEGIN} ... {CATALOG_END} are missing"]
    shown = text.split(CATALOG_BEGIN, 1)[1].split(CATALOG_END, 1)[0].strip()
    r = subprocess.run([armada, "catalog", "--followers", "4"], capture_output=True, text=True)
    if r.returncode != 0:
        return [f"{armada} catalog --followers 4 failed ({r.returncode}): {r.stderr.strip()}"]
    if shown != r.stdout.strip():
        return ["docs/architecture.md: the catalog table differs from `armada catalog --followers 4`; "
                "paste the command's output between the markers"]
    return []


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("root")
    p.add_argument("--catalog", metavar="ARMADA", help="check the catalog table against this armada binary")
    a = p.parse_args()
    root = os.path.abspath(a.root)
    if a.catalog:
        problems = check_catalog(root, a.catalog)
        summary = "the catalog table of docs/architecture.md equals `armada catalog --followers 4`"
    else:
        files = repo_files(root)
        problems, n = check_links(root, files)
        problems += check_outside(root, files)
        summary = f"{n} Markdown files: every relative link resolves; {len(files)} files: none refers outside the repository"
    for line in problems:
        print("FAIL " + line)
    if problems:
        print(f"{len(problems)} problem(s)")
        return 1
    print("ok   " + summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
