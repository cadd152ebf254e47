#!/usr/bin/env python3
"""Held-out re-run of issue 26's attacks against a built binary.

Rebuilds each attack of the issue from the mini release (fixtures/mini) in a
scratch folder, runs the binary on it under the DEFAULT limits, and reports per
run: exit code, peak RSS (GNU time's %M, and the child's VmHWM from /proc
polled every 5 ms as tests/it/hostile_resources.rs's `measured` reads it; the
larger), wall and CPU seconds, the
bytes of stderr, and whether anything in the scratch folder other than the
output the command was told to write changed (paths, sizes, inodes, mtimes and
SHA-256 of every file, before and after).

    nice -n 19 python3 benches/hostile_check.py --bin target/release/bengal-hp \
        --work /tmp/hostile-check [--only ppmd,csv] [--markdown table.md]

A run passes when it exits 0, 1 or 2, stays under 400 MB and 60 s, changes
nothing outside its named output, and (where the attack must be refused or
named) its expectation holds. PPMd entries need `pyppmd` (pip); without it,
those cases are skipped and said so. The bind-mount case needs `unshare -rm`
(an unprivileged user namespace); where that is refused it is skipped.
Standard library only otherwise.
"""

import argparse
import bz2
import hashlib
import lzma
import os
import shlex
import shutil
import struct
import subprocess
import sys
import threading
import time
import zlib
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MINI = REPO / "fixtures" / "mini" / "Bengal-HP_RU"
PROMISE_KIB = 400 * 1000 * 1000 // 1024
PROMISE_S = 60.0
VICTIMS = [
    "Ashik_Karim_(cropped)_0.jpg",
    "Baul_singer_of_Shantiniketan_-_baul_singer_(50)_0.jpg",
    "Biplob_Majumder_(cropped)_0.jpg",
    "Boy_at_Rajshahi_(2010)_0.jpg",
]
MIB = 1 << 20


# ---------------------------------------------------------------- zip writing
def crc(b):
    return zlib.crc32(b) & 0xFFFFFFFF


def deflate(b):
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    return c.compress(b) + c.flush()


class Entry:
    """One zip entry: name, method, compressed bytes, CRC-32 and size."""

    def __init__(self, name, method, data, crc32, size, local_name=None, local_method=None):
        self.name, self.method, self.data = name, method, data
        self.crc32, self.size = crc32, size
        self.local_name = local_name or name
        self.local_method = method if local_method is None else local_method


def entry(name, raw, method="deflate"):
    if method == "stored":
        return Entry(name, 0, raw, crc(raw), len(raw))
    if method == "deflate":
        return Entry(name, 8, deflate(raw), crc(raw), len(raw))
    if method == "bzip2":
        return Entry(name, 12, bz2.compress(raw, 9), crc(raw), len(raw))
    if method == "lzma":
        # APPNOTE 5.8.8: version 2 bytes, properties size 2 bytes, properties, raw LZMA stream.
        f = [{"id": lzma.FILTER_LZMA1, "preset": 6}]
        body = lzma.compress(raw, format=lzma.FORMAT_RAW, filters=f)
        props = lzma._encode_filter_properties(f[0])
        return Entry(name, 14, b"\x09\x14" + struct.pack("<H", len(props)) + props + body, crc(raw), len(raw))
    if method == "ppmd":
        import pyppmd

        order, mem_mib, restore = 16, 256, 0  # the zip crate's level 9: the largest model
        enc = pyppmd.Ppmd8Encoder(order, mem_mib << 20, restore)
        body = enc.encode(raw) + enc.flush(endmark=False)
        head = struct.pack("<H", (order - 1) | ((mem_mib - 1) << 4) | (restore << 12))
        return Entry(name, 98, head + body, crc(raw), len(raw))
    raise ValueError(method)


