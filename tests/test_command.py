"""The phantom-ctrl command: one table of subcommands, the same behaviour as python -m."""

import importlib.util

import pytest

import phantom_ctrl
from phantom_ctrl.commands import SUBCOMMANDS, main

EXPECTED = {"sim", "reproduce", "sweep", "learn", "export", "viz", "identify"}
OPTIONAL = {"learn", "export"}  # added by other packages of the project


def _installed(name):
    module = SUBCOMMANDS[name][0].partition(":")[0]
    return importlib.util.find_spec(module.rpartition(".")[0] or module) is not None


def test_every_subcommand_is_in_the_table():
    assert set(SUBCOMMANDS) == EXPECTED


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and phantom_ctrl.__version__ in capsys.readouterr().out


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_each_subcommand_has_help(name, capsys):
    if name in OPTIONAL and not _installed(name):
        pytest.skip(f"phantom_ctrl.{name} is not part of this branch")
    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0 and "--" in capsys.readouterr().out


@pytest.mark.parametrize("name", sorted(OPTIONAL))
def test_an_absent_subcommand_module_is_a_clean_error(name, monkeypatch, capsys):
    monkeypatch.setitem(SUBCOMMANDS, name, ("phantom_ctrl.no_such_package.cli:main", "absent"))
    assert main([name]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: subcommand {name!r}") and "not available" in err


def test_a_missing_dependency_of_a_subcommand_is_not_hidden(tmp_path, monkeypatch):
    (tmp_path / "needs_dep.py").write_text("import no_such_dependency_xyz\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(SUBCOMMANDS, "export", ("needs_dep:main", "needs a dependency"))
    with pytest.raises(ModuleNotFoundError, match="no_such_dependency_xyz"):
        main(["export"])


def test_sim_subcommand_is_the_module_form(capsys):
    assert main(["sim", "--list-configs"]) == 0
    listed = capsys.readouterr().out
    from phantom_ctrl.commands.sim import main as sim_main

    assert sim_main(["--list-configs"]) == 0
    assert capsys.readouterr().out == listed and "framework" in listed.split()


def test_unknown_or_missing_subcommand_exits_2(capsys):
    for argv in ([], ["bogus"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_help_names_the_command_it_was_called_as_in_plain_words(name, capsys):
    if name in OPTIONAL and not _installed(name):
        pytest.skip(f"phantom_ctrl.{name} is not part of this branch")
    with pytest.raises(SystemExit):
        main([name, "--help"])
    text = capsys.readouterr().out
    assert text.startswith(f"usage: phantom-ctrl {name} ") and "python -m" not in text
    assert "``" not in text  # plain text, not reST markup


def test_the_module_form_keeps_its_own_usage_line(capsys):
    from phantom_ctrl.commands.sim import main as sim_main

    with pytest.raises(SystemExit):
        sim_main(["--help"])
    assert capsys.readouterr().out.startswith("usage: python -m phantom_ctrl.sim ")
