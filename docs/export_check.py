#!/usr/bin/env python3
"""Checks that `bengal-hp export --to imagefolder` output loads with Hugging Face
`datasets`: `load_dataset("imagefolder", data_dir=DIR)` gives the splits with the
exported counts, the decoded `image` column, every metadata column, and the
labels exactly as written in each split's metadata.jsonl.

    pip install datasets pillow
    cargo build --release
    python3 docs/export_check.py [--release fixtures/mini/Bengal-HP_RU] [--bin target/release/bengal-hp]

Exits 0 when everything matches, 1 (with what differs) otherwise. Not run by
`cargo test` (which needs no Python); the result is recorded in docs/export.md.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--release", default=os.path.join(ROOT, "fixtures", "mini", "Bengal-HP_RU"))
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "bengal-hp"))
    a = ap.parse_args()

    import datasets
    import PIL

    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "hf")
        subprocess.run([a.bin, "export", a.release, "--to", "imagefolder", "--out", out, "-q"], check=True)
        written = {}
        for split in ("train", "test"):
            path = os.path.join(out, split, "metadata.jsonl")
            if os.path.exists(path):
                with open(path, encoding="utf-8") as f:
                    written[split] = [json.loads(line) for line in f]
        ds = datasets.load_dataset("imagefolder", data_dir=out, cache_dir=os.path.join(tmp, "cache"))
        print(f"datasets {datasets.__version__}, Pillow {PIL.__version__}")
        for split, d in ds.items():
            print(f"{split}: features {list(d.features)[:4]} ... {list(d.features)[-4:]}")
        if sorted(ds.keys()) != sorted(written.keys()):
            problems.append(f"splits {sorted(ds.keys())}, exported {sorted(written.keys())}")
        for split, rows in written.items():
            if split not in ds:
                continue
            d = ds[split]
            if d.num_rows != len(rows):
                problems.append(f"{split}: {d.num_rows} rows, exported {len(rows)}")
            want_cols = ["image"] + [k for k in rows[0] if k != "file_name"]
            if sorted(d.column_names) != sorted(want_cols):
                problems.append(f"{split}: columns {d.column_names}, expected {want_cols}")
            # Rows come back in an order of datasets' choosing: match by release_path.
            by_path = {r["release_path"]: r for r in rows}
            for i, row in enumerate(d):
                w = by_path.get(row["release_path"])
                if w is None:
                    problems.append(f"{split}: row {i} has unknown release_path {row['release_path']}")
                    continue
                for k, v in w.items():
                    if k == "file_name":
                        continue
                    if row[k] != v:
                        problems.append(f"{split}: {w['release_path']}: {k} = {row[k]!r}, written {v!r}")
                        break
                img = row["image"]
                if not isinstance(img, PIL.Image.Image) or img.size[0] == 0:
                    problems.append(f"{split}: {w['release_path']}: image not decoded")
            print(f"{split}: {d.num_rows} rows, {len(d.column_names)} columns, "
                  f"first yaw {d[0]['yaw']!r}, image {d[0]['image'].size}")
    if problems:
        print("MISMATCH:")
        for p in problems[:20]:
            print("  " + p)
        sys.exit(1)
    print("OK: every split, count, column and label matches metadata.jsonl")


if __name__ == "__main__":
    main()
