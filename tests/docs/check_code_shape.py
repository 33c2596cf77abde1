#!/usr/bin/env python3
"""The code keeps the shape docs/architecture.md promises (unit.code.shape):

  - no source file in libs/ or services/ is over MAX_FILE_LINES lines;
  - no function there is over MAX_FUNCTION_LINES lines: a function is a definition that
    opens at column 0 (a free function, or Class::method) or at column 2 (a member defined in
    its class), and ends at the first closing brace at the same column. Lambdas count toward
    the function that holds them; the text of raw string literals (embedded JS) is not C++;
  - the repository maps of README.md and docs/architecture.md name every library folder
    under libs/ (a folder with a CMakeLists.txt), and every libs/NAME they name exists;
  - no service name is written as a literal ("logger", "plant-", ...) in the libraries that
    know services (SERVICE_AWARE) outside the service-kind table
    (libs/core/include/armada/service_kind.hpp): a service is a typed service_id. The
    scenario's YAML keys and choices, which share some of these words, are not names.

  check_code_shape.py SOURCE_DIR [--self-test]

Exit 0 when everything holds; 1 with one line per problem (FILE:LINE: ...). --self-test
runs the function finder on built-in samples (one too long at each column) and fails if it
does not find them.
"""
import os
import re
import sys

MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 120
SOURCE_EXT = (".cpp", ".hpp", ".h", ".cc")
# A line that opens a function body: a signature (something, then "(... )" with optional
# qualifiers) ending in "{", or the "{" of a constructor's initialiser list.
SIG_END = re.compile(r"\)\s*(const\s*)?(noexcept\s*)?(override\s*)?(final\s*)?(->\s*[^{;]+)?\{\s*(//.*)?$")
NOT_FUNCTION = re.compile(r"^\s*(if|for|while|switch|catch|do|else|return|namespace|struct|class|enum|union|extern)\b")


def functions(lines, indent):
    """(name line, first line, last line) of each function body opened at `indent` columns."""
    pad = " " * indent
    out = []
    i = 0
    n = len(lines)
    while i < n:
        line = lines[i]
        body = line[indent:]
        is_start = (line.startswith(pad) and (indent == 0 or not line.startswith(pad + " ")) and body[:1].strip()
                    and not body.startswith(("//", "#", "}", "{")) and not NOT_FUNCTION.match(body))
        # The name and "(" are on the first line, with no "=" before them (not a variable).
        is_start = is_start and "(" in body and "=" not in body.split("(", 1)[0]
        if is_start:
            # the signature may span lines (each continuation indented more): find its end
            j = i
            while (j < n and j < i + 8 and not SIG_END.search(lines[j]) and not lines[j].split("//")[0].rstrip().endswith(";")
                   and (j == i or lines[j].startswith(pad + " "))):
                j += 1
            if j < n and j < i + 8 and SIG_END.search(lines[j]) and (j == i or lines[j].startswith(pad + " ")):
                if lines[j].rstrip().endswith("}"):  # one line
                    i = j + 1
                    continue
                k = j + 1
                while k < n and not (lines[k].startswith(pad + "}") and (indent == 0 or not lines[k].startswith(pad + " "))):
                    k += 1
                out.append((i + 1, i + 1, k + 1))
                i = k + 1
                continue
        i += 1
    return out


RAW_OPEN = re.compile(r'R"([^(\s]*)\(')


def without_raw_strings(lines):
    """The lines with the text of raw string literals (embedded JS, CSS, HTML) blanked: what
    they hold is not C++."""
    out, closing = [], None
    for line in lines:
        if closing is not None:
            if closing in line:
                out.append(" " * (line.index(closing) + len(closing)) + line[line.index(closing) + len(closing):])
                closing = None
            else:
                out.append("")
            continue
        m = RAW_OPEN.search(line)
        if m and (')' + m.group(1) + '"') not in line[m.end():]:
            closing = ')' + m.group(1) + '"'
        out.append(line)
    return out


def source_files(src, tops):
    """(path, path relative to src) of every C++ source under the folders `tops` of src."""
    for top in tops:
        for root, _, files in os.walk(os.path.join(src, top)):
            for f in sorted(files):
                if f.endswith(SOURCE_EXT):
                    path = os.path.join(root, f)
                    yield path, os.path.relpath(path, src)


