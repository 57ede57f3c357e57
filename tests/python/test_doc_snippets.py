"""The Python snippets of README.md and docs/fmu.md run as written.

Each ```python block is run from the repository's root, as a reader would
paste it, in a process of its own: a snippet that no longer matches the FMU
or a master's API (say, a method called on the wrong ecospy class) fails
here. A snippet whose master cannot be imported is skipped with the reason.
"""

import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT, fmu_path, import_master

DOCS = ['README.md', 'docs/fmu.md']
BLOCK = re.compile(r'^```python\n(.*?)^```', re.S | re.M)
MASTERS = ['libcosimpy', 'ecospy']


def snippets():
    for doc in DOCS:
        with open(os.path.join(ROOT, doc)) as f:
            text = f.read()
        for block in BLOCK.finditer(text):
            line = text[:block.start()].count('\n') + 1
            yield pytest.param(doc, block.group(1), id=f'{doc}:{line}')


SNIPPETS = list(snippets())


def test_the_documents_have_their_snippets():
    """The README's fmpy example; the FMU2Slave loop, libcosim, Ecos and the
    SSP in three masters in docs/fmu.md."""
    found = [p.values[0] for p in SNIPPETS]
    assert found.count('README.md') >= 1 and found.count('docs/fmu.md') >= 6, found


@pytest.mark.parametrize('doc,code', SNIPPETS)
def test_snippet_runs(doc, code):
    fmu_path()
    for master in MASTERS:
        if re.search(rf'^\s*(from|import) {master}\b', code, re.M):
            import_master(master)
    run = subprocess.run([sys.executable, '-c', code], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, f'{doc}: the snippet failed\n{code}\n{run.stderr[-3000:]}'
