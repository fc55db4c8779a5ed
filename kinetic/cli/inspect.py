"""``kinetic info``, ``kinetic scenes`` and ``kinetic plan``: look at files, scenes and plans."""
from __future__ import annotations

from .common import EXIT_OK, UserError, scene_from_args

__all__ = ["info", "scenes", "plan"]


def info(args) -> int:
    """Short summary of an output file."""
    from ..dataset import open_dataset
    from ..report import summary
    try:
        ds = open_dataset(args.path)
    except FileNotFoundError:
        raise UserError(f"info: no such file {args.path!r}") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"info: cannot read {args.path!r} as netCDF "
                        f"({' '.join(str(exc).split())})") from None
    print(summary(ds))
    return EXIT_OK


def scenes(args) -> int:
    """List the built-in scenes, or print one as TOML."""
    from ..scene import DEFAULT_SCENE, builtin_scenes, load_scene
    if args.show:
        print(load_scene(args.show).to_toml(), end="")
        return EXIT_OK
    table = builtin_scenes()
    width = max(len(n) for n in table)
    for name, desc in table.items():
        mark = " (default)" if name == DEFAULT_SCENE else ""
        print(f"{name:<{width}}  {desc}{mark}")
    return EXIT_OK


def plan(args) -> int:
    """What a scene needs: representation, operators, methods."""
    from ..plan import describe
    print(describe(scene_from_args(args)))
    return EXIT_OK
