#!/usr/bin/env python3
"""Every C and C++ source of the project is in the house layout (.clang-format at the root).

Lists the sources (git ls-files in a checkout; else every .c/.cpp/.h/.hpp below the root) and
runs clang-format on each with the root's .clang-format; a file it would change is an error
naming the file and its first differing line (fix: `clang-format -i FILE`). Without
clang-format (Debian clang-format, installed by tools/setup) it fails and says so.

  format_check.py [ROOT]       check the tree (default: the repository holding this script)
  format_check.py --selftest   prove it fails on a misformatted file and passes a formatted one
Exit 0: every file formatted; 1: a file is not (each named) or clang-format is missing; 2: usage.
"""
import os
import shutil
import subprocess
import sys
import tempfile

SUFFIXES = (".c", ".cpp", ".h", ".hpp")
SKIP = ("tests/fuzz/corpus/",)


def sources(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files"], capture_output=True, text=True, check=True).stdout
        files = out.split("\n")
    except (OSError, subprocess.CalledProcessError):
        files = [os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root)
                 if "/build" not in d and "/." not in d for f in fs]
    return sorted(f for f in files if f.endswith(SUFFIXES) and not f.startswith(SKIP))


def check(root, files, clang_format):
    style = "--style=file:" + os.path.join(root, ".clang-format")
    bad = []
    for rel in files:
        path = os.path.join(root, rel)
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        r = subprocess.run([clang_format, style, "--assume-filename=" + path, path], capture_output=True, text=True)
        if r.returncode != 0:
            bad.append(f"{rel}: clang-format failed: {r.stderr.strip()}")
            continue
        if r.stdout != text:
            a, b = text.split("\n"), r.stdout.split("\n")
            line = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
            bad.append(f"{rel}:{line + 1}: not in the house layout (clang-format -i {rel})")
    return bad


def find_clang_format():
    exe = shutil.which("clang-format")
    if exe is None:
        print("format_check: clang-format is missing (Debian package clang-format; tools/setup installs it)")
    return exe


def selftest():
    exe = find_clang_format()
    if exe is None:
        return 1
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    d = tempfile.mkdtemp(prefix="format-check-")
    shutil.copy(os.path.join(here, ".clang-format"), d)
    with open(os.path.join(d, "good.cpp"), "w") as f:
        f.write("int add(int a, int b) { return a + b; }\n")
    with open(os.path.join(d, "bad.cpp"), "w") as f:
        f.write("int add(int a,int b){return a+b;}\n")
    good, bad = check(d, ["good.cpp"], exe), check(d, ["bad.cpp"], exe)
    ok = not good and len(bad) == 1 and bad[0].startswith("bad.cpp:1: not in the house layout")
    print(("ok" if ok else "FAIL") + f": formatted file {good or 'passes'}, misformatted file {bad}")
    return 0 if ok else 1


def main(argv):
    if argv[1:] == ["--selftest"]:
        return selftest()
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        print("usage: format_check.py [ROOT] | --selftest", file=sys.stderr)
        return 2
    root = argv[1] if len(argv) == 2 else os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    exe = find_clang_format()
    if exe is None:
        return 1
    files = sources(root)
    bad = check(root, files, exe)
    for b in bad:
        print("format_check: " + b)
    print(f"format_check: {len(files)} sources, {len(bad)} not in the house layout")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
