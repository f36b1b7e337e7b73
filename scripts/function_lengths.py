#!/usr/bin/env python3
"""Lists C++ functions (and lambdas at namespace level) longer than a limit, by counting the lines
between a definition's opening brace and its matching close. A heuristic over the text: comments,
strings and character literals are skipped; a brace opens a function body when the code before it
ends with ')' plus qualifiers (const, noexcept, override, -> type, a constructor's initializers).
Usage: scripts/function_lengths.py [--limit N] [paths...]   (default: engine apps, limit 100)
Exit 1 when a function exceeds the limit."""
import argparse
import pathlib
import re
import sys

SIGNATURE_END = re.compile(r"\)\s*(const|noexcept|override|final|mutable|\s|->\s*[\w:<>,&*\s]+)*$")
NOT_FUNCTION = re.compile(r"^\s*(if|for|while|switch|catch|else|do|return)\b|[=\[]\s*$|\b(if|for|while|switch|catch)\s*\(")


def strip(text):
    """Blanks comments, strings and character literals, keeping newlines."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i)); i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif text.startswith('R"(', i):
            j = text.find(')"', i + 3)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j])); i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(" " * (j + 1 - i)); i = j + 1
        else:
            out.append(c); i += 1
    return "".join(out)


def functions(path):
    text = strip(path.read_text(errors="replace"))
    stack = []  # (is_function, start_line, name)
    line, segment_start = 1, 0
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        elif c == "{":
            before = text[segment_start:i]
            head = before.strip().split("\n")[-1] if before.strip() else ""
            flat = " ".join(before.split())
            is_fn = (not any(f for f, _, _ in stack)) and bool(SIGNATURE_END.search(flat)) and not NOT_FUNCTION.search(flat[-200:])
            if not is_fn and not any(f for f, _, _ in stack) and re.search(r"\)\s*:\s*[\w:]+[({]", flat):
                is_fn = True  # constructor with an initializer list
            name = re.findall(r"([\w:~]+)\s*\(", flat)
            stack.append((is_fn, line, name[0] if name else head[:40]))
            segment_start = i + 1
        elif c == "}":
            if stack:
                is_fn, start, name = stack.pop()
                if is_fn:
                    yield name, start, line - start + 1
            segment_start = i + 1
        elif c == ";":
            segment_start = i + 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=int, default=100)
    ap.add_argument("paths", nargs="*", default=["engine", "apps"])
    a = ap.parse_args()
    long = []
    for root in a.paths:
        for p in sorted(pathlib.Path(root).rglob("*")):
            if p.suffix in (".cpp", ".hpp", ".h"):
                for name, start, n in functions(p):
                    if n > a.limit:
                        long.append((n, f"{p}:{start}", name))
    for n, where, name in sorted(long, reverse=True):
        print(f"{n:5d}  {where}  {name}")
    return 1 if long else 0


if __name__ == "__main__":
    sys.exit(main())
