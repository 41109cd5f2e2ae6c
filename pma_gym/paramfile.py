"""``--params F``: a YAML file of plant parameters (overrides of Table 4.1), as ``identify`` writes.

One loader for every command that takes ``--params`` (``excite``, ``identify``, ``train``,
``benchmark``), so that each refuses the same bad files with the same message.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pma_gym.params import PARAM_NAMES, PMAParams


def read_yaml(path: str | Path, name: str, missing: str) -> Any:
    """The YAML document in the file ``path``: FileNotFoundError(``missing``) where there is no such
    file, a ValueError saying that ``name`` is not valid YAML and why where it does not parse."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(missing)
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise ValueError(f"{name} is not text (byte {exc.start} is not UTF-8); expected YAML") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{name} is not valid YAML: {exc}") from None


def load_params(path: str | Path | None) -> dict[str, float]:
    """The parameter overrides in the YAML file ``path`` ({} for None or an empty file).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is no YAML mapping, names an unknown parameter (the message lists the
            valid names), or gives a value ``PMAParams`` refuses (its message names the value).
    """
    if path is None:
        return {}
    name = f"parameter file {str(Path(path))!r}"
    data = read_yaml(path, name, f"{name} does not exist")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"parameter file {str(path)!r} holds a {type(data).__name__}; it must hold a "
                         "mapping of parameter names to numbers (e.g. 'c: 1.3e-07')")
    unknown = sorted(str(k) for k in data if k not in PARAM_NAMES)
    if unknown:
        raise ValueError(f"parameter file {str(path)!r}: unknown parameter(s) {unknown}; valid names are "
                         f"{list(PARAM_NAMES)}")
    for name, value in data.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"parameter file {str(path)!r}: {name} = {value!r} is not a number")
    try:
        PMAParams().with_changes(**data)  # the values' ranges
    except ValueError as exc:
        raise ValueError(f"parameter file {str(path)!r}: {exc}") from None
    return {str(k): float(v) for k, v in data.items()}
