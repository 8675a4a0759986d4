"""Package data found through importlib.resources; --config NAME; portable identified files."""

from pathlib import Path

import pytest
import yaml

from phantom_ctrl.commands.sim import main as sim_main
from phantom_ctrl.errors import ConfigError
from phantom_ctrl.model.identified import portable_urdf, resolve_urdf
from phantom_ctrl.model.loading import PHANTOM_URDF
from phantom_ctrl.resources import (
    config_dir,
    package_robot_name,
    phantom_urdf,
    resolve_config,
    shipped_configs,
)


def test_package_data_is_the_repositorys_single_copy():
    # the package reaches the top-level folders (links in a checkout, copies in a wheel)
    assert phantom_urdf().read_bytes() == Path("urdf/phantom_premium.urdf").read_bytes()
    assert PHANTOM_URDF.samefile(phantom_urdf())
    assert shipped_configs() == sorted(p.stem for p in Path("configs").glob("*.yaml"))


def test_a_bare_name_resolves_to_the_shipped_config_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for arg in ("framework", "framework.yaml"):
        assert resolve_config(arg) == config_dir() / "framework.yaml"
    (tmp_path / "framework.yaml").write_text("sim: {duration: 1}\n")
    assert resolve_config("framework.yaml") == Path("framework.yaml")  # a file wins
    assert resolve_config("sub/missing.yaml") == Path("sub/missing.yaml")  # left to the reader


def test_an_unknown_name_is_one_config_error_listing_the_shipped_names():
    with pytest.raises(ConfigError, match="neither a file nor a shipped config.*figure_eight"):
        resolve_config("no_such_config")


def test_sim_cli_lists_configs_and_rejects_an_unknown_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert sim_main(["--list-configs"]) == 0
    assert capsys.readouterr().out.split() == shipped_configs()
    assert sim_main(["--config", "no_such_config", "--out", "o"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: config 'no_such_config'") and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_identified_files_record_package_robots_by_name_and_others_relatively(tmp_path):
    assert package_robot_name(PHANTOM_URDF) == "phantom_premium"
    assert portable_urdf(str(PHANTOM_URDF), tmp_path) == "phantom_premium"
    own = tmp_path / "robots" / "arm.urdf"
    own.parent.mkdir()
    own.write_text("<robot name='arm'/>")
    folder = tmp_path / "ident"
    recorded = portable_urdf(str(own), folder)
    assert recorded == "../robots/arm.urdf"
    assert Path(resolve_urdf(recorded, folder / "model.yaml")).resolve() == own.resolve()
    assert Path(resolve_urdf("phantom_premium", folder / "m.yaml")).samefile(PHANTOM_URDF)
    # files written before: an absolute path stays as written
    assert resolve_urdf(str(own), folder / "m.yaml") == str(own)


def test_written_identified_file_has_no_absolute_path(tmp_path):
    from identification.model_file import write_identified

    doc = {"format": "x", "robot": {"name": "phantom_premium", "urdf": str(PHANTOM_URDF)}}
    path = write_identified(tmp_path / "ident.yaml", doc)
    assert yaml.safe_load(path.read_text())["robot"]["urdf"] == "phantom_premium"
    assert doc["robot"]["urdf"] == str(PHANTOM_URDF)  # the caller's document is not modified


def test_sample_logs_are_package_data_found_by_name_from_any_folder(tmp_path, monkeypatch):
    from phantom_ctrl.errors import ModelError
    from phantom_ctrl.resources import resolve_log, sample_log, sample_logs

    monkeypatch.chdir(tmp_path)
    assert sample_logs() == ["phantom_sample.csv", "phantom_sample_bag"]
    csv = sample_log("phantom_sample.csv")
    assert csv.read_bytes() == (Path(__file__).parents[1] / "sample_logs" /
                                "phantom_sample.csv").read_bytes()
    assert (sample_log("phantom_sample_bag") / "metadata.yaml").is_file()
    assert resolve_log("phantom_sample.csv") == csv
    (tmp_path / "phantom_sample.csv").write_text("t\n")
    assert resolve_log("phantom_sample.csv") == Path("phantom_sample.csv")  # a file wins
    assert resolve_log("run.csv") == Path("run.csv")  # left to the reader
    with pytest.raises(ModelError, match="phantom_sample_bag"):
        sample_log("no_such_log.csv")


def test_load_config_takes_a_shipped_name_as_the_command_line_does(tmp_path, monkeypatch):
    from phantom_ctrl.learn import load_learn_config
    from phantom_ctrl.sim.config import load_config

    monkeypatch.chdir(tmp_path)
    assert load_config("figure_eight_quick", ["sim.duration=0.5"]).sim.duration == 0.5
    assert load_config("figure_eight_quick") == load_config(
        config_dir() / "figure_eight_quick.yaml")
    assert load_learn_config("learn_phantom").dt == 1e-3
    with pytest.raises(ConfigError, match="neither a file nor a shipped config"):
        load_config("no_such_config")
