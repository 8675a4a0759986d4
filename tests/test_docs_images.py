"""Every image the docs show is one that ``reproduce --docs-images`` makes, losslessly.

The generation itself is a few minutes (a quick reproduction, three browser pictures and a
learned Panda log); here only its list is held against the pages, and the committed images
against what it writes: full-colour PNGs (no quantised palette), of a reasonable size.
"""

from pathlib import Path

from PIL import Image

from phantom_ctrl.docs_images import DOCS_IMAGES, REPRODUCED, referenced_images
from phantom_ctrl.reproduce import main

IMG = Path("docs/img")


def test_the_command_makes_exactly_the_images_the_docs_and_the_readme_show():
    shown = referenced_images(".")
    assert shown, "no image found in the docs"
    assert shown == set(DOCS_IMAGES), (sorted(shown - set(DOCS_IMAGES)),
                                       sorted(set(DOCS_IMAGES) - shown))
    assert sorted(p.name for p in IMG.glob("*.png")) == sorted(DOCS_IMAGES)  # nothing stale
    assert all(src.endswith(".png") and "/" in src for src in REPRODUCED.values())


def test_committed_images_are_lossless_full_colour_and_small_enough():
    total = 0
    for name in DOCS_IMAGES:
        path = IMG / name
        image = Image.open(path)
        assert image.format == "PNG" and image.mode in ("RGB", "RGBA"), (name, image.mode)
        assert image.width >= 600, name
        total += path.stat().st_size
    assert total < 4_000_000, total  # [bytes] for the whole folder


def test_the_option_is_on_the_command_line(capsys):
    try:
        main(["--help"])
    except SystemExit as exc:
        assert exc.code == 0
    assert "--docs-images" in capsys.readouterr().out
