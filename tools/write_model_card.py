# SPDX-License-Identifier: GPL-3.0-or-later
"""Write models/encoders.md from the training reports in build/train (see `make train`)."""

import hashlib
import json

from tools.shared_data import ENCODER_ARTIFACTS as ARTIFACTS
from tools.shared_data import REPO

TRAIN = REPO / "build" / "train"
MODELS = REPO / "models"


def _acc(block):
    per = ", ".join(f"{k} {100 * v:.1f} %" for k, v in block["per_class"].items())
    return f"{100 * block['overall']:.1f} % overall, {100 * block['balanced']:.1f} % balanced ({per})"


def main():
    reports = {k: json.loads((TRAIN / f"{k}.json").read_text()) for k in ("full", "no_triplet", "no_rhythm", "random")}
    split = json.loads((REPO / "tools" / "split.json").read_text())
    full = reports["full"]
    lines = [
        "# M2D-Align encoders",
        "",
        "`music_encoder.onnx` (log-mel [N,1,96,200], rhythm [N,2,200]) and `dance_encoder.onnx` (rot6d [N,6,22,60],",
        "rhythm [N,5,60]), each giving a style and a rhythm embedding [N,32]. Beside them, not shipped (nothing",
        "loads them at run time): `tools/encoder_artifacts/rhythm_centroids.npz`, the 13 K-means pseudo-label",
        "centroids, and `tools/encoder_artifacts/encoder_reference_io.npz`, PyTorch's outputs at export for the",
        "parity test.",
        "",
        "- Data: Dance with Melody (Tang et al. 2018), the 39 dances with songs, paired per 2-s unit through",
        "  `start_position` (tools/paired_dataset.py). The data itself never ships; these weights do.",
        f"- Split (tools/split.json, seed {split['seed']}, whole dances, stratified by style): {len(split['train'])} "
        f"training dances ({full['train_units']} units), {len(split['test'])} held out ({full['test_units']} units): "
        f"{', '.join(split['test'])}.",
        f"- Training: `make train`; Adam, batch 128, lr 1e-3, {full['epochs_run']} epochs, the epoch with the",
        f"  lowest held-out loss kept (epoch {full['best_epoch']}); {full['seconds']:.0f} s on 2 CPU cores.",
        "  The paper ran 1000 epochs.",
        "- Losses: paired L2 + shared-classifier cross-entropy (class-weighted) + triplet (margin 0.5, hardest",
        "  negative of another style in the batch); rhythm: fusion cross-entropy on the 13 pseudo-labels + paired L2.",
        f"- ONNX parity at export (max abs difference to PyTorch): {full['onnx_parity_max_abs']}.",
        "",
        "## Held-out figures",
        "",
        f"- Music style accuracy: {_acc(full['music_style_accuracy'])}.",
        f"- Dance style accuracy: {_acc(full['dance_style_accuracy'])}.",
        "  (The held-out set has no tango: the only tango dance is in training.)",
        "  The paper reports 74.1 % on its own data.",
        "",
        "| model | median rank of own dance unit | recall at 10 | music style (balanced) | dance style (balanced) |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for key, label in (
        ("full", "full"),
        ("no_triplet", "without triplet"),
        ("no_rhythm", "without rhythm alignment"),
        ("random", "untrained (floor)"),
    ):
        r = reports[key]
        lines.append(
            f"| {label} | {r['retrieval']['median_rank']:.0f} of {r['retrieval']['pool']} | "
            f"{100 * r['retrieval']['recall_at_10']:.1f} % | {100 * r['music_style_accuracy']['balanced']:.1f} % | "
            f"{100 * r['dance_style_accuracy']['balanced']:.1f} % |"
        )
    lines += [
        "",
        "Caveats, measured here, not assumed:",
        "- The epoch is chosen on the held-out dances' loss: there is no separate validation split yet, so the",
        "  held-out figures are slightly optimistic.",
        "- Style and rhythm are separate networks, so with the same seed the run without rhythm alignment has",
        "  exactly the full model's style figures; only its rhythm embeddings (untrained) differ.",
        "- On this data the paper's ablation claims do not hold: without the triplet loss the music classifier is",
        "  better balanced and retrieval is no worse, and the rhythm alignment does not improve retrieval. The",
        "  pairs are matched through `start_position` at 25 fps; tools/check_dance_alignment.py later found the",
        "  set's clock 1.4 % off (the dances lock to the beat at 24.65 fps), so these pairs drift by up to half a",
        "  unit within an excerpt, which limits what a rhythm alignment can learn.",
        "",
        "## Files",
        "",
    ]
    for folder, name in (
        (MODELS, "music_encoder.onnx"),
        (MODELS, "dance_encoder.onnx"),
        (ARTIFACTS, "rhythm_centroids.npz"),
        (ARTIFACTS, "encoder_reference_io.npz"),
    ):
        where = folder.relative_to(REPO)
        lines.append(f"- `{where}/{name}`: SHA-256 `{hashlib.sha256((folder / name).read_bytes()).hexdigest()}`")
    (MODELS / "encoders.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {MODELS / 'encoders.md'}")


if __name__ == "__main__":
    main()
