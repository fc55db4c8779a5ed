"""``kinetic closure``: Maxwellian-closure temperatures, or a T_1/T_2 table over mass ratios and
restitution coefficients."""
from __future__ import annotations

from .common import EXIT_NOT_CONVERGED, EXIT_OK, UserError, check_output, scene_from_args

__all__ = ["add_arguments", "main"]


def add_arguments(p) -> None:
    p.add_argument("--mass-ratio", help="comma-separated m_1/m_2 values (m_2 = m_1/ratio): "
                                        "print a T_1/T_2 table")
    p.add_argument("--alpha", help="comma-separated common restitution values for the table")
    p.add_argument("--markdown", action="store_true", help="print the table as Markdown")


def _floats(text: str, what: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--{what} = {text!r}: expected comma-separated numbers") from None


def main(args) -> int:
    from ..closure_output import closure_dataset, closure_table
    from ..dataset import write_dataset
    from ..report import summary

    out = check_output(args.output)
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
        print(_format_table(scene, mr, al, closure_table(scene, mr, al), args.markdown))
        return EXIT_OK
    ds = closure_dataset(scene)
    print(summary(ds))
    if out is not None:
        write_dataset(ds, out)
        print(f"wrote {out}")
    return EXIT_OK if int(ds["status"].values) == 0 else EXIT_NOT_CONVERGED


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