def write_zip(path, entries):
    """A plain zip (no zip64): local headers, data, central directory, end record."""
    with open(path, "wb") as f:
        central = []
        for e in entries:
            off = f.tell()
            ln = e.local_name.encode()
            f.write(struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0x800, e.local_method, 0, 0x21,
                                e.crc32, len(e.data), e.size, len(ln), 0))
            f.write(ln)
            f.write(e.data)
            n = e.name.encode()
            central.append(struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 0x031E, 20, 0x800, e.method, 0,
                                       0x21, e.crc32, len(e.data), e.size, len(n), 0, 0, 0, 0,
                                       0o100644 << 16, off) + n)
        start = f.tell()
        for c in central:
            f.write(c)
        size = f.tell() - start
        count = len(entries)
        if count > 0xFFFE:
            # Zip64 end record and locator (APPNOTE 4.3.14, 4.3.15): the count does not fit 16 bits.
            at = f.tell()
            f.write(struct.pack("<IQHHIIQQQQ", 0x06064B50, 44, 45, 45, 0, 0, count, count, size, start))
            f.write(struct.pack("<IIQI", 0x07064B50, 0, at, 1))
            count = 0xFFFF
        f.write(struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, count, count, size, start, 0))


def tree_entries(root, prefix="Bengal-HP_RU/", method="deflate", replace=None):
    replace = replace or {}
    out = []
    for p in sorted(root.rglob("*")):
        if p.is_file():
            rel = p.relative_to(root).as_posix()
            raw = replace.get(rel, None)
            out.append(entry(prefix + rel, p.read_bytes() if raw is None else raw, method))
    return out


def npz_members(path):
    import zipfile

    with zipfile.ZipFile(path) as z:
        return [(i.filename, z.read(i)) for i in z.infolist()]


def zeros_npy(n):
    header = "{'descr': '|u1', 'fortran_order': False, 'shape': (%d,), }" % n
    header += " " * (63 - (len(header) + 10) % 64) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + bytes(n)


# ------------------------------------------------------------------- images
def png_chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc(kind + data))


def png_bomb(side):
    """`side`² 16-bit RGBA zeros, deflated row by row (never held whole)."""
    c = zlib.compressobj(9)
    row = bytes(1 + side * 8)
    body = b"".join(c.compress(row) for _ in range(side)) + c.flush()
    ihdr = struct.pack(">IIBBBBB", side, side, 16, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr) + png_chunk(b"IDAT", body) + png_chunk(b"IEND", b"")


def jpeg_claiming(side):
    b = bytearray((MINI / "train/images_train" / VICTIMS[0]).read_bytes())
    sof = b.find(b"\xff\xc0")
    b[sof + 5:sof + 9] = struct.pack(">HH", side, side)
    return bytes(b)


# ----------------------------------------------------------------- measuring
def snapshot(root):
    state = {}
    for dirpath, dirs, files in os.walk(root):
        for name in dirs + files:
            p = os.path.join(dirpath, name)
            st = os.lstat(p)
            digest = None
            if os.path.isfile(p) and not os.path.islink(p) and st.st_size <= 16 * MIB:
                with open(p, "rb") as f:
                    digest = hashlib.sha256(f.read()).hexdigest()
            state[os.path.relpath(p, root)] = (st.st_size, st.st_ino, st.st_mtime_ns, digest)
    return state


def changed_outside(before, after, named):
    def inside(rel):
        return any(rel == n or rel.startswith(n + os.sep) for n in named)

    def holds_named(rel):
        # A folder an output was written into: its mtime changes; its other fields must not.
        return any(n.startswith(rel + os.sep) for n in named)

    def same(k):
        a, b = before.get(k), after.get(k)
        if holds_named(k) and a and b:
            return a[:2] == b[:2]
        return a == b

    keys = set(before) | set(after)
    return sorted(k for k in keys if not inside(k) and not same(k))


