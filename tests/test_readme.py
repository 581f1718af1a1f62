"""Every command of README.md and workflow/README.md, run as written.

The code blocks are read from the two files, so that a command edited there
is the command tested here.  Each line is handled by exactly one rule below;
a line no rule claims fails the test, so a new command cannot go untested.

- ``snakemake ...`` lines: run as written plus ``-n`` (plan only) in a copy of
  the workflow; the full matrix is never executed here.  ``--report`` needs
  finished outputs and is run for real on the smoke results
  (tests/workflow/test_workflow_smoke.py).
- ``fibrenet ...`` lines: run as written in a temporary folder; ``fibrenet
  shear`` with ``--stop-after-steps 2`` appended (a 20-cycle run takes minutes;
  the option stops after 2 time steps and leaves a checkpoint).
- The quick-start block (install, smoke workflow, test suite) and
  ``.ci/slurm_test.sh`` are what ``.ci/run`` executes; this test checks that
  ``.ci/run`` still runs them.
- Python blocks: executed as written.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
READMES = [REPO / "README.md", REPO / "workflow" / "README.md"]
WORKFLOW_FILES = ["Snakefile", "workflow", "config", "profiles"]
BIN = Path(sys.executable).parent


def code_blocks(path, language):
    text = path.read_text()
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.M | re.S)


def command_lines(path):
    """(line, block index) of every non-empty line of the bash blocks, comments cut."""
    out = []
    for k, block in enumerate(code_blocks(path, "bash")):
        for line in block.splitlines():
            line = re.sub(r"\s+#.*$", "", line).strip()
            if line and not line.startswith("#"):
                out.append((line, k))
    return out


ALL_LINES = [(p.relative_to(REPO).as_posix(), line, k)
             for p in READMES for line, k in command_lines(p)]


def classify(readme, line, block):
    if readme == "README.md" and block == 0:
        return "ci"                      # the quick start: .ci/run executes this block
    if line.startswith(".ci/"):
        return "ci"
    words = shlex.split(line)
    while words and re.match(r"^[A-Z_]+=", words[0]):
        words = words[1:]                # PATH=... prefix
    if words[:1] == ["snakemake"]:
        return "report" if "--report" in words else "snakemake"
    if words[:1] == ["fibrenet"]:
        return "fibrenet"
    return "unknown"


def test_every_readme_command_is_claimed():
    assert len(ALL_LINES) >= 15, ALL_LINES
    unknown = [(r, line) for r, line, k in ALL_LINES if classify(r, line, k) == "unknown"]
    assert not unknown, f"README commands no test runs: {unknown}"


def test_ci_runs_the_quick_start_and_the_slurm_test():
    ci = (REPO / ".ci" / "run").read_text()
    assert "README.md" in ci and "quick_start" in ci
    for readme, line, k in ALL_LINES:
        if classify(readme, line, k) == "ci" and line.startswith(".ci/"):
            assert line in ci, f"{readme}: {line!r} is not run by .ci/run"


def test_quick_start_block_is_what_ci_executes():
    """.ci/run executes the first bash block of README.md; check its shape here."""
    first = code_blocks(REPO / "README.md", "bash")[0]
    assert "snakemake --configfile config/smoke.yaml" in first
    assert ".venv/bin/python -m pytest" in first


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    pytest.importorskip("snakemake")
    d = tmp_path_factory.mktemp("readme_workflow")
    for name in WORKFLOW_FILES:
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, d / name)
    shutil.copytree(REPO / "src" / "fibrenet", d / "src" / "fibrenet",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return d


def _env():
    env = dict(os.environ)
    env["PATH"] = str(BIN) + os.pathsep + env.get("PATH", "")
    return env


def _snakemake_lines():
    return [(r, line) for r, line, k in ALL_LINES if classify(r, line, k) == "snakemake"]


@pytest.mark.parametrize("readme, line", _snakemake_lines())
def test_snakemake_command_plans(workdir, readme, line):
    words = shlex.split(line)
    while re.match(r"^[A-Z_]+=", words[0]):
        words = words[1:]
    args = words[1:]
    res = subprocess.run([sys.executable, "-m", "snakemake", *args, "-n", "--quiet", "rules"],
                         cwd=workdir, env=_env(), capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"{readme}: {line}\n{res.stderr[-3000:]}"
    table = res.stdout.split("Job stats:")[1]
    counts = {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}
    if "--force" in args and any(a.endswith("fig5.png") for a in args):
        # the target is taken as the target (not swallowed by an option): the plan
        # is figure 5 and what it needs, not the whole matrix's 11 figures
        assert counts.get("figure_5") == 1
        assert "figure_7" not in counts and "all" not in counts, counts
    if "--workflow-profile" in args:
        assert "Using workflow specific profile profiles/slurm" in res.stderr
        assert "profiles/default" not in res.stderr


def _fibrenet_lines():
    return [(r, line) for r, line, k in ALL_LINES if classify(r, line, k) == "fibrenet"]


def test_fibrenet_commands_run(tmp_path):
    """The README's command-line examples, in order (the shear runs need net.nc)."""
    if shutil.which("fibrenet", path=str(BIN)) is None:
        pytest.skip("the fibrenet console script is not installed for this interpreter")
    lines = _fibrenet_lines()
    assert any(" shear " in f" {line} " for _, line in lines)
    for readme, line in lines:
        words = shlex.split(line)
        if words[1] == "shear":
            words += ["--stop-after-steps", "2"]
        if words[1] == "bench":          # the command as written, on one small case
            words += ["--n-tangent", "8", "--fibres", "30", "--threads", "1", "--steps", "2"]
        res = subprocess.run(words, cwd=tmp_path, env=_env(), capture_output=True, text=True,
                             timeout=600)
        assert res.returncode == 0, f"{readme}: {line}\n{res.stderr[-3000:]}"
    assert (tmp_path / "net.nc").exists()


def test_python_blocks_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    blocks = [b for p in READMES for b in code_blocks(p, "python")]
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.strip(), "the README example prints the last shear stress"
