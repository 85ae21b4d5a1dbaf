# SPDX-License-Identifier: GPL-3.0-or-later
"""Check the Dance with Melody joint layout on the real set and report the rotation fit's error.

    python -m tools.checks.check_dance_with_melody [--limit N]

Per dance: frames, the fit's mean and max joint error (cm, FK of the fitted rotations against the
placed canonical joints), where the ankle projects on each foot pair (0 = point 11/20, 1 = point
10/19: above 0.5 means 10/19 are heels), and the net turn in turns (positive = to the dancer's right,
clockwise seen from above, under the right-handed reading of the frame).
"""

import argparse
from dataclasses import dataclass

import numpy as np

from tools.data.dance_with_melody import load_dance, read_points
from tools.data.shared_data import data_set


@dataclass
class DanceCheck:
    name: str
    frames: int
    fit_mean_cm: float
    fit_max_cm: float
    ankle_on_foot: float
    net_turns: float


def check_dance(folder) -> DanceCheck:
    points = read_points(folder / "skeletons.json")
    dance = load_dance(folder)
    ratios = []
    for heel, toe, ankle in ((10, 11, 9), (19, 20, 18)):
        foot = points[:, heel] - points[:, toe]
        ratios.append(np.mean(np.sum((points[:, ankle] - points[:, toe]) * foot, -1) / np.sum(foot * foot, -1)))
    # Heading from the hip line (left hip 16 minus right hip 7); a rise of this angle turns the
    # line from +x towards +z, which is clockwise seen from above in a right-handed y-up frame.
    hips = points[:, 16] - points[:, 7]
    yaw = np.unwrap(np.arctan2(hips[:, 2], hips[:, 0]))
    return DanceCheck(
        folder.name,
        len(points),
        float(dance.fit.error.mean()),
        float(dance.fit.error.max()),
        float(np.mean(ratios)),
        float((yaw[-1] - yaw[0]) / (2 * np.pi)),
    )


def check_all(limit=None) -> list[DanceCheck]:
    folders = sorted(p for p in data_set("dance-with-melody").iterdir() if p.name.startswith("DANCE_"))
    return [check_dance(f) for f in folders[:limit]]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=None)
    args = parser.parse_args(argv)
    checks = check_all(args.limit)
    print("| dance | frames | fit mean (cm) | fit max (cm) | ankle on foot | net turns |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for c in checks:
        print(
            f"| {c.name} | {c.frames} | {c.fit_mean_cm:.2f} | {c.fit_max_cm:.1f} | "
            f"{c.ankle_on_foot:.2f} | {c.net_turns:+.1f} |"
        )
    frames = np.array([c.frames for c in checks])
    means = np.array([c.fit_mean_cm for c in checks])
    print(
        f"\n{len(checks)} dances, {frames.sum()} frames: fit error mean {np.average(means, weights=frames):.2f} cm "
        f"(per dance {means.min():.2f} to {means.max():.2f}), max {max(c.fit_max_cm for c in checks):.1f} cm; "
        f"heels are 10/19 in {sum(c.ankle_on_foot > 0.5 for c in checks)} of {len(checks)}; "
        f"net turn to the right in {sum(c.net_turns > 0 for c in checks)} of {len(checks)}"
    )


if __name__ == "__main__":
    main()
