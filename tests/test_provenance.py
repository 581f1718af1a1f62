"""Provenance: the code version is taken once, when the process starts its work."""

import subprocess

from fibrenet import provenance
from fibrenet.cli import main


def test_the_code_version_is_taken_at_the_start_and_kept(tmp_path, monkeypatch):
    """`fibrenet` takes the git revision and source hash when a command starts;
    a checkout changed while a long run goes on (a commit, an edit) does not
    change what its outputs record."""
    provenance.git_revision.cache_clear()
    provenance.source_hash.cache_clear()
    # a command that fails at once still took the snapshot first
    assert main(["shear", str(tmp_path / "missing.nc"), "--out", str(tmp_path / "o.nc"),
                 "--amplitude", "1"]) == 2
    first = provenance.code_version()
    assert provenance.git_revision.cache_info().currsize == 1

    def other_checkout(*args, **kwargs):
        return subprocess.CompletedProcess(args, 0, stdout="f" * 40 + "\n", stderr="")

    monkeypatch.setattr(subprocess, "run", other_checkout)
    assert provenance.code_version() == first
    provenance.git_revision.cache_clear()
    assert provenance.git_revision().startswith("f" * 40)
    provenance.git_revision.cache_clear()
