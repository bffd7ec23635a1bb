"""Regenerate the README's two pictures: python3 docs/make_readme_picture.py [--out DIR].

``readme_plan.png``: the plan LCgMQL learns for examples/reach_avoid_5x5.toml with seed 0 (arrows per
robot, coloured by option kind). ``readme_product.svg``: the verifier's product of that certified plan with
the task automaton, the witness lasso in red, laid out in rows so it fits half a page. Both go to
docs/img/ by default. ``tests/docs/test_docs_pictures.py`` runs this script into a temporary folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ltlrl.envs import GridWorld, load_scenario
from ltlrl.errors import LtlrlError
from ltlrl.learning import learn
from ltlrl.render.graphviz import render_dot
from ltlrl.render.notebook import compact_nodes, wrap_rows
from ltlrl.verify import certificate_to_dot, verify_policy

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_tutorial_pictures import MAX_DRAWN, draw_plan  # the sibling script

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "examples" / "reach_avoid_5x5.toml"
SEED = 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img",
                        help="output folder (default: %(default)s)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    sc = load_scenario(SCENARIO)
    res = learn(sc, seed=SEED)
    cert = verify_policy(sc, res.policy, backend="builtin")
    if not cert.certified or cert.witness is None:
        raise LtlrlError(f"the learned plan for {sc.name} (seed {SEED}) is not certified: "
                         f"{cert.explain().splitlines()[0]}")
    steps = [s.to_json() for s in cert.witness.steps]
    if cert.witness.cycle:
        steps.append(cert.witness.cycle[0].to_json())  # close the loop on the picture
    assert cert.plan_cost is not None
    prefix, cycle = cert.plan_cost
    world = GridWorld.from_scenario(sc, use_options=res.config.use_options)
    plan_png = draw_plan(world, steps, args.out / "readme_plan.png",
                         title=f"learned plan, certified (prefix {prefix}, cycle {cycle})")
    dot = certificate_to_dot(cert, max_nodes=MAX_DRAWN, title=f"{cert.formula}: certified")
    dot = wrap_rows(compact_nodes(dot), per_row=3)  # three states per row: fits half a page
    product_svg = render_dot(dot, args.out / "readme_product.svg")
    for p in (plan_png, product_svg):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
