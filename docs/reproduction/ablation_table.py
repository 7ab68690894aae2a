"""The ablation table of docs/reproduction.md from a folder of run records.

Usage: python3 docs/reproduction/ablation_table.py docs/reproduction/runs/authors_ablation

One Markdown row per finished run: arm, zones, seed, outcome, its generation,
matings, matings per robot per generation (each mating counted for both parents
over the robots that walked each window, as analyze's matings_per_robot), the
mean share of robots inside a zone at a window's end, and the largest population.
"""
import csv,json,os,sys,glob
root = sys.argv[1]
arms=['method','profile','box_zones','spawn_at_radius','core_position','reassign','yaw_zero','spawn_drop','reference_loop','qpos_inputs','drop_evaluation']
rows=[]
for arm in arms:
    for z in (9,17):
        for seed in (1,2):
            d=f"{root}/arm={arm},zones.count={z}/seed-{seed:03d}"
            if not os.path.exists(d+'/summary.json'): continue
            s=json.load(open(d+'/summary.json'))
            r=list(csv.DictReader(open(d+'/generations.csv')))
            m=sum(int(x['matings']) for x in r)
            walk=sum(int(r[i-1]['population']) for i in range(1,len(r)))
            occ=[float(x['zone_occupancy']) for x in r[1:] if x['zone_occupancy'] not in ('','NaN')]
            peak=max(int(x['population']) for x in r)
            rows.append((arm,z,seed,s['outcome'],s['last_generation'],m,2*m/walk,sum(occ)/len(occ),peak))
for a,z,seed,o,g,m,rate,occ,peak in rows:
    print(f"| {a} | {z} | {seed} | {o} | {g} | {m} | {rate:.4f} | {occ:.3f} | {peak} |")
