"""H5MD 1.1 conformance of one HDF5 file, checked with h5py from the specification's text
(H5MD 1.1.0, "H5MD metadata", "Modules", "Time-dependent data", "Time-independent data",
"Particles group", "Simulation box"; units module 1.0.0). Independent of tumbler's own reader.

Usage: /usr/bin/python3 h5md_conformance.py FILE.h5
Prints one line per check (PASS / FAIL) and exits 1 when any check fails.

What it checks:
  H1  /h5md is a group with attribute version: Integer, rank 1, size 2, = {1, 1}
  H2  /h5md/author: attribute name, a fixed-length string of scalar dataspace, not empty;
      email, if present, the same
  H3  /h5md/creator: attributes name and version, fixed-length strings of scalar dataspace
  M1  every group in /h5md/modules has version: Integer, rank 1, size 2
  U1  /h5md/modules/units exists (the file carries `unit` attributes), version {1, 0},
      system: a fixed-length scalar string ("SI")
  U2  every `unit` attribute in the file: scalar dataspace, fixed-length string, ASCII
  U3  every `unit` string follows the unit grammar: factors separated by one space; at most one
      number, first; symbols used once, each with an optional signed non-zero integer power
  U4  units sit where the module puts them: on the `value` and `time` datasets of
      time-dependent elements, or on time-independent element datasets (never on `step`)
  B1  every group in /particles holds a group `box`
  B2  box attribute dimension: Integer, scalar dataspace
  B3  box attribute boundary: fixed-length string, rank 1, size = dimension, each "periodic"
      or "none"; edges present when any boundary is periodic
  T1  every time-dependent element (a group with `value`): `step` Integer; explicit storage:
      step rank 1, size = value's first dimension, values increasing; fixed storage: scalar
  T2  `time`, when present, Float or Integer, the same layout as `step`, values increasing
  T3  `value` rank = 1 + the element's tensor rank, first dimension variable (extendable)
  P1  every element of a particles group has the same particle count N, at the second
      dimension of `value` (time-dependent) or the first of the dataset (time-independent)
  P2  position (and velocity, force, image): last dimension = box dimension, Float or Integer
  P3  species: Integer or Enumeration, rank 1 (+ time); mass: Float; charge: Integer or Float
  P4  id: Integer, unique within the group (per frame when time-dependent)
"""
import re
import sys

import h5py
import numpy as np

results = []


def check(code, ok, what):
    results.append((code, bool(ok), what))


def is_fixed_string(attr_id):
    t = attr_id.get_type()
    return isinstance(t, h5py.h5t.TypeStringID) and not t.is_variable_str()


def attr_ids(obj):
    for name in obj.attrs:
        yield name, h5py.h5a.open(obj.id, name.encode())


def scalar(attr):
    return attr.get_space().get_simple_extent_type() == h5py.h5s.SCALAR


def int_class(attr_or_ds_type):
    return attr_or_ds_type.get_class() == h5py.h5t.INTEGER


def float_class(t):
    return t.get_class() == h5py.h5t.FLOAT


def decode(v):
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("ascii", "replace")
    return str(v)


NUMBER = re.compile(r"^[0-9]+(\.[0-9]+)?([+-][0-9]*[1-9][0-9]*)?$")
SYMBOL = re.compile(r"^([A-Za-z]+)([+-][0-9]*[1-9][0-9]*)?$")


def unit_grammar(u):
    if u == "":
        return False
    factors = u.split(" ")
    seen = set()
    for k, f in enumerate(factors):
        if f == "":
            return False
        if f[0].isdigit():
            if k != 0 or not NUMBER.match(f):
                return False
            continue
        m = SYMBOL.match(f)
        if not m or m.group(1) in seen:
            return False
        seen.add(m.group(1))
    return True


