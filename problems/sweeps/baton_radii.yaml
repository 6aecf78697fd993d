# A sweep for `hyperjump batch`: the baton of problems/baton.yaml (Montana, Section 3.5) turned
# half a turn with two object radii, each planned with two seeds: four runs.
#
#   hyperjump batch problems/sweeps/baton_radii.yaml --out results/
#   hyperjump batch --summary results/ --by r_o --plot
#
# Values are what `hyperjump plan --set NAME=VALUE` takes (strings are expressions over the
# task's parameters, numbers are written as given); task paths are relative to this file.
description: the baton over two object radii and two seeds

tasks: [../baton.yaml]

grid:
  r_o: ["0.010", "0.012"]   # object radius (m); the fingertip radius r_f stays 0.008 m
  half_turns: 1             # one value: every run turns the baton half a turn

seeds: [0, 1]

settings:
  - {time_limit: 60}        # s, a safety net as in the task file (its budgets are counts)

timeout: 120                # s per run (a run takes a few seconds)
