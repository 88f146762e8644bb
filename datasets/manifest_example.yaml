# Example dataset manifest for `raygrasp run` (README "Dataset runs"). Paths are relative to
# this file. Kept small so it runs in seconds:
#   raygrasp run datasets/manifest_example.yaml --out results/example
hand: dlr4
candidates: 30
seed: 7
measure: q1
friction: 0.5
items:
  - {id: banana, mesh: objects/banana.obj}
  - {id: mustard_bottle, mesh: objects/mustard_bottle.obj, render: true}
  - {id: cracker_box, mesh: objects/cracker_box.obj, measure: q2}
  - {id: tomato_soup_can, mesh: objects/tomato_soup_can.obj, friction: 0.8, seed: 11}
