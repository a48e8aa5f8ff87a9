"""The error every layer may raise for bad input or configuration (the CLI's exit 2): it is found, and
said in one line, before anything moves."""


class InputError(ValueError):
    """Bad input or configuration: exit 2."""


def check_output_file(path, option: str, suffix: str) -> None:
    """An output file (`--record`, `--chart`) that cannot be written is bad input: found before the
    run, not after it has been paid for. Tried by opening it, as the run will (permissions alone do
    not tell: root may create nothing in /proc)."""
    from pathlib import Path
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise InputError(f"{option} needs a {suffix} file name, not '{path.name}'")
    if not path.parent.exists():
        raise InputError(f"{option}: the folder '{path.parent}' does not exist")
    if path.is_dir():
        raise InputError(f"{option}: '{path}' is a folder")
    try:
        existed = path.exists()
        with open(path, "ab"):
            pass
        if not existed:
            path.unlink()
    except OSError as e:
        raise InputError(f"{option}: cannot write '{path}' ({e.strerror or e})") from None
