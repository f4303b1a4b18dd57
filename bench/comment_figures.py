#!/usr/bin/env python3
"""Measured figures and stale paths in src/ comments (issue 28 item 2).

Counts the // comment lines in src/ that hold a measured figure (a
profiler's name, an instruction count, a time in ns or µs, "a -> b"
between numbers, a percentage other than a 95 % level, "measured",
"speed-up"), the blocks of consecutive comment lines they sit in, and
lists every path-like token in a comment (contains '/' and ends in
.cpp/.hpp/.h/.md/.toml/.py/.sh/.cmake/.txt, or a folder of two or more
components such as src/sundials/) that exists neither from the root nor
from src/.  A heuristic for a count; tests/io/test_comments.cpp is the
check that fails.

    python3 bench/comment_figures.py [ROOT] [-v] [--blocks]

-v prints each line with a figure, --blocks each block's line range.
"""
import os
import re
import sys

args = [a for a in sys.argv[1:] if not a.startswith('-')]
verbose = '-v' in sys.argv
root = args[0] if args else '.'
src = os.path.join(root, 'src')

FIGURE = re.compile(
    r'callgrind|valgrind|\binstructions?\b|\bIr\b|'
    r'\d\s*(ns|µs)\b|'
    r'(?<![\w.])\d[\d,.]*\s*(→|->)\s*~?\d|'
    r'(?<![\d.])(?!95\s?%)\d+(\.\d+)?\s*%|\bmeasured(?! (state|attitude))\b|\bspeed-?up\b', re.I)
TOKEN = re.compile(r'[A-Za-z0-9_.\-/]+')
EXTS = ('.cpp', '.hpp', '.h', '.md', '.toml', '.py', '.sh', '.cmake', '.txt')


def comments(path):
    """(line number, text after //) of every // comment outside a string."""
    out = []
    with open(path, encoding='utf-8') as f:
        for n, line in enumerate(f, 1):
            i = line.find('//')
            while i >= 0 and line[:i].count('"') % 2 == 1:
                i = line.find('//', i + 2)
            if i >= 0:
                out.append((n, line[i + 2:].rstrip('\n')))
    return out


def blocks(cs):
    bs = []
    for c in cs:
        if bs and c[0] == bs[-1][-1][0] + 1:
            bs[-1].append(c)
        else:
            bs.append([c])
    return bs


def looks_like_path(tok):
    if '/' not in tok or '//' in tok or tok.startswith('/'):
        return False
    return tok.endswith(EXTS) or (tok.endswith('/') and tok.count('/') >= 2)


fig_lines = fig_blocks = block_lines = 0
stale, ranges = [], []
for d, dirs, files in os.walk(src):
    dirs.sort()
    for fn in sorted(files):
        if not fn.endswith(('.hpp', '.cpp', '.h')):
            continue
        p = os.path.join(d, fn)
        rel = os.path.relpath(p, root)
        cs = comments(p)
        for n, text in cs:
            for tok in TOKEN.findall(text):
                tok = tok.rstrip('.,;:')
                if looks_like_path(tok) and not any(os.path.exists(os.path.join(b, tok)) for b in (root, src)):
                    stale.append(f'{rel}:{n}: {tok}')
        for b in blocks(cs):
            hits = [c for c in b if FIGURE.search(c[1])]
            if hits:
                fig_blocks += 1
                fig_lines += len(hits)
                block_lines += len(b)
                ranges.append(f'{rel}:{b[0][0]}-{b[-1][0]}')
                if verbose:
                    for n, text in hits:
                        print(f'{rel}:{n}:{text}')
if '--blocks' in sys.argv:
    print('\n'.join(ranges))
print(f'comment lines with a figure: {fig_lines}; in {fig_blocks} blocks of {block_lines} lines')
print(f'stale paths in comments: {len(stale)}')
for s in stale:
    print('  ' + s)
