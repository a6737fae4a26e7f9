"""Start-up of the command line against the bare imports it cannot avoid (docs/design.md §14,
"Start-up"): the median of 5 wall times of each command, each as a ratio to ``python -c
"import numpy, click, yaml"`` measured in the same run.  Target: within 2x.

    python bench/startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def walls(commands: list[list[str]], repeat: int) -> list[float]:
    """Median wall time (s) of ``repeat`` runs of each command, run in turn (one round runs
    each command once) so that a change of the machine's load touches them alike."""
    times: list[list[float]] = [[] for _ in commands]
    for _ in range(repeat):
        for args, out in zip(commands, times, strict=True):
            start = time.perf_counter()
            subprocess.run(args, check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            out.append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    found = shutil.which("armrl")  # the console script a user runs
    armrl = [found] if found else [sys.executable, "-m", "armrl"]
    with tempfile.TemporaryDirectory() as tmp:
        sample = Path(tmp) / "random.parquet"
        subprocess.run([*armrl, "sample", "--env", "arm", "--n", "200", "-o", str(sample)],
                       check=True, stdout=subprocess.DEVNULL)
        manifest = Path(tmp) / "m.yaml"
        manifest.write_text((REPO / "configs" / "quickstart.yaml").read_text()
                            .replace("artifacts: ../artifacts", f"artifacts: {tmp}/artifacts"))
        subprocess.run([*armrl, "--help"], check=True, stdout=subprocess.DEVNULL)  # warm
        commands = [["--help"], ["fqi", "--help"], ["envs"], ["show", str(sample)],
                    ["status", str(manifest)]]
        reference = [sys.executable, "-c", "import numpy, click, yaml"]
        bare, *seconds = walls([reference, *([*armrl, *c] for c in commands)], args.repeat)
    cached = "off (PYTHONDONTWRITEBYTECODE)" if sys.dont_write_bytecode else "on"
    print(f"median of {args.repeat}, interleaved; bytecode caching {cached}")
    print(f"python -c 'import numpy, click, yaml' (reference): {bare:.3f} s")
    for command, s in zip(commands, seconds, strict=True):
        shown = " ".join(Path(c).name if "/" in c else c for c in command)
        print(f"armrl {shown}: {s:.3f} s, {s / bare:.2f}x the reference "
              f"({'met' if s / bare <= 2 else 'NOT met'}: within 2x)")

if __name__ == "__main__":
    main()
