"""``python -m phantom_ctrl.viz``: HTML from a log; bad input exits 2, leaving no file."""

import re
import subprocess
import sys

import pytest

from phantom_ctrl.commands.viz import main


def test_writes_html_with_robot_and_obstacle_from_the_config(phantom_parquet, tmp_path, capsys):
    out = tmp_path / "replay.html"
    assert main(["--log", str(phantom_parquet), "--html", str(out), "--downsample", "5"]) == 0
    text = out.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["replay.html"]
    assert "wrote" in capsys.readouterr().out


def test_frame_and_loop_options_reach_the_page(phantom_parquet, tmp_path):
    """--frame motion is a close-up (a smaller view than the whole arm), --loop starts looped."""
    pages = {}
    for name, extra in (("arm", []), ("motion", ["--frame", "motion", "--loop"])):
        pages[name] = tmp_path / f"{name}.html"
        assert main(["--log", str(phantom_parquet), "--html", str(pages[name]), *extra]) == 0
    texts = {k: v.read_text(encoding="utf-8") for k, v in pages.items()}
    assert "loopBox.checked = false" in texts["arm"] and "loopBox.checked = true" in texts["motion"]
    scale = {k: float(re.search(r"force arrow: ([0-9.e+-]+) mm/N", t).group(1))
             for k, t in texts.items()}
    assert scale["motion"] < scale["arm"]  # the same force, a smaller scene: a shorter arrow
    with pytest.raises(SystemExit, match="2"):  # a usage error: one line, status 2
        main(["--log", str(phantom_parquet), "--html", str(tmp_path / "x.html"),
              "--frame", "sideways"])


def test_obstacle_can_be_left_out(phantom_parquet, tmp_path):
    with_obstacle, without = tmp_path / "a.html", tmp_path / "b.html"
    assert main(["--log", str(phantom_parquet), "--html", str(with_obstacle)]) == 0
    assert (
        main(["--log", str(phantom_parquet), "--html", str(without), "--no-obstacle-from-config"])
        == 0
    )
    assert without.stat().st_size < with_obstacle.stat().st_size


@pytest.mark.parametrize(
    "args, message",
    [
        (["--log", "{missing}"], "log file not found"),
        (["--log", "{log}", "--robot", "no_such_robot"], "unknown robot"),
        (["--log", "{log}", "--robot", "ur5"], "coordinates"),
        (["--log", "{log}", "--downsample", "0"], "downsample"),
        (["--log", "{junk}"], "error"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_file(
    args, message, phantom_parquet, tmp_path, capsys
):
    junk = tmp_path / "junk.parquet"
    junk.write_text("not parquet")
    out = tmp_path / "out.html"
    subs = {"missing": tmp_path / "missing.parquet", "log": phantom_parquet, "junk": junk}
    argv = [a.format(**subs) for a in args] + ["--html", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.parquet"]


def test_module_entry_point_exit_status(tmp_path):
    out = tmp_path / "out.html"
    cmd = [
        sys.executable,
        "-m",
        "phantom_ctrl.viz",
        "--log",
        str(tmp_path / "none.parquet"),
        "--html",
        str(out),
    ]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stderr.startswith("error: log file not found")
    assert not out.exists()
    usage = subprocess.run(cmd[:3], capture_output=True, text=True, timeout=60)
    assert usage.returncode == 2 and usage.stderr.count("\n") == 1


def test_two_logs_make_one_side_by_side_page(phantom_parquet, tmp_path):
    out = tmp_path / "cmp.html"
    argv = ["--log", str(phantom_parquet), "--log", str(phantom_parquet), "--html", str(out),
            "--downsample", "5", "--at-time", "0.3", "--force-scale", "0.004"]
    assert main(argv) == 0
    text = out.read_text(encoding="utf-8")
    assert text.count('class="pane"') == 2
    assert text.count("4 mm/N") == 2  # the fixed scale, printed in both panes
    assert "NDOB compensation (lumped)" in text  # the label from the log's config
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cmp.html"]


def test_live_with_two_logs_is_refused(phantom_parquet, tmp_path, capsys):
    argv = ["--log", str(phantom_parquet), "--log", str(phantom_parquet), "--live"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--live shows one log" in err
