"""The package's data: the PHANToM URDF, the shipped configs and the sample logs.

The repository keeps them in the top-level ``urdf/``, ``configs/`` and ``sample_logs/``
folders; the package reaches them as ``phantom_ctrl/urdf``, ``phantom_ctrl/configs`` and
``phantom_ctrl/sample_logs`` (links in the source tree, copies in a wheel), found with
importlib.resources, so the same lookup works from a checkout, an editable install and a
wheel. ``--config NAME`` of the command-line tools (and :func:`~phantom_ctrl.load_config`)
resolves a shipped config by name through :func:`resolve_config` when no file of that name
exists; ``--log NAME`` of ``phantom_ctrl.learn`` a sample log through :func:`resolve_log`.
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
    "sample_logs",
    "sample_log",
    "resolve_log",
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


def sample_logs() -> list[str]:
    """Names of the shipped sample logs (``sample_logs/`` of the repository), sorted.

    A PHANToM CSV table and a ROS 2 bag (a folder), written by
    ``phantom-ctrl sim --config sample_log`` (docs/learn_from_logs.md, "The sample logs").
    """
    return sorted(p.name for p in data_path("sample_logs").iterdir()
                  if p.suffix == ".csv" or p.is_dir())


def sample_log(name: str) -> Path:
    """Path of the shipped sample log ``name`` (``phantom_sample.csv``, ``phantom_sample_bag``).

    Raises:
        ModelError: If no sample log has that name (the message lists the shipped ones).
    """
    path = package_file("sample_logs", name)
    if len(Path(name).parts) != 1 or name.startswith(".") or not path.exists():
        raise ModelError(f"no sample log {name!r}; shipped sample logs: "
                         f"{', '.join(sample_logs())}")
    return path


def resolve_log(arg: str | Path) -> Path:
    """The log a ``--log`` argument names: an existing path, else a shipped sample log.

    A bare name that is neither a file nor a sample log is returned unchanged, so the
    reader reports the missing file.
    """
    path = Path(arg)
    if path.exists() or len(path.parts) != 1 or path.name not in sample_logs():
        return path
    return sample_log(path.name)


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
