# SPDX-License-Identifier: GPL-3.0-or-later
"""`make eval`'s figures: PNGs of the metrics by row, a contact sheet and the cuts of one dance."""

from pathlib import Path

import numpy as np

from pcdance_addon.motion.beats import motion_beats
from pcdance_addon.synthesis.compose import compose
from pcdance_addon.timing import TARGET_FPS as FPS
from tools.eval.harness import REAL, Dance, Harness


def write_figures(h: Harness, dances: dict, results: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    song = h.songs[0]
    full = dances["PC-Dance (full)"][0]
    real = dances[REAL][0]
    # 1. Music beats against motion beats.
    fig, ax = plt.subplots(figsize=(10, 2.6))
    span = min(20.0, song.n_units * 2.0)
    for b in song.beats[song.beats < span]:
        ax.axvline(b, color="0.75", lw=1)
    for y, (label, d) in enumerate((("real", real), ("PC-Dance", full))):
        mb = motion_beats(d.positions, FPS)
        mb = mb[mb < span]
        ax.plot(mb, np.full(len(mb), y), "|", ms=18, mew=2, label=label)
    ax.set_yticks([0, 1], ["real dance", "PC-Dance"])
    ax.set_xlabel(f"time in {song.name}'s excerpt (s); grey: music beats (BeatNet, which the dance is timed to)")
    ax.set_title("Music beats against motion beats (minima of joint speed)")
    fig.tight_layout()
    fig.savefig(out / "beats.png", dpi=110)
    names.append("beats.png")
    plt.close(fig)
    # 2. The cost terms along the chosen path.
    fig, ax = plt.subplots(figsize=(10, 3))
    steps = np.arange(len(full.path)) * 2.0
    for term, values in full.terms.items():
        ax.plot(steps, values, marker=".", label=term)
    ax.set_xlabel("song time (s)")
    ax.set_ylabel("cost")
    ax.set_title(f"Eq. 17 terms along PC-Dance's path for {song.name}")
    ax.legend(ncol=4, fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "cost_terms.png", dpi=110)
    names.append("cost_terms.png")
    plt.close(fig)
    # 3. A cut before and after smoothing.
    fig = _cut_strip(h, full, plt)
    fig.savefig(out / "cut_smoothing.png", dpi=110)
    names.append("cut_smoothing.png")
    plt.close(fig)
    # 4. FID per row.
    fig, ax = plt.subplots(figsize=(10, 3.4))
    rows = list(results)
    x = np.arange(len(rows))
    for k, key in enumerate(("FID_k", "FID_g")):
        means = [np.mean([r[key] for r in results[name]]) for name in rows]
        ax.bar(x + (k - 0.5) * 0.4, means, 0.4, label=key)
    ax.set_xticks(x, [n.replace(" (", "\n(").replace(", ", ",\n") for n in rows], fontsize=7)
    ax.set_ylabel("FID (lower is closer to real)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fid.png", dpi=110)
    names.append("fid.png")
    plt.close(fig)
    # 5. A contact sheet: every row's dance of the same song at the same frames.
    fig = _contact_sheet(dances, song, plt)
    fig.savefig(out / "contact_sheet.png", dpi=90)
    names.append("contact_sheet.png")
    plt.close(fig)
    return names


CONTACT_FRAMES = 8


def _stick_figure(ax, p, color) -> None:
    """Joints ``p`` [22, 3] as a front-view stick figure, centred on the root over the floor."""
    from pcdance_addon.motion.skeleton import PARENTS

    p = p - p[0] * [1, 0, 1]
    for j, parent in enumerate(PARENTS):
        if parent >= 0:
            ax.plot([p[parent, 0], p[j, 0]], [p[parent, 1], p[j, 1]], color=color, lw=1.5)
    ax.set_xlim(-0.9, 0.9)
    ax.set_ylim(-0.1, 2.0)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _contact_sheet(dances: dict, song, plt):
    """One line per row: its dance of ``song`` at the same eight frames across the excerpt."""
    frames = np.linspace(0, song.n_units * 60 - 1, CONTACT_FRAMES).astype(int)
    fig, axes = plt.subplots(len(dances), CONTACT_FRAMES, figsize=(1.3 * CONTACT_FRAMES, 1.6 * len(dances)))
    for r, (name, row_dances) in enumerate(dances.items()):
        d = next(x for x in row_dances if x.song == song.name)
        for c, f in enumerate(frames):
            ax = axes[r, c]
            _stick_figure(ax, d.positions[min(f, len(d.positions) - 1)], f"C{r % 10}")
            if r == 0:
                ax.set_title(f"{f / FPS:.1f} s", fontsize=8)
        axes[r, 0].set_ylabel(name.replace(" (", "\n("), fontsize=6, rotation=0, ha="right", va="center")
    fig.suptitle(f"Every row's dance of {song.name} at the same frames (front view)")
    fig.tight_layout()
    return fig


def _cut_strip(h: Harness, full: Dance, plt):
    """Stick figures (side view) around PC-Dance's first cut, composed with and without smoothing."""
    from pcdance_addon.motion.skeleton import PARENTS

    smooth = compose(h.db, full.path, 4)
    raw = compose(h.db, full.path, 0)
    cut = int(smooth.cuts[0]) if len(smooth.cuts) else 60
    frames = list(range(max(cut - 4, 0), min(cut + 4, smooth.motion.n_frames)))
    fig, axes = plt.subplots(2, len(frames), figsize=(1.4 * len(frames), 4.2), sharey=True)
    for r, (label, composed) in enumerate((("no smoothing", raw), ("smoothed", smooth))):
        pos = composed.motion.positions()
        for c, f in enumerate(frames):
            ax = axes[r, c]
            p = pos[f] - pos[f, 0] * [1, 0, 1]
            for j, parent in enumerate(PARENTS):
                if parent >= 0:
                    ax.plot([p[parent, 0], p[j, 0]], [p[parent, 1], p[j, 1]], color="C0" if r else "C3", lw=2)
            ax.set_xlim(-0.8, 0.8)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_title(f"{f - cut:+d}", fontsize=8)
            if c == 0:
                ax.set_ylabel(label)
    fig.suptitle("Frames around a cut (0 = first frame of the next unit), front view")
    fig.tight_layout()
    return fig