def check_sources(src):
    problems = []
    for path, rel in source_files(src, ("libs", "services")):
        lines = open(path, encoding="utf-8").read().split("\n")
        if len(lines) - 1 > MAX_FILE_LINES:
            problems.append(f"{rel}:1: {len(lines) - 1} lines, at most {MAX_FILE_LINES}")
        code = without_raw_strings(lines)
        for indent in (0, 2):
            for at, a, b in functions(code, indent):
                length = b - a + 1
                if length > MAX_FUNCTION_LINES:
                    problems.append(f"{rel}:{at}: a function of {length} lines, at most {MAX_FUNCTION_LINES}: "
                                    f"{lines[at - 1].strip()[:80]}")
    return problems


SERVICE_AWARE = ("libs/services", "libs/scenario", "libs/app", "libs/replay", "libs/output", "services")
NAME_LITERAL = re.compile(r'"(leader|topology|logger|plant|follower|orchestrator)(-)?"')
# YAML vocabulary: keys and choices of the scenario format, and CLI choices.
VOCABULARY = re.compile(r'(allow_keys|as_choice|IsMember|has|optional)\(|\["(leader|plant|follower)"\]|sweep_links::')


def check_names(src):
    problems = []
    for path, rel in source_files(src, SERVICE_AWARE):
        for n, line in enumerate(open(path, encoding="utf-8"), 1):
            code = line.split("//")[0]
            if NAME_LITERAL.search(code) and not VOCABULARY.search(code):
                problems.append(f"{rel}:{n}: a service name written as a literal (use service_kind / service_id): {line.strip()[:90]}")
    return problems


def map_entries(text, heading):
    """The libs/NAME entries of the table under `heading` (up to the next heading)."""
    m = re.search(r"^#+ " + re.escape(heading) + r"\s*$(.*?)(?=^#+ |\Z)", text, re.M | re.S)
    if not m:
        return None
    return set(re.findall(r"^\|\s*`libs/([a-z_]+)`", m.group(1), re.M))


def check_maps(src):
    problems = []
    libs = {d for d in os.listdir(os.path.join(src, "libs")) if os.path.isfile(os.path.join(src, "libs", d, "CMakeLists.txt"))}
    for doc, heading in (("README.md", "Repository map"), ("docs/architecture.md", "Layers")):
        text = open(os.path.join(src, doc), encoding="utf-8").read()
        named = map_entries(text, heading)
        if named is None:
            problems.append(f"{doc}:1: no section '{heading}' with the repository map")
            continue
        for d in sorted(libs - named):
            problems.append(f"{doc}:1: the repository map ('{heading}') does not list libs/{d}")
        for d in sorted(named - libs):
            problems.append(f"{doc}:1: the repository map ('{heading}') lists libs/{d}, which is not a library folder")
    return problems


SAMPLE = """int short_one(int x) {
  return x;
}
void long_free_function(int x,
                        int z) {
  int y = 0;
%s}
struct s {
  int inline_one() const { return 1; }
  void long_member(int x) {
%s  }
};
"""


def self_test():
    body0 = "  y += 1;\n" * (MAX_FUNCTION_LINES + 5)
    body2 = "    x += 1;\n" * (MAX_FUNCTION_LINES + 5)
    lines = (SAMPLE % (body0, body2)).split("\n")
    f0 = [b - a + 1 for _, a, b in functions(lines, 0)]
    f2 = [b - a + 1 for _, a, b in functions(lines, 2)]
    ok = any(x > MAX_FUNCTION_LINES for x in f0) and any(x > MAX_FUNCTION_LINES for x in f2) and 3 in f0
    print(("ok" if ok else "FAIL") + f" self-test: column 0 lengths {f0}, column 2 lengths {f2}")
    flagged = [bool(NAME_LITERAL.search(c) and not VOCABULARY.search(c))
               for c in ('if (s.name == "logger") {', 'name.starts_with("plant-")', 'f.allow_keys({"leader", "graph"});')]
    print(("ok" if flagged == [True, True, False] else "FAIL") + f" self-test: name literals flagged {flagged} (want True, True, False)")
    ok = ok and flagged == [True, True, False]
    return ok


def main():
    src = sys.argv[1]
    if "--self-test" in sys.argv:
        return 0 if self_test() else 1
    problems = check_sources(src) + check_maps(src) + check_names(src)
    for p in problems:
        print(p)
    if not problems:
        print(f"ok: no file over {MAX_FILE_LINES} lines, no function over {MAX_FUNCTION_LINES}, repository maps complete, "
              "no service-name literal outside the service-kind table")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
