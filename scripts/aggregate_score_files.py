"""rliable aggregate over seeds of ``auv-gym score --out`` files (both tracks, every tier
they hold): ``<out>/aggregate/`` and ``<out>/suite_per_seed.csv``.

    python scripts/aggregate_score_files.py OUT AGENT FILE-s0.json FILE-s1.json ...

Each file's training seed is read from the name's ``-s<seed>`` suffix. The tables have
settings ``<tier>-mission`` and ``<tier>-leg``, the blind law at 0 and the oracle at 1
(:func:`baselines.imitation.experiment.write_results`, stratified bootstrap).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

from baselines.imitation.experiment import write_results


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print("usage: aggregate_score_files.py OUT AGENT FILE-s<seed>.json ...", file=sys.stderr)
        return 2
    out, agent, files = Path(argv[0]), argv[1], [Path(p) for p in argv[2:]]
    scores = {}
    for path in files:
        m = re.search(r"-s(\d+)$", path.stem)
        if m is None:
            print(f"{path}: name must end in -s<seed>.json", file=sys.stderr)
            return 2
        scores[int(m.group(1))] = json.loads(path.read_text(encoding="utf-8"))["results"]
    result = write_results(out, scores, agent=agent)
    print(result.settings if hasattr(result, "settings") else "written", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