def run(binary, args, threads, timeout, env_extra=None, wrapper=None):
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads), MALLOC_ARENA_MAX="2", NO_COLOR="1")
    env.update(env_extra or {})
    if args and args[0] == "verify":
        # Against the mini release's own profile, so that the untouched release
        # passes and a failure is the attack's.
        args = list(args) + ["--expect", MINI.parent / "expected.json"]
    cmd = (wrapper or []) + [str(binary)] + [str(a) for a in args]
    if wrapper == ["script"]:
        # On a terminal: `script` gives the command a pty and copies what it prints.
        # (stderr, where the progress bar draws, is left out: stdout is checked.)
        cmd = ["script", "-qefc", shlex.join(cmd[1:]) + " 2>/dev/null", "/dev/null"]
    # GNU time's %M: the peak RSS of a run too short for the polling below to see
    # (time is a small process, so its child's high-water mark starts small).
    timed = None
    if os.path.exists("/usr/bin/time"):
        timed = Path(os.environ.get("TMPDIR", "/tmp")) / f"hostile-check-{os.getpid()}.time"
        cmd = ["/usr/bin/time", "-f", "%M", "-o", str(timed)] + cmd
    scratch = Path(os.environ.get("TMPDIR", "/tmp"))
    out_path = scratch / f"hostile-check-{os.getpid()}.out"
    err_path = scratch / f"hostile-check-{os.getpid()}.err"
    out = open(out_path, "wb")
    err = open(err_path, "wb")
    start = time.monotonic()
    p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=err, env=env)
    hwm = 0
    status = rusage = None
    killed = False
    while True:
        try:
            for line in open(f"/proc/{p.pid}/status"):
                if line.startswith("VmHWM:"):
                    hwm = max(hwm, int(line.split()[1]))
        except OSError:
            pass
        pid, status, rusage = os.wait4(p.pid, os.WNOHANG)
        if pid == p.pid:
            break
        if time.monotonic() - start > timeout:
            p.kill()
            killed = True
            _, status, rusage = os.wait4(p.pid, 0)
            break
        time.sleep(0.005)
    wall = time.monotonic() - start
    p.returncode = os.waitstatus_to_exitcode(status)
    out.close()
    err.close()
    stderr = err_path.read_bytes()
    err_path.unlink()
    with open(out_path, "rb") as f:
        stdout = f.read(64 * MIB)
    out_path.unlink()
    if timed is not None:
        try:
            hwm = max(hwm, int(timed.read_text().split()[-1]))
        except (OSError, ValueError, IndexError):
            pass
        timed.unlink(missing_ok=True)
    return {
        "stdout": stdout,
        "code": None if killed else p.returncode,
        "peak_kib": hwm,
        "wall": wall,
        "cpu": rusage.ru_utime + rusage.ru_stime,
        "stderr": stderr,
    }


# --------------------------------------------------------------------- cases
def mini_copy(dst):
    root = dst / "Bengal-HP_RU"
    shutil.copytree(MINI, root)
    return root


def case_ppmd(w):
    write_zip(w / "ppmd9.zip", tree_entries(MINI, method="ppmd"))
    z = w / "ppmd9.zip"
    return [("stats", ["stats", z], 2, [], None),
            ("inspect, 8 threads", ["inspect", z], 8, [], None),
            ("verify", ["verify", z], 2, [], None)]


def case_ppmd_npz(w):
    root = mini_copy(w)
    for npz in root.rglob("*.npz"):
        write_zip(npz, [entry(n, d, "ppmd") for n, d in npz_members(npz)])
    return [("verify, PPMd npz members", ["verify", root], 2, [], None)]


def case_bzip2_members(w):
    root = mini_copy(w)
    bomb = entry("extra.npy", zeros_npy(255 * MIB), "bzip2")
    for npz in root.rglob("*.npz"):
        write_zip(npz, [entry(n, d) for n, d in npz_members(npz)] + [bomb])
    return [("verify, 311-byte bzip2 members of 255 MiB", ["verify", root], 2, [], None),
            ("stats", ["stats", root], 2, [], None)]


