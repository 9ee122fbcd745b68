#!/usr/bin/python3
"""Trains icewatch's small ice/water segmentation network and exports it to ONNX (issue 18).

Data: folders written by bench/seg_dataset (rendered frames with the renderer's truth: label
0 outside the reservoir surface, 1 water, 2 ice) and, unless --no-real, the real labelled frame(s)
given with --real (same label codes; by default ../shared/ice-images/stmoritz-ptz-2019-05-07-melt).

Network: a 3-level U-Net (channels --channels, default 8,16,24,32) on 4 input planes: B, G, R as
(x / 255 - 0.5) / 0.25 and the ROI (1 inside, 0 outside); one output plane, the ice logit. The
input height and width must be multiples of 8. measure/seg_model.cc runs the exported file through
cv::dnn with the same input convention.

Augmentation (train only): scale 0.6-1.4, random crop, horizontal flip, water recoloured towards a
random grey / dark / green / brown body colour (--aug strong: 60 % of crops), ice tinted and
darkened to 0.45-1.05 (50 %: mid-grey overcast snow, wet grey ice), global hue rotation (+-60 deg), per-channel gains, brightness, contrast and gamma, greyscale,
Gaussian blur, sensor noise, ROI grown or shrunk by a few pixels (land or lake pixels outside the
label are not scored).

Needs python3-torch, python3-onnx, python3-opencv, python3-numpy (scripts/bootstrap --training).
The tests and the daemon only need the committed .onnx file.

usage: /usr/bin/python3 tools/segnet/train.py --data DIR [--data DIR2] [--no-real]
           [--cpu-minutes M] [--seed S] [--out models/ice_seg_small.onnx]
"""

import argparse
import json
import math
import os
import random
import sys
import time

import cv2
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SHARED = os.path.abspath(os.path.join(ROOT, "..", "shared"))
MELT = os.path.join(SHARED, "ice-images", "stmoritz-ptz-2019-05-07-melt")


# ----------------------------------------------------------------------------------------------
# Network


