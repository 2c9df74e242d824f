"""The table of docs/cells.md from a campaign of docs/cells_campaign.sh:
python3 docs/cells_table.py out/cells_campaign 30"""
import json, math, os, sys
out, n = sys.argv[1], int(sys.argv[2])
names = {"v1": "kinematic errors off", "v2": "v1 + 2 mm TCP error", "v3": "every error, the prior",
         "v4": "v3 + 2 mm TCP error", "v5": "v3, identify per pair", "v6": "misalignment and noise only",
         "v7": "v6 + 2 mm TCP error"}
print("| variant | runs | joint / direct | joint / chained | loop fails | faulty pair named | coordination rms, worst pair |")
print("|---|---|---|---|---|---|---|")
for v, label in names.items():
    rs = []
    for s in range(1, n + 1):
        try:
            rs.append(json.load(open(f"{out}/{v}-{s}/result.json")))
        except (OSError, ValueError):
            pass
    if not rs:
        continue
    sq = {k: 0.0 for k in ("joint", "direct", "chained")}
    m = 0
    for r in rs:
        for k in sq:
            sq[k] += sum(e["translation_mm"] ** 2 for e in r["errors_by_solution"][k].values())
        m += len(r["errors_by_solution"]["joint"])
    rms = {k: math.sqrt(x / m) for k, x in sq.items()}
    fails = sum(any(not l["consistent"] for l in r["loops"]) for r in rs)
    named = sum(bool(r["suspect_edge"]) and r["suspect_edge"] == {"gripper": "ur5e_c", "probe": "kr6"} for r in rs)
    coord = max(min(p["coordination_error_mm"].values()) for r in rs for p in r["pairs"])
    print(f"| {v}: {label} | {len(rs)}/{n} | {rms['joint'] / rms['direct']:.3f} | {rms['joint'] / rms['chained']:.3f} "
          f"| {fails}/{len(rs)} | {named}/{len(rs)} | {coord:.4f} mm |")
