#!/usr/bin/env python3
"""Every relative Markdown link of README.md, docs/*.md and docs/journal/*.md names a file that
exists (docs/errors.md is generated from the tests and skipped). Run from the repository root."""
import re, os, glob, sys
bad = 0
files = ['README.md'] + glob.glob('docs/*.md') + glob.glob('docs/journal/*.md')
for f in files:
    if f == 'docs/errors.md': continue
    base = os.path.dirname(f)
    s = open(f).read()
    s = re.sub(r'```.*?```', '', s, flags=re.S)
    for m in re.finditer(r'\]\(([^)\s]+)\)', s):
        t = m.group(1)
        if t.startswith(('http://','https://','mailto:','#')): continue
        path = t.split('#')[0]
        if not os.path.exists(os.path.normpath(os.path.join(base, path))):
            print(f'{f}: {t}'); bad += 1
print('broken:', bad)