def block(cin, cout, dilation=1):
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
        nn.Conv2d(cout, cout, 3, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class SmallUNet(nn.Module):
    """Encoder c0 (1/1), c1 (1/2), c2 (1/4), bottleneck c3 (1/8, dilated for context).

    context=True adds a third bottleneck block at dilation 4 (receptive field ~250 instead of
    ~125 work pixels) and a frame-level branch: the bottleneck's mean over the whole frame, through
    a 1x1 convolution, added back at every position, so that a pixel is judged against the frame's
    own light (a mid-grey surface is snow under one sky and water under another)."""

    def __init__(self, channels=(8, 16, 24, 32), context=False):
        super().__init__()
        c0, c1, c2, c3 = channels
        self.enc0 = block(4, c0)
        self.enc1 = block(c0, c1)
        self.enc2 = block(c1, c2)
        bott = [block(c2, c3, dilation=1), block(c3, c3, dilation=2)]
        if context:
            bott.append(block(c3, c3, dilation=4))
        self.bott = nn.Sequential(*bott)
        self.context = (nn.Sequential(nn.Conv2d(c3, c3, 1), nn.ReLU(inplace=True))
                        if context else None)
        self.up2 = nn.ConvTranspose2d(c3, c2, 2, stride=2)
        self.dec2 = block(2 * c2, c2)
        self.up1 = nn.ConvTranspose2d(c2, c1, 2, stride=2)
        self.dec1 = block(2 * c1, c1)
        self.up0 = nn.ConvTranspose2d(c1, c0, 2, stride=2)
        self.dec0 = block(2 * c0, c0)
        self.head = nn.Conv2d(c0, 1, 1)

    def forward(self, x):
        e0 = self.enc0(x)
        e1 = self.enc1(F.max_pool2d(e0, 2))
        e2 = self.enc2(F.max_pool2d(e1, 2))
        b = self.bott(F.max_pool2d(e2, 2))
        if self.context is not None:
            b = b + self.context(F.adaptive_avg_pool2d(b, 1))
        d2 = self.dec2(torch.cat([self.up2(b), e2], 1))
        d1 = self.dec1(torch.cat([self.up1(d2), e1], 1))
        d0 = self.dec0(torch.cat([self.up0(d1), e0], 1))
        return self.head(d0)


def to_input(bgr_u8, roi):
    """HxWx3 uint8 BGR + HxW bool ROI -> 4xHxW float32 (the convention of seg_model.cc)."""
    x = (bgr_u8.astype(np.float32) / 255.0 - 0.5) / 0.25
    return np.concatenate([x.transpose(2, 0, 1), roi[None].astype(np.float32)], 0)


# ----------------------------------------------------------------------------------------------
# Data


class Frame:
    def __init__(self, image, label, name, group):
        self.image = image  # HxWx3 uint8 BGR
        self.label = label  # HxW uint8: 0 outside, 1 water, 2 ice
        self.name = name
        self.group = group  # "snow", "grey", "clear", "open water", "real"


def load_dataset(folder):
    frames = []
    with open(os.path.join(folder, "index.jsonl")) as f:
        for line in f:
            j = json.loads(line)
            img = cv2.imread(os.path.join(folder, j["image"]), cv2.IMREAD_COLOR)
            lab = cv2.imread(os.path.join(folder, j["label"]), cv2.IMREAD_GRAYSCALE)
            if img is None or lab is None:
                sys.exit("train.py: cannot read %s in %s" % (j["image"], folder))
            group = j["surface"] if j["ice_polygons"] > 0 else "open water"
            frames.append(Frame(img, lab, j["image"], group))
    return frames


def load_real(stem):
    img = cv2.imread(stem + ".png", cv2.IMREAD_COLOR)
    if img is None:
        img = cv2.imread(stem + ".jpg", cv2.IMREAD_COLOR)
    lab = cv2.imread(stem + "_label.png", cv2.IMREAD_GRAYSCALE)
    if img is None or lab is None or lab.shape != img.shape[:2] or lab.max() > 2:
        sys.exit("train.py: %s: needs .png/.jpg and a _label.png of the same size (0/1/2)" % stem)
    return Frame(img, lab, os.path.basename(stem), "real")


def hue_rotation(deg):
    """3x3 matrix rotating colours about the grey axis by deg (keeps neutral colours neutral)."""
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    k = 1.0 / 3.0
    sq = math.sqrt(k)
    return np.array(
        [
            [c + (1 - c) * k, k * (1 - c) - sq * s, k * (1 - c) + sq * s],
            [k * (1 - c) + sq * s, c + k * (1 - c), k * (1 - c) - sq * s],
            [k * (1 - c) - sq * s, k * (1 - c) + sq * s, c + k * (1 - c)],
        ],
        np.float32,
    )


def random_body_colour(rng):
    """A BGR body colour for open water: grey, dark, greenish, brownish or bluish."""
    kind = rng.randrange(5)
    v = rng.uniform(30, 120)
    if kind == 0:  # grey
        return np.array([v, v, v]) * rng.uniform(0.95, 1.05, )
    if kind == 1:  # dark
        return np.array([v, v, v]) * 0.5
    if kind == 2:  # greenish
        return np.array([0.8 * v, 1.0 * v, 0.75 * v])
    if kind == 3:  # yellowish / brown
        return np.array([0.6 * v, 0.85 * v, 0.95 * v])
    return np.array([1.1 * v, 0.95 * v, 0.75 * v])  # bluish


# Augmentation strengths: "strong" trained models/ice_seg_small.onnx; "mild" is a test variant.
AUG = {
    "strong": dict(water_p=0.6, ice_p=0.5, ice_gain=0.45, hue_deg=60, contrast=(0.6, 1.3)),
    "mild": dict(water_p=0.4, ice_p=0.35, ice_gain=0.6, hue_deg=30, contrast=(0.75, 1.25)),
}


def augment(frame, crop, rng, nprng, aug=AUG["strong"]):
    img = frame.image
    lab = frame.label
    # Scale, then crop (padding with "outside" when the frame is smaller than the crop).
    s = rng.uniform(0.6, 1.4) if frame.group != "real" else rng.uniform(0.8, 1.6)
    h, w = lab.shape
    nh, nw = max(8, int(round(h * s))), max(8, int(round(w * s)))
    img = cv2.resize(img, (nw, nh), interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)
    lab = cv2.resize(lab, (nw, nh), interpolation=cv2.INTER_NEAREST)
    ph, pw = max(0, crop - nh), max(0, crop - nw)
    if ph or pw:
        img = cv2.copyMakeBorder(img, 0, ph, 0, pw, cv2.BORDER_REFLECT)
        lab = cv2.copyMakeBorder(lab, 0, ph, 0, pw, cv2.BORDER_CONSTANT, value=0)
    h, w = lab.shape
    # Prefer crops with lake in them.
    for _ in range(10):
        y, x = rng.randrange(h - crop + 1), rng.randrange(w - crop + 1)
        if (lab[y : y + crop, x : x + crop] > 0).mean() > 0.2:
            break
    img = img[y : y + crop, x : x + crop].astype(np.float32)
    lab = lab[y : y + crop, x : x + crop].copy()
    if rng.random() < 0.5:
        img, lab = img[:, ::-1].copy(), lab[:, ::-1].copy()
    water, ice = lab == 1, lab == 2
    # Per-class recolouring: water towards another body colour (keeping its texture), ice tinted
    # and darkened (overcast snow at mid-grey, wet or bare grey ice).
    if water.any() and rng.random() < aug["water_p"]:
        lum = img[water].mean(1, keepdims=True)
        target = random_body_colour(rng).astype(np.float32)
        mix = rng.uniform(0.5, 1.0)
        rel = lum / max(1.0, float(lum.mean()))
        img[water] = (1 - mix) * img[water] + mix * target[None] * rel
    if ice.any() and rng.random() < aug["ice_p"]:
        gain = rng.uniform(aug["ice_gain"], 1.05)
        tint = np.array([rng.uniform(0.92, 1.08) for _ in range(3)], np.float32)
        img[ice] = img[ice] * gain * tint[None]
    # Global colour: hue rotation, per-channel gains, brightness / contrast / gamma, greyscale.
    if rng.random() < 0.5:
        img = img @ hue_rotation(rng.uniform(-aug["hue_deg"], aug["hue_deg"])).T
    img = img * np.array([rng.uniform(0.85, 1.15) for _ in range(3)], np.float32)[None, None]
    mean = img.mean()
    lo, hi = aug["contrast"]
    img = (img - mean) * rng.uniform(lo, hi) + mean * rng.uniform(lo, hi)
    img = np.clip(img, 0, 255)
    if rng.random() < 0.3:
        img = 255.0 * (img / 255.0) ** rng.uniform(0.7, 1.4)
    if rng.random() < 0.15:
        img = np.repeat(img.mean(2, keepdims=True), 3, 2)
    if rng.random() < 0.3:
        img = cv2.GaussianBlur(img, (0, 0), rng.uniform(0.3, 1.5))
    if rng.random() < 0.5:
        img = img + nprng.normal(0, rng.uniform(1, 6), img.shape).astype(np.float32)
    img = np.clip(img, 0, 255).astype(np.uint8)
    # ROI: the lake, grown or shrunk by up to 3 px (a drawn or projected shoreline is not exact).
    roi = (lab > 0).astype(np.uint8)
    r = rng.randint(-3, 3)
    if r:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * abs(r) + 1, 2 * abs(r) + 1))
        roi = cv2.dilate(roi, k) if r > 0 else cv2.erode(roi, k)
    x = to_input(img, roi > 0)
    target = (lab == 2).astype(np.float32)
    valid = ((lab > 0) & (roi > 0)).astype(np.float32)
    return x, target, valid