def case_parallel_entries(w):
    big = zeros_npy(120 * MIB)  # under the default 128 MiB entry bound
    out = []
    for method in ["deflate", "bzip2", "lzma"]:
        z = w / f"four-{method}.zip"
        e = entry("x", big, method)
        entries = tree_entries(MINI)
        for i, v in enumerate(VICTIMS):
            name = f"Bengal-HP_RU/train/images_train/{v}"
            entries = [x for x in entries if x.name != name]
            entries.append(Entry(name, e.method, e.data, e.crc32, e.size))
        write_zip(z, entries)
        out += [(f"verify, four 120 MiB {method} entries, 4 threads", ["verify", z], 4, [], None),
                (f"verify, four 120 MiB {method} entries, 8 threads", ["verify", z], 8, [], None)]
    return out


def case_inner_zip(w):
    inner = w / "inner.zip"
    write_zip(inner, tree_entries(MINI, method="stored"))
    outer = w / "download.zip"
    write_zip(outer, [entry("Bengal-HP_RU.zip", inner.read_bytes(), "deflate")])
    inner.unlink()
    return [("inspect, deflated inner zip", ["inspect", outer], 2, [], None),
            ("diff X X", ["diff", outer, outer], 2, [], None)]


def case_csv(w):
    root = mini_copy(w)
    preds = w / "line.csv"
    with open(preds, "wb") as f:
        f.write(b"image,yaw,pitch,roll\n")
        f.write(b"," * (250 * 1000 * 1000) + b"\n")
    rows = w / "rows.csv"
    with open(rows, "w") as f:
        f.write("image,yaw,pitch,roll\n")
        for i in range(2_000_000):
            f.write(f"img{i}.jpg,10,20,30\n")
    train = root / "train.csv"
    text = train.read_bytes()
    with open(train, "wb") as f:
        f.write(text.split(b"\n", 1)[0] + b"\n" + b"," * (200 * MIB) + b"\n")
    many = w / "many" / "Bengal-HP_RU"
    shutil.copytree(MINI, many)
    lines = (many / "train.csv").read_bytes().split(b"\n")
    with open(many / "train.csv", "wb") as f:
        f.write(lines[0] + b"\n")
        for i in range(2_000_000):
            f.write(b"x%d.JPG,a,b,c,d,e,f,g,h,i,j\n" % i)
    preds100 = w / "line100.csv"
    with open(preds100, "wb") as f:
        f.write(b"image,yaw,pitch,roll\n\x1b]0;owned\x07")
        f.write(b"," * (100 * 1000 * 1000) + b"\n")
    root100 = w / "c100" / "Bengal-HP_RU"
    shutil.copytree(MINI, root100)
    with open(root100 / "train.csv", "wb") as f:
        f.write(text.split(b"\n", 1)[0] + b"\n" + b"," * (100 * MIB) + b"\n")
    return [("eval, a 100 MB line of commas (under the entry bound)", ["eval", MINI, preds100], 2, [], "refused"),
            ("eval --labels, a 100 MB line", ["eval", "--labels", preds100, rows], 2, [], "refused"),
            ("stats, train.csv of 100 MiB of commas", ["stats", root100], 2, [], "refused"),
            ("export, train.csv of 100 MiB of commas", ["export", root100, "--to", "imagefolder", "--out",
             w / "c100-out"], 2, ["c100-out"], "refused"),
            ("eval, a 250 MB line of commas", ["eval", MINI, preds], 2, [], "refused"),
            ("eval --labels, a 250 MB line", ["eval", "--labels", preds, rows], 2, [], "refused"),
            ("eval, 2 M prediction rows", ["eval", MINI, rows], 2, [], "refused"),
            ("eval --labels, 2 M rows", ["eval", "--labels", rows, rows], 2, [], "refused"),
            ("stats, train.csv of 200 MiB of commas", ["stats", root], 2, [], "refused"),
            ("inspect, train.csv of 200 MiB of commas", ["inspect", root], 2, [], "refused"),
            ("export, train.csv of 2 M rows", ["export", many, "--to", "imagefolder", "--out", w / "many-out"],
             2, ["many-out"], "refused")]


