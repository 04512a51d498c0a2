#!/usr/bin/env python3
"""Validate an erodem HDF5 file against its machine-readable schema.

usage: validate.py FILE [FILE ...] [--schema-dir DIR]

The file's root attribute `schema` (e.g. "erodem.state") selects
data-schema/<kind>.schema.json (any *.schema.json whose "schema" matches).
Checks: every required object exists (required = whenever its parent exists),
dtypes and shapes match (symbols like "N" bind one value per wildcard instance),
nothing in the file is undescribed, and a dataset's H5MD `unit` attribute is the one the
schema names (required in files with /@units = 1); first of all, the content checksum that erodem
writes in the 512-byte user block ("erodem-sha256 v1 <hex>": SHA-256 of every byte after
it; data-schema/README.md), so a damaged file is reported before h5py parses it.
Exit 0 valid, 1 invalid, 2 usage/IO.
Needs only h5py and numpy (no erodem code).
"""
import glob
import hashlib
import json
import os
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def load_schemas(d):
    out = {}
    for p in sorted(glob.glob(os.path.join(d, "*.schema.json"))):
        with open(p) as f:
            s = json.load(f)
        out[s["schema"]] = s
    return out


def match(pattern, path):
    """return the tuple of wildcard values if `path` matches `pattern`, else None"""
    pp = [c for c in pattern.split("/") if c]
    cc = [c for c in path.split("/") if c]
    if len(pp) != len(cc):
        return None
    wild = []
    for p, c in zip(pp, cc):
        if p == "*":
            wild.append(c)
        elif p != c:
            return None
    return tuple(wild)


def dtype_ok(want, dt):
    for w in want.split("|"):
        if w == "string" and h5py.check_string_dtype(dt) is not None:
            return True
        if w != "string" and dt.kind in "iuf" and np.dtype(w) == dt:
            return True
    return False


def checksum_problem(path):
    """None when the file has no erodem user block or its checksum matches, else the problem."""
    with open(path, "rb") as f:
        head = f.read(520)
        if len(head) < 520 or head[512:520] != b"\x89HDF\r\n\x1a\n" or not any(head[:512]):
            return None  # no user block, or an empty one: nothing to check
        magic = b"erodem-sha256 v1 "
        line = head[:len(magic) + 65]
        if (not line.startswith(magic) or line[-1:] != b"\n" or any(head[len(line):512])
                or any(c not in b"0123456789abcdef" for c in line[len(magic):-1])):
            return "user block: no valid erodem checksum (damaged)"
        h = hashlib.sha256()
        f.seek(512)
        for chunk in iter(lambda: f.read(1 << 16), b""):
            h.update(chunk)
        if h.hexdigest().encode() != line[len(magic):-1]:
            return "content does not match its SHA-256 (damaged, or edited outside erodem)"
    return None


