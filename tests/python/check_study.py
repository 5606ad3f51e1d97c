"""The study's data package and report checked by tools nobody here wrote.

Usage: python3 tests/python/check_study.py PKG REPORT

* Every table of the package loads with one `pandas.read_csv` call whose dtypes come from
  the table's schema, and holds to it: required cells present, allowed values only,
  datetimes that parse, primary keys unique, foreign keys resolved.
* Every paired comparison of the report's `claims.csv` is recomputed from the exported
  tables with `scipy.stats.ttest_rel` (its mean difference and 95% confidence interval)
  and must agree to 1e-9.
"""

import json
import math
import sys
from pathlib import Path

import pandas as pd
from scipy import stats

DTYPES = {
    "integer": "Int64",
    "number": "Float64",
    "boolean": "boolean",
    "string": "string",
    "datetime": "string",
}


def load(pkg: Path):
    descriptor = json.loads((pkg / "datapackage.json").read_text())
    tables = {}
    for r in descriptor["resources"]:
        fields = r["schema"]["fields"]
        dtype = {f["name"]: DTYPES[f["type"]] for f in fields}
        t = pd.read_csv(pkg / r["path"], dtype=dtype, keep_default_na=False, na_values=[""])
        assert list(t.columns) == [f["name"] for f in fields], r["name"]
        for f in fields:
            col = t[f["name"]]
            where = f"{r['name']}.{f['name']}"
            c = f.get("constraints", {})
            if c.get("required"):
                assert not col.isna().any(), f"{where}: a required cell is empty"
            if "enum" in c:
                bad = set(col.dropna()) - set(c["enum"])
                assert not bad, f"{where}: {bad}"
            if f["type"] == "datetime":
                pd.to_datetime(col.dropna(), format="ISO8601", utc=True)
        key = r["schema"].get("primaryKey", [])
        if key:
            assert not t.duplicated(subset=key).any(), f"{r['name']}: a key twice"
        tables[r["name"]] = (r, t)
    for name, (r, t) in tables.items():
        for fk in r["schema"].get("foreignKeys", []):
            there = tables[fk["reference"]["resource"]][1]
            left = t[fk["fields"]].dropna()
            right = there[fk["reference"]["fields"]]
            right.columns = fk["fields"]
            merged = left.merge(right.drop_duplicates(), how="left", indicator=True)
            assert (merged["_merge"] == "both").all(), f"{name}: {fk}"
    return {name: t for name, (_, t) in tables.items()}


LABELS = {"EVR": "evr", "no statement": "uninformed", "Mean": "mean", "ToM-2": "tom2"}


def team_values(t):
    """Per (team, condition): alignment and model error averaged over rounds 1..T, the
    block's position, and TLX (mean over participants)."""
    done = set(t["teams"].loc[t["teams"]["standing"] == "done", "team"])
    r = t["rounds"]
    r = r[(~r["practice"]) & (r["round"] >= 1) & r["team"].isin(done)].copy()
    models = [c for c in r.columns if c.startswith("model_emd_")]
    r["model_error"] = r[models].astype("float64").mean(axis=1, skipna=False)
    blocks = r.groupby(["team", "condition"]).agg(
        alignment=("alignment", "mean"),
        model_error=("model_error", lambda v: v.mean() if v.notna().all() else math.nan),
        position=("position", "first"),
    )
    s = t["scores"]
    s = s[(s["instrument"] == "tlx") & s["team"].isin(done) & s["condition"].notna()]
    tlx = s.groupby(["team", "condition"])["score"].mean().rename("workload")
    return blocks.join(tlx)


def pairs(v, label, quantity):
    col = {"alignment": "alignment", "model_error": "model_error", "workload": "workload"}[quantity]
    wide = v[col].unstack("condition")
    if label == "last − first":
        pos = v["position"].unstack("condition")
        first, last = {}, {}
        for team in pos.index:
            p = pos.loc[team].dropna()
            first[team] = v.loc[(team, p.idxmin()), "alignment"]
            last[team] = v.loc[(team, p.idxmax()), "alignment"]
        return pd.Series(last), pd.Series(first)
    a, b = label.split(" − ")
    if a == "with statements":
        with_ = [c for c in ("mean", "tom2") if c in wide.columns]
        x = wide[with_].mean(axis=1, skipna=False)
    else:
        x = wide[LABELS[a]]
    y = wide[LABELS[b]]
    both = x.notna() & y.notna()
    return x[both], y[both]


def close(a, b):
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def main(pkg, report):
    tables = load(Path(pkg))
    print(f"{len(tables)} tables load with their schemas' types")
    v = team_values(tables)
    claims = pd.read_csv(Path(report) / "claims.csv", keep_default_na=False, na_values=[""])
    checked = 0
    for _, c in claims.iterrows():
        x, y = pairs(v, c["comparison"], c["quantity"])
        assert len(x) == c["teams"], (c["comparison"], len(x), c["teams"])
        if len(x) < 2:
            continue
        t = stats.ttest_rel(x.astype(float), y.astype(float))
        ci = t.confidence_interval(0.95)
        mean = float((x - y).mean())
        for what, ours, theirs in (("mean", c["mean"], mean), ("lo", c["lo"], ci.low), ("hi", c["hi"], ci.high)):
            assert close(ours, theirs), f"{c['comparison']} {what}: {ours} against scipy's {theirs}"
        checked += 1
    assert checked > 0, "no comparison to check"
    print(f"{checked} paired intervals agree with scipy.stats.ttest_rel")


if __name__ == "__main__":
    main(*sys.argv[1:3])
