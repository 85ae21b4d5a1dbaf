# SPDX-License-Identifier: GPL-3.0-or-later
"""Train M2D-Align's encoders on the Dance with Melody pairs and export them to ONNX.

    python -m tools.train.train_encoders [--pairs build/pairs.npz] [--split tools/data/split.json] [--epochs 60]
        [--fold K] [--no-triplet] [--no-rhythm] [--seed 0] [--threads 1] [--out DIR] [--artifacts DIR]
        [--report F]

Losses (paper eq. 4-9): paired L2 between music and dance style embeddings, cross-entropy of both
through one shared style classifier, a triplet loss with margin 0.5 (anchor a music unit, positive
its own dance unit, negative a dance unit of another style in the batch); for rhythm,
cross-entropy of the fusion encoder on the concatenated rhythm embeddings against the 13 K-means
pseudo-labels, plus the paired L2 between the two rhythm embeddings so that they live in one space
the search can compare. Adam, batch 128, lr 1e-3.

Data (tools/data/paired_dataset.py): the training dances' music units with their augmented copies
(time-stretch of both, pitch shift, the dance's mirror image), drawn by tools/train/training_batches.py:
as many pairs an epoch as the training dances have original units, each style equally likely, a
mirror image half the time, a gain of 0 to -6 dB on the music unit.

Two uses. With ``--fold K``, training leaves out cross-validation fold K of tools/data/split.json and
records the validation loss of every epoch on it (the fold's original pairs, each style weighted
equally): tools/train/train_seeds.py picks the epoch count from the folds' mean. Without it, training
uses every dance outside the test split for ``--epochs`` epochs and keeps the last: the final fit.
The test dances are read once, after training.

Deterministic on one machine: the seed sets torch's and the sampler's generators and the K-means
of the pseudo-labels; torch runs deterministic algorithms on ``--threads`` threads.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from pcdance_addon.errors import PCDanceError
from tools.data.paired_dataset import STYLES, load_pairs, original_pairs, split_masks
from tools.data.rhythm_labels import assign_labels, fit_centroids, save_centroids
from tools.data.shared_data import REPO, SPLIT_FILE
from tools.train.encoder_models import DanceEncoder, Heads, MusicEncoder
from tools.train.training_batches import EPOCHS, augmented_arrays, balanced_weights, draw_epoch

BATCH = 128


def batch_tensors(data, music_rows, mirror, gain_db, labels):
    """One training batch as tensors (tools/training_batches.augmented_arrays), with styles and pseudo-labels."""
    arrays = augmented_arrays(data, music_rows, mirror, gain_db)
    out = [torch.from_numpy(np.ascontiguousarray(a)).float() for a in arrays]
    return out + [torch.from_numpy(data["music_style"][music_rows]), torch.from_numpy(labels[music_rows])]


def pair_tensors(pairs, mask, labels):
    keys = ("music_logmel", "music_rhythm", "dance_rot6d", "dance_rhythm")
    out = [torch.from_numpy(np.ascontiguousarray(pairs[k][mask])).float() for k in keys]
    return out + [torch.from_numpy(pairs["style"][mask]), torch.from_numpy(labels[mask])]


def losses(music, dance, heads, batch, use_triplet: bool, use_rhythm: bool, class_weight=None):
    logmel, mrhythm, rot6d, drhythm, style, plabel = batch
    ms, mr = music(logmel, mrhythm)
    ds, dr = dance(rot6d, drhythm)
    out = {"pair": (ms - ds).norm(dim=1).mean()}
    out["cls"] = F.cross_entropy(heads.style(ms), style, weight=class_weight) + F.cross_entropy(
        heads.style(ds), style, weight=class_weight
    )
    if use_triplet:
        other = style[None, :] != style[:, None]  # candidates of another style
        d_pos = ((ms - ds) ** 2).sum(1)
        d_all = ((ms[:, None, :] - ds[None, :, :]) ** 2).sum(-1)
        # The hardest negative of another style in the batch.
        d_neg = torch.where(other, d_all, torch.full_like(d_all, float("inf"))).min(dim=1).values
        valid = torch.isfinite(d_neg)
        out["triplet"] = F.relu(d_pos[valid] - d_neg[valid] + 0.5).mean() if valid.any() else ms.sum() * 0
    if use_rhythm:
        out["rhythm"] = F.cross_entropy(heads(mr, dr), plabel) + (mr - dr).norm(dim=1).mean()
    return out


def evaluate(music, dance, heads, batch):
    music.eval(), dance.eval(), heads.eval()
    with torch.no_grad():
        ms, mr = music(batch[0], batch[1])
        ds, dr = dance(batch[2], batch[3])
        music_prob = torch.softmax(heads.style(ms), dim=1).numpy()
        dance_pred = heads.style(ds).argmax(1).numpy()
    music.train(), dance.train(), heads.train()
    return ms.numpy(), mr.numpy(), ds.numpy(), dr.numpy(), music_prob, dance_pred


def accuracy_report(pred, truth):
    per_class = {}
    for k, name in enumerate(STYLES):
        sel = truth == k
        if sel.any():
            per_class[name] = float((pred[sel] == k).mean())
    return {
        "overall": float((pred == truth).mean()),
        "balanced": float(np.mean(list(per_class.values()))),
        "per_class": per_class,
    }


def retrieval_ranks(ms, mr, ds, dr) -> np.ndarray:
    """Rank of each music unit's own dance unit among all test dance units (style + rhythm distance)."""
    from pcdance_addon.synthesis.costs import embedding_distance

    dist = embedding_distance(ms, ds) + embedding_distance(mr, dr)
    return (dist < np.diag(dist)[:, None]).sum(1) + 1


