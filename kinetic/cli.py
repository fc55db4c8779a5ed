"""Command-line front door: ``kinetic <command> ...`` (also ``python -m kinetic``).

Commands owned here: ``closure``, ``info``, ``scenes``, ``plan``.  ``run``, ``compare``, ``sweep``
and ``plot`` are imported lazily from their owners' modules (kinetic.solver.cli_run,
kinetic.compare.cli_compare, kinetic.sweep.cli_sweep, kinetic.plot.cli_plot); an owner module may
define ``add_arguments(parser)`` to add its own options.  User errors (bad scenes, missing files)
print one line ``error: ...`` to stderr and exit with status 2, never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from .scene import DEFAULT_SCENE, SceneError

# command -> (module, function, help)
HOOKS = {
    "run": ("kinetic.solver", "cli_run", "grid solver on a scene (default scene if none)"),
    "compare": ("kinetic.compare", "cli_compare", "closure, grid and DSMC side by side"),
    "sweep": ("kinetic.sweep", "cli_sweep", "a grid of scenes (resumable)"),
    "plot": ("kinetic.plot", "cli_plot", "plot an output file"),
}


class UserError(Exception):
    """An error caused by the user's input; reported as one line, exit status 2."""


def _scene_arg(p: argparse.ArgumentParser, optional: bool = True) -> None:
    p.add_argument("scene", nargs="?" if optional else None, default=None,
                   help=f"scene TOML file or built-in name (default: {DEFAULT_SCENE}; "
                        "see `kinetic scenes`)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scene field, e.g. --set collisions.restitution=0.8 "
                        "--set species[1].mass=2 (repeatable)")


def _parse_value(text: str):
    import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def scene_from_args(args):
    """Load ``args.scene`` (path or built-in name) and apply ``--set`` overrides."""
    from .scene import load_scene

    scene = load_scene(getattr(args, "scene", None))
    changes = {}
    for item in getattr(args, "overrides", None) or []:
        if "=" not in item:
            raise SceneError(f"--set {item!r}: expected PATH=VALUE")
        k, v = item.split("=", 1)
        changes[k.strip()] = _parse_value(v.strip())
    return scene.with_fields(changes) if changes else scene


