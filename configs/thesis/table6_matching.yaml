# Tables 6.2-6.4 (thesis §6.6.4): transition models of three arm resistances.
# Each task adds its models (2000 random transitions) to the library in turn; after
# the last, every task's fresh batch (2000) is matched against the whole library:
# artifacts/table6_matching/<task>/match_*/matching.json is one row of each table.
# bench/table6.py prints the four tables over several sample sets (and Table 6.1).
run: table6_matching
description: matching matrices of arm transition models (Tables 6.2-6.4)
seed: 0
domain: arm
artifacts: ../../artifacts
tasks:
  - {name: k0.0, params: {resistance: 0.0, goal: 0.0792}}
  - {name: k1.5, params: {resistance: 1.5, goal: 0.0792}}
  - {name: k3.0, params: {resistance: 3.0, goal: 0.0792}}
stages:
  - name: train
    uses: sample
    params: {n: 2000, episode_steps: 10}
  - name: test
    uses: sample
    params: {n: 2000, episode_steps: 10}
  - name: trees
    uses: models
    params: {kind: transition, model: lg-tree, max_depth: 3, score: f_cdf}
    inputs: {library: prev/trees.library, samples: train.transitions}
  - name: lg3
    uses: models
    params: {kind: transition, model: lg, inputs: 3, score: f_cdf}
    inputs: {library: prev/lg3.library, samples: train.transitions}
  - name: lg2
    uses: models
    params: {kind: transition, model: lg, inputs: 2, score: f_cdf}
    inputs: {library: prev/lg2.library, samples: train.transitions}
  - name: match_trees
    uses: match
    inputs: {library: k3.0/trees.library, samples: test.transitions}
  - name: match_lg3
    uses: match
    inputs: {library: k3.0/lg3.library, samples: test.transitions}
  - name: match_lg2
    uses: match
    inputs: {library: k3.0/lg2.library, samples: test.transitions}