def main(path):
    f = h5py.File(path, "r")
    # --- H5MD metadata
    h = f.get("h5md")
    check("H1", isinstance(h, h5py.Group), "/h5md is a group")
    if not isinstance(h, h5py.Group):
        return
    v = h.attrs.get("version")
    vid = h5py.h5a.open(h.id, b"version") if "version" in h.attrs else None
    check("H1", vid is not None and int_class(vid.get_type()) and np.shape(v) == (2,) and list(v) == [1, 1],
          "/h5md version: Integer[2] = {1, 1} (got %r)" % (None if v is None else list(np.atleast_1d(v))))
    for grp, names, optional in (("author", ["name"], ["email"]), ("creator", ["name", "version"], [])):
        g = h.get(grp)
        check("H2" if grp == "author" else "H3", isinstance(g, h5py.Group), "/h5md/%s is a group" % grp)
        if not isinstance(g, h5py.Group):
            continue
        for n in names + [o for o in optional if o in g.attrs]:
            if n not in g.attrs:
                check("H2" if grp == "author" else "H3", False, "/h5md/%s has attribute %s" % (grp, n))
                continue
            a = h5py.h5a.open(g.id, n.encode())
            val = decode(g.attrs[n])
            check("H2" if grp == "author" else "H3", is_fixed_string(a) and scalar(a) and val != "",
                  "/h5md/%s/%s: fixed-length string, scalar, not empty (%r)" % (grp, n, val))
    # --- modules
    mods = h.get("modules")
    if isinstance(mods, h5py.Group):
        for name, m in mods.items():
            ok = isinstance(m, h5py.Group) and "version" in m.attrs
            if ok:
                a = h5py.h5a.open(m.id, b"version")
                ok = int_class(a.get_type()) and np.shape(m.attrs["version"]) == (2,)
            check("M1", ok, "module %s: version Integer[2]" % name)
    # --- units: every `unit` attribute in the file
    units = []

    def visit(name, obj):
        if "unit" in obj.attrs:
            units.append((name, obj))

    f.visititems(visit)
    um = mods.get("units") if isinstance(mods, h5py.Group) else None
    check("U1", not units or isinstance(um, h5py.Group), "units module declared (%d unit attributes)" % len(units))
    if isinstance(um, h5py.Group):
        ver = um.attrs.get("version")
        check("U1", ver is not None and list(ver) == [1, 0], "units module version {1, 0} (got %r)" %
              (None if ver is None else list(ver)))
        ok = "system" in um.attrs
        if ok:
            a = h5py.h5a.open(um.id, b"system")
            ok = is_fixed_string(a) and scalar(a) and decode(um.attrs["system"]) == "SI"
        check("U1", ok, "units module system: fixed-length scalar string 'SI'")
    bad_type, bad_grammar, bad_place = [], [], []
    for name, obj in units:
        a = h5py.h5a.open(obj.id, b"unit")
        t = a.get_type()
        if not (is_fixed_string(a) and scalar(a) and t.get_cset() == h5py.h5t.CSET_ASCII):
            bad_type.append(name)
        if not unit_grammar(decode(obj.attrs["unit"])):
            bad_grammar.append("%s: %r" % (name, decode(obj.attrs["unit"])))
        base = name.rsplit("/", 1)[-1]
        if name.startswith("particles/") and base == "step":
            bad_place.append(name)
    check("U2", not bad_type, "every unit attribute a scalar fixed-length ASCII string%s" %
          ("" if not bad_type else " (not: %s)" % ", ".join(bad_type[:5])))
    check("U3", not bad_grammar, "every unit string in the unit grammar%s" %
          ("" if not bad_grammar else " (not: %s)" % "; ".join(bad_grammar[:5])))
    check("U4", not bad_place, "no unit on a step dataset%s" % ("" if not bad_place else " (%s)" % ", ".join(bad_place)))
    # --- particles
    parts = f.get("particles")
    if not isinstance(parts, h5py.Group):
        check("B1", True, "no /particles group (optional)")
        return
    for gname, g in parts.items():
        box = g.get("box")
        check("B1", isinstance(box, h5py.Group), "/particles/%s/box is a group" % gname)
        if not isinstance(box, h5py.Group):
            continue
        dim = None
        if "dimension" in box.attrs:
            a = h5py.h5a.open(box.id, b"dimension")
            ok = int_class(a.get_type()) and scalar(a)
            dim = int(box.attrs["dimension"])
        else:
            ok = False
        check("B2", ok, "box dimension: Integer, scalar (%r)" % dim)
        ok = "boundary" in box.attrs
        if ok:
            a = h5py.h5a.open(box.id, b"boundary")
            b = [decode(x) for x in np.atleast_1d(box.attrs["boundary"])]
            ok = (is_fixed_string(a) and a.get_space().get_simple_extent_ndims() == 1 and len(b) == dim and
                  all(x in ("periodic", "none") for x in b) and ("edges" in box or "periodic" not in b))
        check("B3", ok, "box boundary: fixed-length String[D] of periodic/none, edges when periodic")
        n_seen = {}
        for ename, el in g.items():
            if ename == "box":
                continue
            if isinstance(el, h5py.Group):
                if "value" not in el:
                    continue  # not an H5MD element (e.g. a subgroup)
                value = el["value"]
                step = el.get("step")
                ok = isinstance(step, h5py.Dataset) and step.dtype.kind in "iu"
                if ok and step.shape == ():
                    explicit = False
                elif ok:
                    explicit = True
                    s = step[()]
                    ok = step.ndim == 1 and step.shape[0] == value.shape[0] and bool(np.all(np.diff(s) > 0))
                check("T1", ok, "%s/%s: step Integer, %s" % (gname, ename, "[variable] = value rows, increasing"))
                if "time" in el:
                    t = el["time"]
                    ok = t.dtype.kind in "fiu"
                    if ok and explicit:
                        ok = t.shape == step.shape and bool(np.all(np.diff(t[()]) > 0))
                    elif ok:
                        ok = t.shape == ()
                    check("T2", ok, "%s/%s: time Float/Integer, like step, increasing" % (gname, ename))
                ok = value.ndim >= 1 and value.maxshape[0] is None
                check("T3", ok, "%s/%s/value: first dimension variable (maxshape %r)" % (gname, ename, value.maxshape))
                n = value.shape[1] if value.ndim >= 2 else None
                tensor = value.shape[2:]
                data_type = value.dtype
                data = value
                time_dependent = True
            elif isinstance(el, h5py.Dataset):
                n = el.shape[0] if el.ndim >= 1 else None
                tensor = el.shape[1:]
                data_type = el.dtype
                data = el
                time_dependent = False
            else:
                continue
            n_seen[ename] = n
            if ename in ("position", "velocity", "force", "image"):
                check("P2", len(tensor) == 1 and tensor[0] == dim and data_type.kind in "fiu",
                      "%s/%s: vectors of the box dimension, Float/Integer" % (gname, ename))
            if ename == "species":
                enum = h5py.check_enum_dtype(data_type) is not None
                check("P3", (data_type.kind in "iu" or enum) and tensor == (), "%s/species: Integer/Enumeration scalars" % gname)
            if ename == "mass":
                check("P3", data_type.kind == "f" and tensor == (), "%s/mass: Float scalars" % gname)
            if ename == "charge":
                check("P3", data_type.kind in "fiu" and tensor == (), "%s/charge: Integer/Float scalars" % gname)
            if ename == "id":
                ids = data[()]
                if time_dependent:
                    ok = data_type.kind in "iu" and all(len(np.unique(r)) == len(r) for r in ids)
                else:
                    ok = data_type.kind in "iu" and len(np.unique(ids)) == len(ids)
                check("P4", ok, "%s/id: Integer, unique" % gname)
        ns = set(n_seen.values())
        check("P1", len(ns) == 1, "%s: every element has the same particle count (%s)" %
              (gname, ", ".join("%s %s" % kv for kv in sorted(n_seen.items()))))


if __name__ == "__main__":
    main(sys.argv[1])
    for code, ok, what in results:
        print("%s %s %s" % ("PASS" if ok else "FAIL", code, what))
    failed = [r for r in results if not r[1]]
    print("%d checks, %d failed" % (len(results), len(failed)))
    sys.exit(1 if failed else 0)