# ----------------------------------------------------------------------------------------------
# Evaluation (full frames, no augmentation)


def predict(model, bgr, roi):
    h, w = roi.shape
    H, W = (h + 7) // 8 * 8, (w + 7) // 8 * 8
    img = cv2.copyMakeBorder(bgr, 0, H - h, 0, W - w, cv2.BORDER_REFLECT)
    r = cv2.copyMakeBorder(roi.astype(np.uint8), 0, H - h, 0, W - w, cv2.BORDER_CONSTANT, value=0)
    with torch.no_grad():
        logit = model(torch.from_numpy(to_input(img, r > 0))[None])[0, 0].numpy()
    return 1.0 / (1.0 + np.exp(-logit[:h, :w]))


def iou(pred_ice, true_ice, valid):
    p, t = pred_ice & valid, true_ice & valid
    u = (p | t).sum()
    return 1.0 if u == 0 else float((p & t).sum()) / float(u)


def evaluate(model, frames):
    model.eval()
    by = {}
    for f in frames:
        valid = f.label > 0
        p = predict(model, f.image, valid) >= 0.5
        by.setdefault(f.group, []).append((iou(p, f.label == 2, valid), p[valid].mean()))
    return {g: (float(np.median([a for a, _ in v])), float(np.mean([b for _, b in v])), len(v))
            for g, v in sorted(by.items())}


