"""The table of docs/cells.md from the campaigns docs/cells_campaign.sh leaves:
python3 docs/cells_table.py out/cells_campaign"""
import glob, json, math, os, sys

out = sys.argv[1]
names = {"v1": "kinematic errors off", "v2": "v1 + 2 mm TCP error", "v3": "every error, the prior",
         "v4": "v3 + 2 mm TCP error", "v5": "v3, identify across the pairs", "v6": "misalignment and noise only",
         "v7": "v6 + 2 mm TCP error", "v8": "v4, identify across the pairs"}
FAULTY = "ur5e_c/kr6"  # the pair where kr6's probe is gripped
print("| variant | trials | joint / direct | joint / chained | loop fails | faulty pair named | any check fails | "
      "coordination rms, worst pair: joint bases / identified |")
print("|---|---|---|---|---|---|---|---|")
for v, label in names.items():
    trials = []
    for d in sorted(glob.glob(f"{out}/{v}")) + sorted(glob.glob(f"{out}/{v}-[0-9]")):
        path = os.path.join(d, "trials.jsonl")
        if os.path.exists(path):
            trials += [json.loads(l) for l in open(path) if l.strip()]
    cells = [t["cell"] for t in trials if t.get("cell")]
    if not cells:
        continue
    sq = {k: 0.0 for k in ("joint", "direct", "chained")}
    m = 0
    for c in cells:
        for robot in c["bases"].values():
            for k in sq:
                sq[k] += robot[k]["translation_mm"] ** 2
            m += 1
    rms = {k: math.sqrt(x / m) for k, x in sq.items()}
    fails = sum(any(not l["consistent"] for l in c["loops"]) for c in cells)
    named = sum(c["suspect_edge"] == FAULTY for c in cells)
    any_fail = sum(not c["consistent"] for c in cells)
    def worst(model):
        v = [p["coordination_mm"][model] for c in cells for p in c["pairs"] if model in p["coordination_mm"]]
        return f"{max(v):.4f}" if v else "-"
    print(f"| {v}: {label} | {len(cells)}/{len(trials)} | {rms['joint'] / rms['direct']:.3f} "
          f"| {rms['joint'] / rms['chained']:.3f} | {fails}/{len(cells)} | {named}/{len(cells)} | {any_fail}/{len(cells)} "
          f"| {worst('joint')} / {worst('joint-identified')} mm |")
