hand: dlr4
candidates: 20
seed: 7
items:
  - {id: banana, mesh: objects/banana.obj}
  - {id: mug, scan: scans/mug.pcd, candidates: 50}