def build_parser(argv=None) -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="kinetic", description="Driven homogeneous Boltzmann equation for granular "
                                    "mixtures: grid solver, DSMC cross-check, Maxwellian closure.")
    parser.add_argument("--version", action="version", version=f"kinetic {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("closure", help="Maxwellian-closure temperatures (PHYSICS.md 6)")
    _scene_arg(p)
    p.add_argument("-o", "--output", help="write the result as netCDF")
    p.add_argument("--mass-ratio", help="comma-separated m_1/m_2 values (m_2 = m_1/ratio): "
                                        "print a T_1/T_2 table")
    p.add_argument("--alpha", help="comma-separated common restitution values for the table")
    p.add_argument("--markdown", action="store_true", help="print the table as Markdown")

    p = sub.add_parser("info", help="short summary of an output file")
    p.add_argument("path", help="netCDF file written by kinetic or dsmc-check")

    p = sub.add_parser("scenes", help="list the built-in scenes")
    p.add_argument("--show", metavar="NAME", help="print one scene as TOML")

    p = sub.add_parser("plan", help="describe what a scene needs (representation, operators)")
    _scene_arg(p)

    chosen = _chosen_command(sys.argv[1:] if argv is None else argv)
    for name, (mod, _fn, help_) in HOOKS.items():
        p = sub.add_parser(name, help=help_)
        if name in ("run", "compare"):
            _scene_arg(p)
            p.add_argument("-o", "--output", help="output netCDF file")
            if name == "run":
                p.add_argument("--preset", default=None, help="accuracy preset (draft, standard, "
                                                              "fine)")
        elif name == "sweep":
            p.add_argument("sweep", nargs="?", default=None,
                           help="sweep TOML file or built-in name")
            p.add_argument("-o", "--output", help="output netCDF file or folder")
        else:
            p.add_argument("path", help="output file to plot")
            p.add_argument("-o", "--output", help="image file")
        if name == chosen:
            module = _import_owner(mod)
            if module is not None and hasattr(module, "add_arguments"):
                module.add_arguments(p)
    return parser


def _chosen_command(argv) -> str | None:
    for a in argv:
        if not a.startswith("-"):
            return a
    return None


def _import_owner(mod: str):
    try:
        return importlib.import_module(mod)
    except ModuleNotFoundError as exc:
        if exc.name == mod:
            return None
        raise


def _floats(text: str, what: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--{what} = {text!r}: expected comma-separated numbers") from None


def cmd_closure(args) -> int:
    from .closure import closure_dataset, closure_table

    scene = scene_from_args(args)
    if args.mass_ratio or args.alpha:
        if scene.n_species < 2:
            raise UserError("--mass-ratio/--alpha table needs a scene with at least 2 species")
        mr = _floats(args.mass_ratio, "mass-ratio") if args.mass_ratio else \
            [scene.masses[0] / scene.masses[1]]
        al = _floats(args.alpha, "alpha") if args.alpha else [float(scene.restitution[0, 0])]
        for v in al:
            if not 0 < v <= 1:
                raise UserError(f"--alpha value {v!r}: allowed range (0, 1]")
        for v in mr:
            if not v > 0:
                raise UserError(f"--mass-ratio value {v!r}: allowed range (0, inf)")
        table = closure_table(scene, mr, al)
        print(_format_table(scene, mr, al, table, args.markdown))
        return 0
    ds = closure_dataset(scene)
    from .dataset import summary, write_dataset

    print(summary(ds))
    if args.output:
        write_dataset(ds, args.output)
        print(f"wrote {args.output}")
    return 0 if int(ds["status"].values) == 0 else 1


def _format_table(scene, mr, al, table, markdown: bool) -> str:
    head = (f"T_1/T_2, Maxwellian closure: scene {scene.name}, d = {scene.dimension}, "
            f"recipe {scene.bath.recipe}, rate {scene.bath.rate:g}, T_b = "
            f"{scene.bath_temperature:g}, m_1 = {scene.masses[0]:g} (m_2 = m_1 / ratio)")
    if markdown:
        lines = [head, "", "| m_1/m_2 | " + " | ".join(f"alpha = {a:g}" for a in al) + " |",
                 "|---|" + "---|" * len(al)]
        lines += [f"| {r:g} | " + " | ".join(f"{v:.4f}" for v in row) + " |"
                  for r, row in zip(mr, table)]
    else:
        lines = [head, f"{'m1/m2':>8} " + "".join(f"{'a=' + format(a, 'g'):>10}" for a in al)]
        lines += [f"{r:>8g} " + "".join(f"{v:>10.4f}" for v in row) for r, row in zip(mr, table)]
    return "\n".join(lines)


def cmd_info(args) -> int:
    from .dataset import open_dataset, summary

    try:
        ds = open_dataset(args.path)
    except FileNotFoundError:
        raise UserError(f"info: no such file {args.path!r}") from None
    except (OSError, ValueError) as exc:
        raise UserError(f"info: cannot read {args.path!r} as netCDF "
                        f"({' '.join(str(exc).split())})") from None
    print(summary(ds))
    return 0


def cmd_scenes(args) -> int:
    from .scene import builtin_scenes, load_scene

    if args.show:
        print(load_scene(args.show).to_toml(), end="")
        return 0
    scenes = builtin_scenes()
    width = max(len(n) for n in scenes)
    for name, desc in scenes.items():
        mark = " (default)" if name == DEFAULT_SCENE else ""
        print(f"{name:<{width}}  {desc}{mark}")
    return 0


def cmd_plan(args) -> int:
    scene = scene_from_args(args)
    plan = _import_owner("kinetic.plan")
    if plan is None or not hasattr(plan, "describe"):
        print("(kinetic.plan is not available yet; the scene is:)")
        print(scene.to_toml(), end="")
        return 0
    print(plan.describe(scene))
    return 0


def _hook(name: str, args) -> int:
    mod, fn, _ = HOOKS[name]
    module = _import_owner(mod)
    if name == "run" and (module is None or not hasattr(module, fn)):
        print("note: the grid solver (kinetic.solver) is not available yet; showing the "
              "Maxwellian closure instead", file=sys.stderr)
        args.mass_ratio = args.alpha = None
        args.markdown = False
        return cmd_closure(args)
    if module is None or not hasattr(module, fn):
        raise UserError(f"`kinetic {name}` is not available yet ({mod}.{fn} is missing)")
    rc = getattr(module, fn)(args)
    return 0 if rc is None else int(rc)


COMMANDS = {"closure": cmd_closure, "info": cmd_info, "scenes": cmd_scenes, "plan": cmd_plan}


def main(argv=None) -> int:
    """Entry point of the ``kinetic`` console script; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        if args.command in COMMANDS:
            return COMMANDS[args.command](args)
        return _hook(args.command, args)
    except (SceneError, UserError) as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