def validate(path, schemas):
    problem = checksum_problem(path)
    if problem:
        return ["/: " + problem]
    errs = []
    with h5py.File(path, "r") as f:
        kind = f.attrs.get("schema")
        if isinstance(kind, bytes):
            kind = kind.decode()
        if kind not in schemas:
            return [f"/: schema attribute {kind!r} names no known schema ({', '.join(sorted(schemas))})"]
        sch = schemas[kind]
        ver = int(f.attrs.get("schema_version", -1))
        if ver != sch["version"]:
            errs.append(f"/: schema_version {ver} but the schema describes version {sch['version']}")
        objs = sch["objects"]
        found = []  # (type, path, name, h5obj)

        def visit(name, obj):
            p = "/" + name
            found.append(("group" if isinstance(obj, h5py.Group) else "dataset", p, None, obj))

        f.visititems(visit)
        found.append(("group", "/", None, f))
        for t, p, _, obj in list(found):
            for a in obj.attrs:
                found.append(("attribute", p, a, obj))
        bindings = {}
        # H5MD units: a dataset's `unit` attribute must be the one its schema entry names; a
        # file that says it carries units (/@units = 1) must carry every one of them
        with_units = int(f.attrs.get("units", 0)) == 1
        for t, p, a, obj in found:
            if t == "attribute" and a == "unit" and isinstance(obj, h5py.Dataset):
                continue  # checked with its dataset below
            if t == "group" and p == "/":
                continue
            entry, wild = None, None
            for e in objs:
                if e["type"] != t:
                    continue
                w = match(e["path"], p) if e["path"] != "/" else (() if p == "/" else None)
                if w is None:
                    continue
                if t == "attribute" and e["name"] not in ("*", a):
                    continue
                entry, wild = e, w
                if t != "attribute" or e["name"] == a:
                    break
            where = p + (f"@{a}" if a else "")
            if entry is None:
                errs.append(f"{where}: not described by the schema")
                continue
            if t == "group":
                continue
            if t == "dataset":
                unit = obj.attrs.get("unit")
                if isinstance(unit, bytes):
                    unit = unit.decode()
                want_unit = entry.get("unit")
                if unit is not None and unit != want_unit:
                    errs.append(f"{where}@unit: {unit!r} but the schema says {want_unit!r}")
                elif unit is None and want_unit and with_units:
                    errs.append(f"{where}: unit attribute {want_unit!r} missing (the file has /@units = 1)")
            if t == "dataset":
                dt, shape = obj.dtype, obj.shape
            else:
                aid = h5py.h5a.open(obj.id, a.encode())
                dt, shape = aid.dtype, aid.shape
            if not dtype_ok(entry["dtype"], dt):
                errs.append(f"{where}: dtype {dt} but the schema says {entry['dtype']}")
            want = entry.get("shape", [])
            if len(want) != len(shape):
                errs.append(f"{where}: shape {shape} but the schema says {want}")
                continue
            for w, s in zip(want, shape):
                if isinstance(w, int):
                    if w != s:
                        errs.append(f"{where}: shape {shape} but the schema says {want}")
                else:
                    key = (wild, w)
                    if bindings.setdefault(key, s) != s:
                        errs.append(f"{where}: dimension {w} = {s} but {bindings[key]} elsewhere")
        # required objects, for every existing instance of the parent
        present = {(t, p, a) for t, p, a, _ in found}
        groups = [p for t, p, a, _ in found if t == "group"]
        for e in objs:
            if not e.get("required"):
                continue
            if e["type"] == "attribute":
                parents = [p for p in groups + [q for t, q, a, _ in found if t == "dataset"] if match(e["path"], p) is not None] if e["path"] != "/" else ["/"]
                if e["name"] == "*":
                    continue
                for p in parents:
                    if ("attribute", p, e["name"]) not in present:
                        errs.append(f"{p}@{e['name']}: required attribute missing")
            else:
                parent_pat = e["path"].rsplit("/", 1)[0] or "/"
                parents = [p for p in groups if (match(parent_pat, p) is not None if parent_pat != "/" else p == "/")]
                leaf = e["path"].rsplit("/", 1)[1]
                for p in parents:
                    names = [leaf] if leaf != "*" else None
                    if names is None:
                        continue
                    q = (p.rstrip("/") + "/" + leaf)
                    if (e["type"], q, None) not in present:
                        errs.append(f"{q}: required {e['type']} missing")
    return errs


def main(argv):
    args = [a for a in argv[1:]]
    sdir = HERE
    if "--schema-dir" in args:
        i = args.index("--schema-dir")
        sdir = args[i + 1]
        del args[i:i + 2]
    if not args or any(a.startswith("-") for a in args):
        print(__doc__, file=sys.stderr)
        return 2
    schemas = load_schemas(sdir)
    bad = 0
    for path in args:
        try:
            errs = validate(path, schemas)
        except (OSError, KeyError) as e:
            print(f"{path}: cannot read: {e}", file=sys.stderr)
            return 2
        if errs:
            bad += 1
            print(f"{path}: INVALID ({len(errs)} problems)")
            for e in errs[:50]:
                print("  " + e)
        else:
            print(f"{path}: valid")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
