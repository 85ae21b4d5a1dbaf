# SPDX-License-Identifier: GPL-3.0-or-later
"""Train M2D-Align's encoders on the Dance with Melody pairs and export them to ONNX.

    python -m tools.train_encoders [--pairs build/pairs.npz] [--split tools/split.json] [--epochs 40]
        [--no-triplet] [--no-rhythm] [--out models] [--seed 0]

Losses (paper eq. 4-9): paired L2 between music and dance style embeddings, cross-entropy of both
through one shared style classifier (class-weighted: waltz dominates), a triplet loss with margin
0.5 (anchor a music unit, positive its own dance unit, negative a dance unit of another style in
the batch); for rhythm, cross-entropy of the fusion encoder on the concatenated rhythm embeddings
against the 13 K-means pseudo-labels, plus the paired L2 between the two rhythm embeddings so
that they live in one space the search can compare. Adam, batch 128, lr 1e-3; the epoch with the
lowest held-out loss is kept.
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from tools.encoder_models import DanceEncoder, Heads, MusicEncoder
from tools.rhythm_labels import assign_labels, fit_centroids, save_centroids
from tools.shared_data import ENCODER_ARTIFACTS, REPO

STYLES = ("C", "R", "T", "W")


def load_pairs(pairs_path: Path, split_path: Path):
    data = dict(np.load(pairs_path))
    split = json.loads(split_path.read_text())
    names = data["dance_names"].tolist()
    test_ids = [names.index(n) for n in split["test"]]
    is_test = np.isin(data["dance"], test_ids)
    return data, ~is_test, is_test


def tensors(data, mask, labels):
    keys = ("music_logmel", "music_rhythm", "dance_rot6d", "dance_rhythm")
    out = [torch.from_numpy(np.ascontiguousarray(data[k][mask])).float() for k in keys]
    return out + [torch.from_numpy(data["style"][mask]), torch.from_numpy(labels[mask])]


def losses(music, dance, heads, batch, use_triplet: bool, use_rhythm: bool, class_weight):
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
        music_pred = heads.style(ms).argmax(1).numpy()
        dance_pred = heads.style(ds).argmax(1).numpy()
    music.train(), dance.train(), heads.train()
    return ms.numpy(), mr.numpy(), ds.numpy(), dr.numpy(), music_pred, dance_pred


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


def retrieval(ms, mr, ds, dr):
    """Rank of each music unit's own dance unit among all held-out dance units (style + rhythm distance)."""
    from pcdance_addon.synthesis.costs import embedding_distance

    dist = embedding_distance(ms, ds) + embedding_distance(mr, dr)
    ranks = (dist < np.diag(dist)[:, None]).sum(1) + 1
    return {"median_rank": float(np.median(ranks)), "recall_at_10": float((ranks <= 10).mean()), "pool": len(ranks)}


def train(args) -> dict:
    torch.manual_seed(args.seed)
    np.random.seed(args.seed)
    torch.set_num_threads(2)
    data, train_mask, test_mask = load_pairs(args.pairs, args.split)
    centroids = fit_centroids(data["music_beat"][train_mask], seed=args.seed)
    labels = assign_labels(data["music_beat"], centroids)
    train_t, test_t = tensors(data, train_mask, labels), tensors(data, test_mask, labels)
    counts = np.bincount(data["style"][train_mask], minlength=4).astype(np.float64)
    class_weight = torch.tensor(counts.sum() / np.maximum(counts, 1) / 4, dtype=torch.float32)
    music, dance, heads = MusicEncoder(), DanceEncoder(), Heads()
    params = [*music.parameters(), *dance.parameters(), *heads.parameters()]
    opt = torch.optim.Adam(params, lr=1e-3)
    n = len(train_t[0])
    best, history = (np.inf, None, 0), []
    start = time.perf_counter()
    for epoch in range(args.epochs):
        perm = torch.randperm(n)
        for i in range(0, n, 128):
            batch = [t[perm[i : i + 128]] for t in train_t]
            loss = sum(
                losses(music, dance, heads, batch, not args.no_triplet, not args.no_rhythm, class_weight).values()
            )
            opt.zero_grad()
            loss.backward()
            opt.step()
        music.eval(), dance.eval(), heads.eval()
        with torch.no_grad():
            val = losses(music, dance, heads, test_t, not args.no_triplet, not args.no_rhythm, class_weight)
            val_loss = float(sum(val.values()))
        music.train(), dance.train(), heads.train()
        history.append(round(val_loss, 4))
        if val_loss < best[0]:
            state = [m.state_dict() for m in (music, dance, heads)]
            best = (val_loss, [{k: v.clone() for k, v in s.items()} for s in state], epoch + 1)
        print(f"epoch {epoch + 1}: held-out loss {val_loss:.3f}", flush=True)
    if best[1] is not None:  # with --epochs 0 the untrained (random) encoders are evaluated: the floor
        for module, state in zip((music, dance, heads), best[1], strict=True):
            module.load_state_dict(state)
    ms, mr, ds, dr, music_pred, dance_pred = evaluate(music, dance, heads, test_t)
    truth = test_t[4].numpy()
    report = {
        "epochs_run": args.epochs,
        "best_epoch": best[2],
        "held_out_loss": history,
        "train_units": int(train_mask.sum()),
        "test_units": int(test_mask.sum()),
        "music_style_accuracy": accuracy_report(music_pred, truth),
        "dance_style_accuracy": accuracy_report(dance_pred, truth),
        "retrieval": retrieval(ms, mr, ds, dr),
        "seconds": time.perf_counter() - start,
        "triplet": not args.no_triplet,
        "rhythm_alignment": not args.no_rhythm,
    }
    return {"report": report, "music": music, "dance": dance, "centroids": centroids, "test": test_t}


def export(music, dance, test_t, out: Path) -> dict:
    """Export both encoders (dynamic batch), check onnxruntime against PyTorch, save reference I/O."""
    import onnxruntime as ort

    out.mkdir(parents=True, exist_ok=True)
    music.eval(), dance.eval()
    specs = {
        "music_encoder.onnx": (music, (test_t[0][:4], test_t[1][:4]), ["logmel", "rhythm"]),
        "dance_encoder.onnx": (dance, (test_t[2][:4], test_t[3][:4]), ["rot6d", "rhythm"]),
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
    ENCODER_ARTIFACTS.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(ENCODER_ARTIFACTS / "encoder_reference_io.npz", **reference)
    return parity


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=Path, default=REPO / "build" / "pairs.npz")
    parser.add_argument("--split", type=Path, default=REPO / "tools" / "split.json")
    parser.add_argument("--epochs", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-triplet", action="store_true")
    parser.add_argument("--no-rhythm", action="store_true")
    parser.add_argument("--out", type=Path, default=None, help="export the ONNX models here (the full model only)")
    parser.add_argument("--report", type=Path, default=None, help="write the figures as JSON")
    args = parser.parse_args(argv)
    result = train(args)
    report = result["report"]
    if args.out:
        report["onnx_parity_max_abs"] = export(result["music"], result["dance"], result["test"], args.out)
        save_centroids(
            ENCODER_ARTIFACTS / "rhythm_centroids.npz", result["centroids"], f"K-means seed {args.seed}, training split"
        )
    text = json.dumps(report, indent=1)
    if args.report:
        args.report.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
