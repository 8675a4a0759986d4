"""The package's data: the PHANToM URDF and the shipped configs, found with importlib.resources.

The repository keeps them in the top-level ``urdf/`` and ``configs/`` folders; the package
reaches them as ``phantom_ctrl/urdf`` and ``phantom_ctrl/configs`` (links in the source tree,
copies in a wheel), so the same lookup works from a checkout, an editable install and a wheel.
``--config NAME`` of the command-line tools resolves a shipped config by name through
:func:`resolve_config` when no file of that name exists.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from phantom_ctrl.errors import ConfigError, ModelError

__all__ = [
    "package_file",
    "data_path",
    "phantom_urdf",
    "config_dir",
    "shipped_configs",
    "resolve_config",
    "package_robot_name",
    "PACKAGE_ROBOTS",
]

# Robot names whose URDF ships with the package (name → path inside the package).
PACKAGE_ROBOTS = {"phantom_premium": ("urdf", "phantom_premium.urdf")}


def package_file(*parts: str) -> Path:
    """Filesystem path of ``parts`` inside the installed ``phantom_ctrl`` (not checked)."""
    return Path(str(files("phantom_ctrl").joinpath(*parts)))


def data_path(*parts: str) -> Path:
    """Filesystem path of a file or folder shipped inside ``phantom_ctrl``, checked to exist.

    Raises:
        ModelError: If the package is not installed as plain files (e.g. zipped), or the
            file is missing from the installation.
    """
    path = package_file(*parts)
    if not path.exists():
        raise ModelError(
            f"package data {'/'.join(parts)} not found in the installation ({path}); "
            "reinstall phantom_ctrl"
        )
    return path


def phantom_urdf() -> Path:
    """Path of the shipped PHANToM Premium 1.5A URDF."""
    return data_path(*PACKAGE_ROBOTS["phantom_premium"])


def config_dir() -> Path:
    """Folder of the shipped configs (``configs/*.yaml`` of the repository)."""
    return data_path("configs")


def shipped_configs() -> list[str]:
    """Names (file stems) of the shipped configs, sorted."""
    return sorted(p.stem for p in config_dir().glob("*.yaml"))


def resolve_config(arg: str | Path) -> Path:
    """The config file a ``--config`` argument names.

    An existing file wins; otherwise a bare name (``framework``, ``figure_eight_quick`` or
    ``framework.yaml``) is looked up among the shipped configs. Any other argument is returned
    unchanged, so the reader reports the missing file.

    Raises:
        ConfigError: If a bare name is neither a file nor a shipped config (the message lists
            the shipped names).
    """
    path = Path(arg)
    if path.exists() or len(path.parts) != 1 or path.suffix not in ("", ".yaml"):
        return path
    shipped = config_dir() / f"{path.stem}.yaml"
    if shipped.is_file():
        return shipped
    raise ConfigError(
        f"config {str(arg)!r} is neither a file nor a shipped config; shipped configs: "
        f"{', '.join(shipped_configs())}"
    )


def package_robot_name(urdf: str | Path | None) -> str | None:
    """The name of a package robot whose shipped URDF is ``urdf``, or None."""
    if urdf is None:
        return None
    try:
        target = Path(urdf).resolve()
    except OSError:
        return None
    for name, parts in PACKAGE_ROBOTS.items():
        if data_path(*parts).resolve() == target:
            return name
    return None
