#!/usr/bin/python3
"""The learned segmentation vs the classical one on the real frames of ../shared/ice-images,
through the icewatch CLI (`icewatch measure-image [--model F]`): ice share in the ROI, and where
there is a reference, ice IoU on the pixels both decide. Milwaukee's reference is the RIce-Net
model's own output, NOT ground truth. Needs only python3 (no torch).

usage: /usr/bin/python3 tools/segnet/eval_real.py [--icewatch build/bin/icewatch]
           [--model models/ice_seg_small.onnx] [--out-dir DIR (masks and overlays)]
"""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
IMAGES = os.path.abspath(os.path.join(ROOT, "..", "shared", "ice-images"))

FRAMES = [
    # (stem, image extension, reference mask or None, what the frame is)
    ("stmoritz-ptz-2019-05-07-melt", ".png", "_label.png", "label (hand-drawn truth)"),
    ("stmoritz-ptz-2018-11-30-open-water", ".jpg", None, "open water: ice share should be ~0"),
    ("usgs-milwaukee-river-2024-01-13", ".jpg", "_ricenet-prediction_idx.png",
     "RIce-Net output (not truth), 66.55 % ice"),
]


def run(icewatch, stem, ext, ref, model, out_dir):
    cmd = [icewatch, "measure-image", "--image", os.path.join(IMAGES, stem + ext),
           "--roi", os.path.join(IMAGES, stem + "_roi.png")]
    if ref:
        cmd += ["--compare", os.path.join(IMAGES, stem + ref)]
    if model:
        cmd += ["--model", model]
    if out_dir:
        tag = "model" if model else "classical"
        cmd += ["--mask-out", os.path.join(out_dir, "%s_%s_mask.png" % (stem, tag)),
                "--overlay-out", os.path.join(out_dir, "%s_%s_overlay.jpg" % (stem, tag)),
                "--overlay-width", "960"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("eval_real.py: %s failed: %s" % (" ".join(cmd), p.stderr.strip()))
    return json.loads(p.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--icewatch", default=os.path.join(ROOT, "build", "bin", "icewatch"))
    ap.add_argument("--model", default=os.path.join(ROOT, "models", "ice_seg_small.onnx"))
    ap.add_argument("--out-dir", default="")
    args = ap.parse_args()
    if args.out_dir:
        os.makedirs(args.out_dir, exist_ok=True)
    print("%-36s %-10s %9s %9s %10s  %s" % ("frame", "path", "ice share", "ice IoU", "undecided",
                                          "reference"))
    for stem, ext, ref, what in FRAMES:
        for model in ("", args.model):
            j = run(args.icewatch, stem, ext, ref, model, args.out_dir)
            iou = "%.3f" % j["compare"]["ice_iou"] if "compare" in j else "-"
            und = j["undecided_pixels"] / max(1, j["roi_pixels"])
            print("%-36s %-10s %9.4f %9s %9.2f%%  %s" % (stem, j["segmentation"], j["ice_fraction"],
                                                      iou, 100 * und, what))


if __name__ == "__main__":
    main()
