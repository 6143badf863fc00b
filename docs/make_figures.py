"""Draw the paper's four simulations (``examples/paper-*.json``) into ``docs/figures/``.

For each scenario: its run with the adaptive planner (``<name>.png``) and the three planners'
routes on one figure (``<name>-compare.png``); for figure 4 also the state mid-run
(``-at40.png``) and an animation (``.gif``). Needs the viz extra. From the repository root:

    python docs/make_figures.py

The figures are deterministic: running this again on the same code gives the same bytes.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from caplan.render import render_gif, render_png

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
OUT = ROOT / "docs" / "figures"

ANIMATED = "paper-fig4-four-plus-two"
AT = 40  # the moment drawn for the animated scenario: both surprises are out by then

BUILTIN_PLANNERS = ("adaptive", "exact_time", "exact_length")


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    sources = sorted(EXAMPLES.glob("paper-*.json"))
    if not sources:
        print(f"no examples/paper-*.json under {ROOT}", file=sys.stderr)
        return 1
    written: list[Path] = []
    for source in sources:
        scenario = json.loads(source.read_text(encoding="utf-8"))
        stem = source.stem
        jobs = [
            (OUT / f"{stem}.png", render_png(scenario, planner="adaptive")),
            (OUT / f"{stem}-compare.png", render_png(scenario, compare=BUILTIN_PLANNERS)),
        ]
        if stem == ANIMATED:
            jobs.append(
                (OUT / f"{stem}-at{AT}.png", render_png(scenario, planner="adaptive", at=AT))
            )
            jobs.append(
                (OUT / f"{stem}.gif", render_gif(scenario, planner="adaptive", max_frames=120))
            )
        for path, image in jobs:
            path.write_bytes(image.data)
            written.append(path)
    total = 0
    for path in written:
        size = path.stat().st_size
        total += size
        print(f"{path.relative_to(ROOT)}  {size / 1024:.0f} KiB")
    print(f"{len(written)} files, {total / 1024:.0f} KiB in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
