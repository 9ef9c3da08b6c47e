#!/usr/bin/env bash
# The house targets of the code base, measured (docs/DESIGN.md): the longest functions (a
# function over 160 lines fails), the longest source files under engine/ and stages/ (over 500 lines fails)
# and, per akf parameter, the source files that name it (over 4 fails). Prints each table and
# exits 1 when a target is missed; --report prints the same without failing.
#
#   bash scripts/house.sh [--report]
set -euo pipefail
cd "$(dirname "$0")/.."
strict=1
[ "${1:-}" = --report ] && strict=0
python3 - "$strict" <<'PY'
import glob, re, sys
strict = sys.argv[1] == "1"
sources = sorted(f for pat in ("include/**/*.hpp", "include/**/*.h", "engine/**/*.cpp",
                               "engine/**/*.hpp", "stages/**/*.cpp",
                               "stages/**/*.hpp", "analysis/**/*.cpp", "analysis/**/*.hpp",
                               "bindings/**/*.cpp", "apps/**/*.cpp", "apps/**/*.hpp",
                               "plugins/**/*.cpp", "plugins/**/*.hpp")
                 for f in glob.glob(pat, recursive=True))

def code_of(text):
    # Comments, strings and characters blanked, line breaks kept, so braces and lines count.
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)

# A function body: a '{' at namespace or class level whose head (the text since the last ';',
# '{' or '}') has a parameter list and is not a class, struct, enum, namespace or initialiser.
functions = []
for f in sources:
    code = code_of(open(f, encoding="utf-8").read())
    stack, head_start = [], 0  # per open brace: is it a function body, its line
    line = 1
    for i, c in enumerate(code):
        if c == "\n":
            line += 1
        elif c == "{":
            head = code[head_start:i]
            in_function = any(s[0] for s in stack)
            is_function = (not in_function and ")" in head and
                           not re.search(r"\b(class|struct|enum|namespace|union)\b", head) and
                           not re.search(r"=\s*$", head) and
                           not re.search(r"\b(if|for|while|switch|catch)\s*\(", head))
            stack.append((is_function, line, head))
            head_start = i + 1
        elif c == "}":
            if stack:
                is_function, start, head = stack.pop()
                if is_function:
                    name = re.findall(r"([~\w:<>]+)\s*\(", head)
                    functions.append((line - start + 1, f, start, name[0] if name else "?"))
            head_start = i + 1
        elif c == ";":
            head_start = i + 1

failed = False
functions.sort(reverse=True)
print("longest functions (target: at most 160 lines)")
for n, f, start, name in functions[:8]:
    mark = " OVER" if n > 160 else ""
    failed |= n > 160
    print("  %5d  %s:%d %s%s" % (n, f, start, name, mark))

print("longest source files under engine/ and stages/ (target: at most 500 lines)")
lengths = sorted(((sum(1 for _ in open(f, encoding="utf-8")), f) for f in sources
                  if f.startswith(("engine/", "stages/"))), reverse=True)
for n, f in lengths[:8]:
    mark = " OVER" if n > 500 else ""
    failed |= n > 500
    print("  %5d  %s%s" % (n, f, mark))

# The akf parameters, from their declarations; a name as a whole word in the code (strings and
# comments left out), except one-letter names, counted as akf_params::X or a member .X / X_.
decl = open("include/driftflow/akf_psr.hpp", encoding="utf-8").read()
block = decl[decl.index("inline constexpr const ParamSpec* all[]"):]
names = re.findall(r"&(\w+)", block[:block.index("};")])
print("source files naming each akf parameter (target: at most 4)")
for name in names:
    pat = (re.compile(r"\b%s\b" % name) if len(name) > 1 else
           re.compile(r"(akf_params::%s\b|[.>]%s\b(?!\s*\()|\b%s_\b)" % (name, name, name)))
    files = [f for f in sources if pat.search(code_of(open(f, encoding="utf-8").read()))]
    mark = " OVER" if len(files) > 4 else ""
    failed |= len(files) > 4
    print("  %-12s %2d  %s%s" % (name, len(files), " ".join(files) if len(files) <= 4 else
                                 " ".join(files[:4]) + " ...", mark))
sys.exit(1 if failed and strict else 0)
PY
