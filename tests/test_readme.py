"""The README's two commands are what CI and a newcomer run."""

import re
from pathlib import Path

README = Path("README.md").read_text()
CI = Path(".ci/run").read_text()


def _bash_blocks(text):
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", text, flags=re.S)]


def test_ci_runs_exactly_the_readme_test_command():
    test_cmd = next(b for b in _bash_blocks(README) if "pytest" in b)
    assert test_cmd in CI.splitlines()


def test_readme_main_job_installs_and_runs_the_framework():
    main = next(b for b in _bash_blocks(README) if "phantom_ctrl.sim" in b)
    assert main.startswith("pip install") and "configs/framework.yaml" in main
    assert Path("configs/framework.yaml").is_file()


def test_ci_treats_no_tests_as_failure():
    assert '"$status" -eq 5' in CI and "exit 1" in CI