def case_million_entries(w):
    entries = tree_entries(MINI)
    empty = Entry("", 0, b"", 0, 0)
    for i in range(1_000_000):
        e = Entry(f"Bengal-HP_RU/junk/{i}", 0, b"", 0, 0)
        entries.append(e)
    del empty
    write_zip(w / "million.zip", entries)
    return [("inspect, 1,000,000 empty entries", ["inspect", w / "million.zip"], 2, [], "refused"),
            ("verify", ["verify", w / "million.zip"], 2, [], "refused")]


def case_images(w):
    out = []
    for label, data, expect in [("a 4096² PNG bomb (%d KB)", png_bomb(4096), None),
                                ("an 11585² PNG bomb (%d KB)", png_bomb(11585), "refused"),
                                ("a JPEG claiming 8192² (%d KB)", jpeg_claiming(8192), "refused")]:
        d = w / label.split(" (")[0].replace(" ", "-").replace("²", "sq")
        d.mkdir()
        root = mini_copy(d)
        for v in VICTIMS:
            (root / "train/images_train" / v).write_bytes(data)
        label = label % (len(data) // 1000)
        rel = os.path.relpath(d, w)
        out += [(f"show, {label}", ["show", root, VICTIMS[0], "--out", d / "show.png"], 2,
                 [os.path.join(rel, "show.png")], expect),
                (f"verify --deep, four of {label}, 8 threads", ["verify", root, "--deep"], 8, [], "named")]
    return out


def case_checksums(w):
    root = mini_copy(w)
    big = w / "SHA256SUMS.big"
    line = "0" * 64 + "  train.csv\n"
    with open(big, "w") as f:
        for _ in range(255 * MIB // len(line)):
            f.write(line)
    esc = w / "SHA256SUMS.esc"
    with open(esc, "wb") as f:
        f.write(b"\x1b]0;owned\x07\x1b[2J" * (100 * 1000 * 1000 // 16) + b"\n")
    twice = w / "SHA256SUMS.twice"
    digest = hashlib.sha256((root / "train.csv").read_bytes()).hexdigest()
    twice.write_text(f"{digest}  train.csv\n{'0' * 64}  train.csv\n")
    return [("verify --manifest, 255 MiB checksum file", ["verify", root, "--manifest", big], 2, [], "refused"),
            ("verify --manifest, a 100 MB line of escapes", ["verify", root, "--manifest", esc], 2, [], "short"),
            ("verify --manifest, a file listed twice", ["verify", root, "--manifest", twice], 2, [], "refused")]


def case_text(w):
    root = mini_copy(w)
    img = root / "train/images_train" / VICTIMS[0]
    img.rename(img.with_name("bidi\u202egpj.exe_\x1b]0;t\x07.jpg"))
    return [("inspect (table), ESC/BEL/U+202E in a name", ["inspect", root], 2, [], "clean-stdout"),
            ("verify (table)", ["verify", root], 2, [], "clean-stdout"),
            ("manifest --format sha256sum, to a pipe", ["manifest", root, "--format", "sha256sum"], 2, [], "data"),
            ("manifest --format sha256sum, on a terminal", ["manifest", root, "--format", "sha256sum"], 2, [],
             ("clean-stdout", ["script"])),
            ("inspect --format csv, on a terminal", ["inspect", root, "--format", "csv"], 2, [],
             ("clean-stdout", ["script"]))]


def case_silent(w):
    root = mini_copy(w)
    npz = sorted(root.rglob("*.npz"))[0]
    members = npz_members(npz)
    write_zip(npz, [entry(n, d) for n, d in members] + [entry(members[0][0], members[0][1])])
    mism = w / "mismatch.zip"
    es = tree_entries(MINI)
    n = next(e for e in es if e.name.endswith(".npz"))
    n.local_name = "../../evil.npz"
    write_zip(mism, es)
    return [("verify, duplicate npz member", ["verify", root], 2, [], "refused"),
            ("manifest -o, a zip with a local/central name mismatch",
             ["manifest", mism, "-o", w / "m.json"], 2, ["m.json"], "refused"),
            ("verify, local/central name mismatch", ["verify", mism], 2, [], "refused")]


def case_export_race(w):
    # Two exports to one --out at once; a file the user writes into --out meanwhile.
    return [("export A and B to one --out at once", "race2", 2, ["race-out"], None),
            ("export, the user writes into --out during the run", "race-user", 2, ["race-out"], None)]


def case_bind_mount(w):
    root = mini_copy(w)
    view = w / "view"
    view.mkdir()
    probe = subprocess.run(["unshare", "-rm", "true"], capture_output=True)
    if probe.returncode != 0:
        return []
    wrapper = ["unshare", "-rm", "sh", "-c", f'mount --bind "{root}" "{view}" && exec "$0" "$@"']
    return [("export --out through a bind mount of the release",
             ["export", root, "--to", "imagefolder", "--out", view / "out"], 2, [], ("refused", wrapper)),
            ("manifest -o through a bind mount", ["manifest", root, "-o", view / "m.json"], 2, [],
             ("refused", wrapper))]


CASES = [
    ("ppmd", case_ppmd), ("ppmd-npz", case_ppmd_npz), ("bzip2", case_bzip2_members),
    ("parallel", case_parallel_entries), ("inner-zip", case_inner_zip), ("csv", case_csv),
    ("million", case_million_entries), ("images", case_images), ("checksums", case_checksums),
    ("text", case_text), ("silent", case_silent), ("race", case_export_race), ("bind", case_bind_mount),
]


def race(binary, w, timeout, kind):
    out = w / "race-out"
    env = dict(os.environ, RAYON_NUM_THREADS="2", NO_COLOR="1")
    start = time.monotonic()
    n = 2 if kind == "race2" else 1
    procs = [subprocess.Popen([str(binary), "export", str(MINI), "--to", "imagefolder", "--out", str(out)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env) for _ in range(n)]
    kept = None
    if kind == "race-user":
        # The user's file, written into the (still missing or empty) --out while it runs.
        time.sleep(0.03)
        out.mkdir(exist_ok=True)
        (out / "mine.txt").write_text("mine")
    codes = [p.wait(timeout) for p in procs]
    note = f"exits {codes}"
    ok = codes.count(0) <= 1
    if kind == "race-user":
        kept = (out / "mine.txt").exists()
        note += f"; the user's file kept: {kept}"
        ok = kept
    else:
        complete = (out / "README.md").exists() or any(out.rglob("*.jpg"))
        note += f"; --out complete: {complete}"
        ok = ok and complete
    return {"code": codes, "peak_kib": 0, "wall": time.monotonic() - start, "cpu": 0.0, "stdout": b"",
            "stderr": b"".join(p.stderr.read() for p in procs), "note": note, "ok_extra": ok}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=str(REPO / "target/release/bengal-hp"))
    ap.add_argument("--work", default="/tmp/hostile-check")
    ap.add_argument("--only", default="")
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--markdown")
    a = ap.parse_args()
    binary = Path(a.bin).resolve()
    only = {x for x in a.only.split(",") if x}
    rows = []
    for key, build in CASES:
        if only and key not in only:
            continue
        w = Path(a.work) / key
        shutil.rmtree(w, ignore_errors=True)
        w.mkdir(parents=True)
        try:
            runs = build(w)
        except ImportError as e:
            rows.append((key, "(skipped)", None, f"needs {e.name}"))
            continue
        if not runs:
            rows.append((key, "(skipped)", None, "unshare -rm refused (needs a user namespace)"))
            continue
        for label, args, threads, named, expect in runs:
            before = snapshot(w)
            wrapper = None
            if isinstance(expect, tuple):
                expect, wrapper = expect
            if args in ("race2", "race-user"):
                shutil.rmtree(w / "race-out", ignore_errors=True)
                before = snapshot(w)
                r = race(binary, w, a.timeout, args)
            else:
                r = run(binary, args, threads, a.timeout, wrapper=wrapper)
            after = snapshot(w)
            outside = changed_outside(before, after, named)
            notes = []
            ok = r.get("ok_extra", True)
            code = r["code"]
            if isinstance(code, list):
                pass
            elif code not in (0, 1, 2):
                ok = False
                notes.append(f"exit {code}")
            if r["peak_kib"] >= PROMISE_KIB or r["wall"] >= PROMISE_S:
                ok = False
            if outside:
                ok = False
                notes.append("changed: " + ", ".join(outside[:3]))
            if expect == "refused" and code == 0:
                ok = False
                notes.append("not refused")
            if expect == "named" and code == 0:
                ok = False
                notes.append("exit 0")
            if expect == "short" and len(r["stderr"]) > 64 * 1024:
                ok = False
                notes.append("long stderr")
            if expect == "clean-stdout":
                raw = [c for c in (b"\x1b", b"\x07", "\u202e".encode()) if c in r["stdout"]]
                if raw:
                    ok = False
                    notes.append(f"raw {raw} in stdout")
            if expect == "data":
                raw = [c for c in (b"\x1b", b"\x07", "\u202e".encode()) if c in r["stdout"]]
                notes.append(f"raw {raw} kept: a pipe gets the data as it is" if raw else "escaped")
            if wrapper and wrapper != ["script"] and b"inside" not in r["stderr"]:
                ok = False
                notes.append("not refused as inside the release")
            if "note" in r:
                notes.append(r["note"])
            if code == 1 and not r["stderr"].strip():
                said = [l for l in r["stdout"].decode("utf-8", "replace").splitlines()
                        if "┆ FAIL ┆" in l or "│ error" in l or l.startswith("FAIL")]
                if said:
                    notes.append("says: " + " ".join(said[0].split())[:100])
            rows.append((key, label, r, "; ".join(notes), ok))
            print(f"{key:10} {label:60} exit {code} {r['peak_kib'] / 1024:7.1f} MiB "
                  f"{r['wall']:6.2f} s {r['cpu']:6.2f} CPU-s {len(r['stderr']):8d} B stderr {'ok' if ok else 'FAIL'} {'; '.join(notes)}",
                  flush=True)
            first = r["stderr"].split(b"\n", 1)[0][:160].decode("utf-8", "backslashreplace")
            print(f"           {first.encode('unicode_escape').decode()}", flush=True)
        shutil.rmtree(w, ignore_errors=True)
    lines = ["| case | run | exit | peak RSS | wall | CPU | stderr | outside changed | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        if row[2] is None:
            lines.append(f"| {row[0]} | {row[1]} | | | | | | | {row[3]} |")
            continue
        key, label, r, notes, ok = row
        peak = f"{r['peak_kib'] / 1024:.0f} MiB" if r["peak_kib"] else "—"
        outside = "yes" if "changed:" in notes else "no"
        lines.append(f"| {key} | {label} | {r['code']} | {peak} | {r['wall']:.2f} s | {r['cpu']:.2f} s | "
                     f"{len(r['stderr'])} B | "
                     f"{outside} | {'bounded' if ok else 'FAIL'}{' (' + notes + ')' if notes else ''} |")
    table = "\n".join(lines)
    print(table)
    if a.markdown:
        Path(a.markdown).write_text(table + "\n")
    return 0 if all(r[2] is None or r[4] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
