"""Write the SRDF of a URDF: its adjacent link pairs and the pairs that touch in every sample.

The sampling (`planner.sets.collision.always_touching_pairs`: seeded random in-limit
configurations, coal distances between the geometries of every non-adjacent link pair) runs
here once, so that building a `CollisionModel` only reads the file. Reasons follow MoveIt's
setup assistant: "Adjacent" for links joined by a joint, "Always" for pairs in contact in every
sample. Pairs never found in contact ("Never" in MoveIt) are not written: a sampled "never" is
no certificate, and such pairs stay checked.

Run:
    python scripts/make_srdf.py URDF [OUT] [--samples 2000] [--seed 0]
    (OUT defaults to the SRDF beside the URDF: same folder and stem, suffix .srdf)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from planner.errors import PlannerError
from planner.robot.model import load_robot
from planner.sets.collision import SELF_SAMPLES, always_touching_pairs
from planner.sets.collision.geometry import joint_link_names
from planner.sets.collision.srdf import ADJACENT, ALWAYS, srdf_path, srdf_text


def srdf_for(urdf: Path, n_samples: int = SELF_SAMPLES, seed: int = 0) -> str:
    """The SRDF text of a URDF (adjacent pairs, then the always-touching ones).

    Raises:
        PlannerError: the URDF does not load or its collision geometry is missing.
    """
    robot = load_robot(urdf)
    names = joint_link_names(robot)
    links = [names.get(j, f"link{j}") for j in range(8)]
    entries = [(links[j], links[j + 1], ADJACENT) for j in range(7)]
    entries += [(a, b, ALWAYS) for a, b in always_touching_pairs(robot, n_samples, seed)]
    note = (
        f"written by scripts/make_srdf.py from {urdf.name} ({n_samples} sampled configurations, "
        f"seed {seed}); no pair of non-adjacent links touched in every sample"
        if len(entries) == 7
        else f"written by scripts/make_srdf.py from {urdf.name} ({n_samples} sampled "
        f"configurations, seed {seed})"
    )
    return srdf_text(robot.model.name or urdf.stem, entries, note)


def main(argv: list[str] | None = None) -> int:
    """Write the SRDF; exit code 0, or 2 with one line on stderr for a bad URDF."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("urdf", type=Path, help="the robot's URDF")
    ap.add_argument("out", type=Path, nargs="?", help="SRDF to write (default: beside the URDF)")
    ap.add_argument("--samples", type=int, default=SELF_SAMPLES, help="configurations sampled")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sampling")
    args = ap.parse_args(argv)
    try:
        text = srdf_for(args.urdf, args.samples, args.seed)
    except PlannerError as exc:
        print(f"make_srdf: {exc}", file=sys.stderr)
        return 2
    out = args.out or srdf_path(args.urdf)
    out.write_text(text)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