def song_majority(music_prob: np.ndarray, dance_ids: np.ndarray, truth: np.ndarray) -> dict:
    """Per test dance: the style with the highest mean probability over its units, against its own."""
    out = {}
    for d in np.unique(dance_ids):
        sel = dance_ids == d
        out[int(d)] = {"truth": int(truth[sel][0]), "found": int(music_prob[sel].mean(axis=0).argmax())}
    return out


def train(args) -> dict:
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(args.seed)
    data, masks = load_pairs(args.pairs, args.split, args.fold)
    pairs = original_pairs(data)
    pmask = split_masks(data, masks)
    centroids = fit_centroids(pairs["music_beat"][pmask["train"]], seed=args.seed)
    music_labels = assign_labels(data["music_beat"], centroids)
    pair_labels = assign_labels(pairs["music_beat"], centroids)
    validating = bool(pmask["validation"].any())
    val_t = pair_tensors(pairs, pmask["validation"], pair_labels) if validating else None
    test_t = pair_tensors(pairs, pmask["test"], pair_labels)
    # The balanced sampler: every style equally likely, every row of a style equally likely.
    train_rows = np.flatnonzero(masks["train"])
    weight = balanced_weights(data["music_style"][train_rows])
    per_epoch = int(pmask["train"].sum())
    # The validation loss weighs each style equally, as the sampler does in training.
    val_counts = np.bincount(pairs["style"][pmask["validation"]], minlength=len(STYLES)).astype(np.float64)
    val_weight = torch.tensor(
        np.where(val_counts > 0, val_counts.sum() / np.maximum(val_counts, 1) / (val_counts > 0).sum(), 0.0),
        dtype=torch.float32,
    )
    music, dance, heads = MusicEncoder(), DanceEncoder(), Heads()
    params = [*music.parameters(), *dance.parameters(), *heads.parameters()]
    opt = torch.optim.Adam(params, lr=1e-3)
    nets = torch.nn.ModuleDict({"music": music, "dance": dance, "heads": heads})
    # With --ema, what is validated, evaluated and exported is the exponential moving average of
    # the weights (and BatchNorm statistics) over the batches: the last epoch's state is noisy.
    ema = None
    if args.ema:
        from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn

        ema = AveragedModel(nets, multi_avg_fn=get_ema_multi_avg_fn(args.ema), use_buffers=True)
    history = []
    use = {"use_triplet": not args.no_triplet, "use_rhythm": not args.no_rhythm}
    start = time.perf_counter()
    for epoch in range(args.epochs):
        drawn, mirror, gain = draw_epoch(rng, train_rows, weight, per_epoch)
        for i in range(0, per_epoch, BATCH):
            sl = slice(i, i + BATCH)
            batch = batch_tensors(data, drawn[sl], mirror[sl], gain[sl], music_labels)
            loss = sum(losses(music, dance, heads, batch, **use).values())
            opt.zero_grad()
            loss.backward()
            opt.step()
            if ema is not None:
                ema.update_parameters(nets)
        evaluated = ema.module if ema is not None else nets
        if not validating:  # the final fit: the last epoch is kept, the count chosen by the folds
            print(f"epoch {epoch + 1}", flush=True)
            continue
        evaluated.eval()
        with torch.no_grad():
            val_loss = losses(
                evaluated["music"], evaluated["dance"], evaluated["heads"], val_t, **use, class_weight=val_weight
            )
            val_loss = float(sum(val_loss.values()))
        nets.train()
        history.append(round(val_loss, 4))
        print(f"epoch {epoch + 1}: validation loss {val_loss:.3f}", flush=True)
    seconds = time.perf_counter() - start
    final = ema.module if ema is not None else nets
    music, dance, heads = final["music"], final["dance"], final["heads"]
    report = {
        "seed": args.seed,
        "threads": args.threads,
        "epochs_run": args.epochs,
        "fold": args.fold,
        "validation_loss": history,
        "train_units": int(pmask["train"].sum()),
        "train_rows_with_augmentation": len(train_rows),
        "validation_units": int(pmask["validation"].sum()),
        "test_units": int(pmask["test"].sum()),
        "seconds": seconds,
        "triplet": not args.no_triplet,
        "rhythm_alignment": not args.no_rhythm,
        "ema": args.ema,
    }
    # A fold run chooses the epoch count: it reads its fold, never the test dances.
    parts = [("validation", val_t, pmask["validation"])] if validating else [("test", test_t, pmask["test"])]
    for part, tensors, mask in parts:
        ms, mr, ds, dr, music_prob, dance_pred = evaluate(music, dance, heads, tensors)
        truth = tensors[4].numpy()
        music_pred = music_prob.argmax(1)
        report[part] = {
            "music_style_accuracy": accuracy_report(music_pred, truth),
            "dance_style_accuracy": accuracy_report(dance_pred, truth),
            "songs": song_majority(music_prob, pairs["dance"][mask], truth),
            # Per unit, for intervals over the dances (tools/train/write_model_card.py).
            "units": {
                "dance": pairs["dance"][mask].tolist(),
                "truth": truth.tolist(),
                "music_pred": music_pred.tolist(),
                "dance_pred": dance_pred.tolist(),
                "rank": retrieval_ranks(ms, mr, ds, dr).tolist(),
            },
        }
    return {"report": report, "music": music, "dance": dance, "centroids": centroids, "test": test_t}


