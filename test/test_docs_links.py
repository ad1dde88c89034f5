"""Every file that README.md and the reports in docs/ link is tracked by git."""

import re
import shutil
import subprocess

import pytest

from harness import ROOT

DOCUMENTS = ('README.md', 'docs/results.md', 'docs/sensitivity.md', 'docs/family.md',
             'docs/benchmark-log.md')
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')  # [text](target) and ![alt](target)


def in_git_checkout():
    if shutil.which('git') is None:
        return False
    probe = subprocess.run(['git', '-C', str(ROOT), 'rev-parse', '--is-inside-work-tree'],
                           capture_output=True, text=True)
    return probe.returncode == 0 and probe.stdout.strip() == 'true'


def linked_files(document):
    """Yield the repository-relative paths of the local files a markdown file links."""
    text = (ROOT / document).read_text()
    for target in LINK.findall(text):
        if '://' in target or target.startswith(('#', 'mailto:')):
            continue
        path = (ROOT / document).parent / target.split('#')[0]
        yield path.resolve().relative_to(ROOT)


def test_linked_files_are_tracked_by_git():
    if not in_git_checkout():
        pytest.skip('not a git checkout: nothing to compare with')
    untracked = []
    checked = 0
    for document in DOCUMENTS:
        for path in linked_files(document):
            checked += 1
            probe = subprocess.run(['git', '-C', str(ROOT), 'ls-files', '--error-unmatch',
                                    str(path)], capture_output=True, text=True)
            if probe.returncode != 0:
                untracked.append(f'{document} -> {path}')
    assert checked > 0, 'no links found: the pattern no longer matches the documents'
    assert not untracked, 'linked but not in git:\n' + '\n'.join(untracked)