def real_figures(model, work_width):
    """Ice IoU on the melt label, ice share on open water and on Milwaukee (RIce-Net: not truth)."""
    model.eval()
    out = {}
    d = os.path.join(SHARED, "ice-images")
    for name, ext, kind in [
        ("stmoritz-ptz-2019-05-07-melt", ".png", "label"),
        ("stmoritz-ptz-2018-11-30-open-water", ".jpg", "open"),
        ("usgs-milwaukee-river-2024-01-13", ".jpg", "ricenet"),
    ]:
        img = cv2.imread(os.path.join(d, name + ext), cv2.IMREAD_COLOR)
        roi = cv2.imread(os.path.join(d, name + "_roi.png"), cv2.IMREAD_GRAYSCALE) > 0
        s = min(1.0, work_width / img.shape[1])
        size = (int(round(img.shape[1] * s)), int(round(img.shape[0] * s)))
        p = predict(model, cv2.resize(img, size, interpolation=cv2.INTER_AREA),
                    cv2.resize(roi.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0)
        p = cv2.resize(p, (img.shape[1], img.shape[0]), interpolation=cv2.INTER_LINEAR) >= 0.5
        res = {"ice_share": float(p[roi].mean())}
        if kind == "label":
            lab = cv2.imread(os.path.join(d, name + "_label.png"), cv2.IMREAD_GRAYSCALE)
            res["ice_iou"] = iou(p, lab == 2, lab > 0)
        elif kind == "ricenet":
            lab = cv2.imread(os.path.join(d, name + "_ricenet-prediction_idx.png"),
                             cv2.IMREAD_GRAYSCALE)
            res["ice_iou_vs_ricenet"] = iou(p, lab == 2, (lab > 0) & roi)
        out[name] = res
    return out


def class_balance_weights(t, v, cap):
    """Per-pixel loss weights (Bx1xHxW) for the labelled pixels v of targets t: in each crop with
    both classes, ice and water each carry half of the crop's labelled weight, no pixel weighing
    more than cap times a uniform pixel; a one-class crop keeps uniform weights."""
    n = v.sum((1, 2, 3), keepdim=True).clamp(min=1)
    n_ice = (t * v).sum((1, 2, 3), keepdim=True)
    n_water = n - n_ice
    both = (n_ice > 0) & (n_water > 0)
    w_ice = torch.where(both, (0.5 * n / n_ice.clamp(min=1)).clamp(max=cap), torch.ones_like(n))
    w_water = torch.where(both, (0.5 * n / n_water.clamp(min=1)).clamp(max=cap),
                          torch.ones_like(n))
    return v * (t * w_ice + (1 - t) * w_water)


def inline_identities(path):
    """OpenCV 4.6's importer rejects Identity nodes; torch's exporter emits them when constant
    folding finds two equal folded tensors. Each becomes its own copy of the initializer."""
    import onnx

    m = onnx.load(path)
    inits = {i.name: i for i in m.graph.initializer}
    keep = []
    for n in m.graph.node:
        if n.op_type == "Identity" and n.input[0] in inits:
            t = onnx.TensorProto()
            t.CopyFrom(inits[n.input[0]])
            t.name = n.output[0]
            m.graph.initializer.append(t)
        else:
            keep.append(n)
    del m.graph.node[:]
    m.graph.node.extend(keep)
    onnx.checker.check_model(m)
    onnx.save(m, path)


# ----------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--data", action="append", required=True, help="seg_dataset output folder")
    ap.add_argument("--real", action="append", default=None,
                    help="labelled real frame stem (STEM.png|jpg + STEM_label.png); default: melt")
    ap.add_argument("--no-real", action="store_true", help="train on rendered frames only")
    ap.add_argument("--real-share", type=float, default=0.15,
                    help="share of the crops drawn from the real frames")
    ap.add_argument("--cpu-minutes", type=float, default=6.0,
                    help="training budget in CPU minutes of this process (the machine is shared)")
    ap.add_argument("--wall-minutes", type=float, default=0.0,
                    help="also stop after this many wall-clock minutes (0: no limit); the "
                         "learning rate follows whichever budget is nearer its end")
    ap.add_argument("--max-steps", type=int, default=100000)
    ap.add_argument("--aug", choices=sorted(AUG), default="strong", help="augmentation strength")
    ap.add_argument("--hard-weight", type=float, default=1.0,
                    help="sampling weight of two-class and grey / clear ice frames (uniform: 1)")
    ap.add_argument("--balance", type=float, default=0.0,
                    help="class-balanced BCE: within each crop, ice and water pixels are weighted "
                         "so that each class carries half of the crop's weight, each weight capped "
                         "at this multiple of uniform (0: uniform weights). Many views hold only "
                         "2-14 %% ice, which a uniform loss lets the network call water.")
    ap.add_argument("--checkpoint", default=None,
                    help="state dict written at every --eval-every (to export an interrupted run)")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--crop", type=int, default=96)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--channels", default="8,16,24,32")
    ap.add_argument("--context", action="store_true",
                    help="dilation-4 bottleneck block and a frame-level mean branch (SmallUNet)")
    ap.add_argument("--val-share", type=float, default=0.1)
    ap.add_argument("--work-width", type=int, default=480, help="real frames' evaluation width")
    ap.add_argument("--eval-every", type=int, default=300, help="steps between real-frame figures")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(ROOT, "models", "ice_seg_small.onnx"))
    ap.add_argument("--opset", type=int, default=11)
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = random.Random(args.seed)
    nprng = np.random.default_rng(args.seed)
    t_start = time.time()

    frames = []
    for d in args.data:
        frames += load_dataset(d)
    order = list(range(len(frames)))
    random.Random(args.seed + 1000).shuffle(order)
    n_val = int(round(args.val_share * len(frames)))
    val = [frames[i] for i in order[:n_val]]
    train = [frames[i] for i in order[n_val:]]
    # Frames showing both classes, and grey or clear ice (which looks like calm water), are drawn
    # --hard-weight times as often as uniform frames (most rendered views are open water or snow).
    weights = []
    for f in train:
        two_class = (f.label == 1).any() and (f.label == 2).any()
        dark_ice = f.group in ("grey", "clear") and (f.label == 2).any()
        weights.append(1.0 + (args.hard_weight - 1.0) * (two_class or dark_ice))
    real = [] if args.no_real else [load_real(s) for s in (args.real or [MELT])]
    print("train.py: %d rendered frames for training, %d held out; real frames: %s"
          % (len(train), len(val), ", ".join(f.name for f in real) or "none"), flush=True)

    channels = tuple(int(c) for c in args.channels.split(","))
    model = SmallUNet(channels, args.context)
    n_params = sum(p.numel() for p in model.parameters())
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    budget_s = 60.0 * args.cpu_minutes
    cpu_start = time.process_time()
    step = 0
    loss_avg = None
    wall_budget_s = 60.0 * args.wall_minutes
    while step < args.max_steps:
        done = (time.process_time() - cpu_start) / budget_s
        if wall_budget_s > 0:
            done = max(done, (time.time() - t_start) / wall_budget_s)
        if done > 1.0:
            break
        # Cosine learning rate over the time budget.
        for g in opt.param_groups:
            g["lr"] = args.lr * 0.5 * (1 + math.cos(math.pi * min(1.0, done)))
        xs, ts, vs = [], [], []
        for _ in range(args.batch):
            src = real if real and rng.random() < args.real_share else train
            f = src[rng.randrange(len(src))] if src is real else rng.choices(train, weights)[0]
            x, t, v = augment(f, args.crop, rng, nprng, AUG[args.aug])
            xs.append(x), ts.append(t), vs.append(v)
        x = torch.from_numpy(np.stack(xs))
        t = torch.from_numpy(np.stack(ts))[:, None]
        v = torch.from_numpy(np.stack(vs))[:, None]
        logit = model(x)
        bce = F.binary_cross_entropy_with_logits(logit, t, reduction="none")
        p = torch.sigmoid(logit)
        inter = (p * t * v).sum()
        dice = 1 - (2 * inter + 1) / ((p * v).sum() + (t * v).sum() + 1)
        w = class_balance_weights(t, v, args.balance) if args.balance > 0 else v
        loss = (bce * w).sum() / w.sum().clamp(min=1) + 0.5 * dice
        opt.zero_grad()
        loss.backward()
        opt.step()
        loss_avg = loss.item() if loss_avg is None else 0.95 * loss_avg + 0.05 * loss.item()
        step += 1
        if step % 100 == 0:
            print("step %d  %.0f s wall  %.0f s CPU  loss %.4f" % (
                step, time.time() - t_start, time.process_time() - cpu_start, loss_avg), flush=True)
        if args.eval_every and step % args.eval_every == 0:
            if args.checkpoint:
                torch.save(model.state_dict(), args.checkpoint)
            r = real_figures(model, args.work_width)
            print("  real: " + "  ".join("%s %s" % (k.split("-")[-1], " ".join(
                "%s=%.3f" % (a, b) for a, b in v.items())) for k, v in r.items()), flush=True)
            model.train()

    train_s = time.time() - t_start
    model.eval()
    figures = {
        "steps": step,
        "train_wall_seconds": round(train_s),
        "train_cpu_seconds": round(time.process_time() - cpu_start),
        "parameters": n_params,
        "rendered_held_out": evaluate(model, val),
        "real": real_figures(model, args.work_width),
    }
    print(json.dumps(figures, indent=1), flush=True)

    dummy = torch.zeros(1, 4, 64, 96)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    torch.onnx.export(model, dummy, args.out, opset_version=args.opset, input_names=["input"],
                      output_names=["ice_logit"], do_constant_folding=True,
                      dynamic_axes={"input": {2: "height", 3: "width"},
                                    "ice_logit": {2: "height", 3: "width"}})
    inline_identities(args.out)
    # The importer that runs it: OpenCV's, at two sizes.
    net = cv2.dnn.readNetFromONNX(args.out)
    for h, w in [(64, 96), (272, 480)]:
        xin = nprng.normal(0, 1, (1, 4, h, w)).astype(np.float32)
        net.setInput(xin)
        out = net.forward()
        with torch.no_grad():
            ref = model(torch.from_numpy(xin)).numpy()
        if out.shape != ref.shape or np.abs(out - ref).max() > 1e-3:
            sys.exit("train.py: cv::dnn output differs from torch at %dx%d (max %.3g)"
                     % (w, h, np.abs(out - ref).max()))
    figures["onnx_bytes"] = os.path.getsize(args.out)
    torch.save(model.state_dict(), os.path.splitext(args.out)[0] + ".pt")
    with open(os.path.splitext(args.out)[0] + ".json", "w") as f:
        json.dump({"args": vars(args), "figures": figures}, f, indent=1)
    print("train.py: wrote %s (%d bytes), cv::dnn matches torch" % (args.out, figures["onnx_bytes"]))


if __name__ == "__main__":
    main()