def export(music, dance, example_t, out: Path, artifacts: Path | None) -> dict:
    """Export both encoders (dynamic batch) into ``out``, check onnxruntime against PyTorch; with
    ``artifacts``, save PyTorch's reference outputs there for the parity test."""
    import onnxruntime as ort

    out.mkdir(parents=True, exist_ok=True)
    music.eval(), dance.eval()
    specs = {
        "music_encoder.onnx": (music, (example_t[0][:4], example_t[1][:4]), ["logmel", "rhythm"]),
        "dance_encoder.onnx": (dance, (example_t[2][:4], example_t[3][:4]), ["rot6d", "rhythm"]),
    }
    parity, reference = {}, {}
    for name, (module, example, inputs) in specs.items():
        path = out / name
        dynamic = {k: {0: "units"} for k in [*inputs, "style", "rhythm_embedding"]}
        torch.onnx.export(
            module,
            example,
            str(path),
            input_names=inputs,
            output_names=["style", "rhythm_embedding"],
            dynamic_axes=dynamic,
            dynamo=False,
            opset_version=17,
        )
        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        feed = {k: v.numpy() for k, v in zip(inputs, example, strict=True)}
        got = session.run(None, feed)
        with torch.no_grad():
            want = [t.numpy() for t in module(*example)]
        parity[name] = float(max(np.abs(g - w).max() for g, w in zip(got, want, strict=True)))
        prefix = name.split("_")[0]
        for k, v in feed.items():
            reference[f"{prefix}_{k}"] = v
        reference[f"{prefix}_style"], reference[f"{prefix}_rhythm_embedding"] = want
    if artifacts:
        artifacts.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(artifacts / "encoder_reference_io.npz", **reference)
    return parity


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=Path, default=REPO / "build" / "pairs.npz")
    parser.add_argument("--split", type=Path, default=SPLIT_FILE)
    parser.add_argument("--epochs", type=int, default=EPOCHS)
    parser.add_argument(
        "--fold", type=int, default=None, help="validate on this fold of tools/data/split.json, train on the rest"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--ema", type=float, default=0.0, help="keep a moving average of the weights, this decay a batch"
    )
    parser.add_argument("--threads", type=int, default=1, help="torch threads (pinned: results depend on it)")
    parser.add_argument("--no-triplet", action="store_true")
    parser.add_argument("--no-rhythm", action="store_true")
    parser.add_argument("--out", type=Path, default=None, help="export the ONNX models here")
    parser.add_argument(
        "--artifacts", type=Path, default=None, help="write the rhythm centroids and the parity reference here"
    )
    parser.add_argument("--report", type=Path, default=None, help="write the figures as JSON")
    args = parser.parse_args(argv)
    try:
        result = train(args)
    except PCDanceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    report = result["report"]
    if args.out:
        parity = export(result["music"], result["dance"], result["test"], args.out, args.artifacts)
        report["onnx_parity_max_abs"] = parity
    if args.artifacts:
        save_centroids(
            args.artifacts / "rhythm_centroids.npz", result["centroids"], f"K-means seed {args.seed}, training split"
        )
    text = json.dumps(report, indent=1)
    if args.report:
        args.report.parent.mkdir(parents=True, exist_ok=True)
        args.report.write_text(text + "\n")
    print(json.dumps({k: v for k, v in report.items() if k not in ("validation", "test")}, indent=1))
    for part in [p for p in ("validation", "test") if p in report]:
        print(part, json.dumps(report[part]["music_style_accuracy"]), json.dumps(report[part]["songs"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
