"""Campbell diagram of the flexible model over the envelope of ``examples/paper.toml``: the link bending bands
against the crank harmonics, the predicted crossings and the dense verification's speed step.

    python -m studies.campbell [--design M A B] [--out results/campbell.png]

Writes the figure and, next to it, ``campbell.json`` (bands, damping, step, crossings). The model is
:mod:`clearance_env.robust.campbell` (docs: robust-design, "Dense verification"); the default design is the
one ``clearance-env design --config examples/paper.toml`` returns (``results/design_paper/design.json``) if present,
else the seed's Table 2 margin-1.4 design.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from baselines.robust import CONFIG
from clearance_env.params import SEED_TABLE2_DESIGNS
from clearance_env.render import require_matplotlib
from clearance_env.robust.campbell import campbell_diagram
from clearance_env.robust.config import load_study


def _default_design() -> tuple[tuple[float, float, float], str]:
    path = Path("results/design_paper/design.json")
    if path.is_file():
        d = json.loads(path.read_text())["design"]
        return (d["m"], d["a"], d["b"]), "the design of `clearance-env design --config examples/paper.toml`"
    cw = SEED_TABLE2_DESIGNS["margin-1.4"]
    return (cw.mass, cw.a, cw.b), "the seed's Table 2 margin-1.4 design"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", type=float, nargs=3, metavar=("M", "A", "B"), default=None)
    ap.add_argument("--out", type=Path, default=Path("results/campbell.png"))
    ap.add_argument("--harmonics", type=int, default=40)
    args = ap.parse_args(argv)
    study = load_study(CONFIG)
    if args.design is None:
        design, label = _default_design()
    else:
        design, label = tuple(args.design), "design (m, a, b) = " + ", ".join(f"{v:g}" for v in args.design)
    env = study.envelope
    sc = study.scenario.with_design(*design).with_omega(env.centre.omega)
    cd = campbell_diagram(sc, study.links, env.omega, points=29, harmonics=args.harmonics)
    crossings = cd.crossings()
    plt = require_matplotlib()
    fig, ax = plt.subplots(figsize=(9.5, 6.0))
    w = cd.omega
    colors = {"crank+coupler": "crimson", "coupler": "royalblue"}
    for name, band in cd.bands.items():
        ax.fill_between(w, band[:, 0], band[:, 1], color=colors[name], alpha=0.25, lw=0)
        ax.plot(w, band[:, 0], color=colors[name], lw=1.0, label=f"{name}: band over a revolution")
        ax.plot(w, band[:, 1], color=colors[name], lw=1.0)
    top = 1.15 * max(b[:, 1].max() for b in cd.bands.values())
    for n in range(1, args.harmonics + 1):
        ax.plot(w, n * w, color="0.55", lw=0.5)
        if n * w[-1] < top:
            ax.annotate(
                f"{n}",
                (w[-1], n * w[-1]),
                fontsize=5,
                color="0.4",
                xytext=(2, -2),
                textcoords="offset points",
            )
    for r in crossings:
        ax.plot(r["omega"], r["frequency"], "o", ms=3, color=colors[r["mode"]])
    ax.axvspan(*env.omega, color="0.9", zorder=-1, label=f"envelope {env.omega[0]:g}-{env.omega[1]:g} rad/s")
    ax.set_ylim(0, top)
    ax.set_xlim(w[0], w[-1])
    ax.set_xlabel("crank speed omega [rad/s]")
    ax.set_ylabel("frequency [rad/s]")
    ax.set_title(
        f"Campbell diagram, {label}: link bending bands vs crank harmonics n omega (grey, n = 1..{args.harmonics});\n"
        f"dots: crossings with a band edge (possible dips). Lowest mode {cd.lowest_frequency:.0f} rad/s, "
        f"zeta = {cd.min_damping_ratio:.4f}: dense step 2 zeta = {cd.relative_step:.4f} omega",
        fontsize=8,
    )
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    plt.close(fig)
    data = {"design": list(design), "design_source": label, **cd.as_dict(), "crossings": crossings}
    args.out.with_suffix(".json").write_text(json.dumps(data, indent=1))
    print(
        f"wrote {args.out}: lowest mode {cd.lowest_frequency:.1f} rad/s, zeta_min {cd.min_damping_ratio:.5f}, "
        f"relative step {cd.relative_step:.5f}, {len(crossings)} crossings in the envelope"
    )
    band = cd.bands["crank+coupler"]
    print(
        f"crank+coupler band at {w[0]:.0f}-{w[-1]:.0f} rad/s: {band[:, 0].min():.0f}-{band[:, 1].max():.0f} rad/s"
    )
    for r in crossings:
        if r["mode"] == "crank+coupler":
            print(
                f"  n = {r['harmonic']:2d} x omega = {r['omega']:6.2f} rad/s meets the {r['edge']} edge "
                f"({r['frequency']:.0f} rad/s), half-power width {r['half_power_width']:.2f} rad/s"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
