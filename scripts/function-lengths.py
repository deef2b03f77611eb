#!/usr/bin/env python3
"""Lists the C++ functions longer than a limit (lines from the opening to the closing brace).

    scripts/function-lengths.py [--limit 80] [--top N] [FILE|DIR ...]

Without paths it reads the tracked C++ sources of src, include, apps, python, tests, bench,
embedded and fuzz, generated files left out (a file whose first lines say "generated").
Exits 1 when a function is over the limit, so it serves as a test. The parser is a tokenizer, not a
compiler: it drops comments, strings (raw strings included) and character literals, and takes a
brace as a function's body when it stands at namespace or class scope and the declaration before
it has a parameter list. Lambdas and local classes count towards the function they are in.
"""
import argparse
import os
import re
import subprocess
import sys

KINDS = ('.cpp', '.hpp', '.h', '.cc', '.c')
DEFAULT_DIRS = ['src', 'include', 'apps', 'python', 'tests', 'bench', 'embedded', 'fuzz']
SCOPE = re.compile(r'\b(namespace|class|struct|union|enum)\b|extern\s*"C"')
# A declaration that opens a class or namespace, whatever follows its name (bases, macros).
SCOPE_HEAD = re.compile(r'^\s*(template\s*<[^{;]*>\s*)?(namespace|class|struct|union|enum)\b')


def strip(text):
    """The text with comments, strings and character literals blanked (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not text[i - 1].isalnum()):
            m = re.match(r'R"([^()\\ ]{0,16})\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = ')' + m.group(1) + '"'
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append('""' + re.sub(r'[^\n]', ' ', text[i + 2:j]))
            i = j
        elif c in '"\'':
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(' ')
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            out.append(c + ' ' * (min(j, n) - i - 1) + c)
            i = j + 1
        elif c == '#' and (i == 0 or text[i - 1] == '\n'):
            j = i
            while True:  # a preprocessor line, with its continuations
                k = text.find('\n', j)
                if k < 0:
                    k = n
                    break
                if text[k - 1] != '\\':
                    break
                j = k + 1
            out.append(re.sub(r'[^\n]', ' ', text[i:k]))
            i = k
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def functions(text):
    """(name, first line, line count) of each function body at namespace or class scope."""
    s = strip(text)
    found = []
    stack = []  # per open brace: 'scope', 'function' or 'data'
    header_start = 0
    i, n = 0, len(s)
    while i < n:
        c = s[i]
        if c == '{':
            if all(k == 'scope' for k in stack):
                header = s[header_start:i]
                if SCOPE_HEAD.match(header) or (
                        SCOPE.search(header) and '(' not in header.split('{')[-1].split('=')[0]):
                    kind = 'scope'
                elif '(' in header and not re.search(r'=\s*$', header):
                    kind = 'function'
                else:
                    kind = 'data'
                if kind == 'function':
                    depth, j = 1, i + 1
                    while j < n and depth:
                        depth += {'{': 1, '}': -1}.get(s[j], 0)
                        j += 1
                    first = s.count('\n', 0, i) + 1
                    last = s.count('\n', 0, j) + 1
                    name = re.findall(r'([~\w:]+)\s*\(', header)
                    found.append((name[0] if name else '?', first, last - first + 1))
                    i = j
                    header_start = i
                    continue
                stack.append(kind)
            else:
                stack.append('inner')
            header_start = i + 1
        elif c == '}':
            if stack:
                stack.pop()
            header_start = i + 1
        elif c == ';' or (c == ':' and s[i - 1] != ':' and s[i + 1:i + 2] != ':'
                          and re.search(r'\b(public|private|protected)\s*$', s[header_start:i])):
            header_start = i + 1
        i += 1
    return found


def tracked_sources(root):
    """The files git tracks (and untracked, not ignored) in DEFAULT_DIRS; outside a checkout,
    every C++ file there."""
    r = subprocess.run(['git', '-C', root, 'ls-files', '--cached', '--others',
                        '--exclude-standard', *DEFAULT_DIRS], capture_output=True, text=True)
    if r.returncode == 0:
        return [os.path.join(root, f) for f in r.stdout.split() if f.endswith(KINDS)]
    return [os.path.join(d, f) for top in DEFAULT_DIRS
            for d, _, fs in os.walk(os.path.join(root, top)) for f in fs if f.endswith(KINDS)]


def generated(text):
    return 'generated' in '\n'.join(text.splitlines()[:5]).lower()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('paths', nargs='*')
    ap.add_argument('--limit', type=int, default=80)
    ap.add_argument('--top', type=int, default=0, help='also list the N longest')
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    files = []
    for p in a.paths or []:
        if os.path.isdir(p):
            files += [os.path.join(d, f) for d, _, fs in os.walk(p) for f in fs if f.endswith(KINDS)]
        else:
            files.append(p)
    if not a.paths:
        files = tracked_sources(root)
    rows = []
    for f in sorted(files):
        with open(f, encoding='utf-8', errors='replace') as fh:
            text = fh.read()
        if generated(text):
            continue
        rows += [(lines, os.path.relpath(f, root), first, name)
                 for name, first, lines in functions(text)]
    rows.sort(reverse=True)
    over = [r for r in rows if r[0] > a.limit]
    for lines, f, first, name in rows[:max(a.top, len(over))]:
        mark = 'OVER ' if lines > a.limit else ''
        print(f'{mark}{lines:5d} {f}:{first} {name}')
    print(f'{len(rows)} functions in {len(files)} files; {len(over)} over {a.limit} lines')
    return 1 if over else 0


if __name__ == '__main__':
    sys.exit(main())
