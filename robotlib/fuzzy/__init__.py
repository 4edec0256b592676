"""Fuzzy-membership imitation between robots (thesis §4.5; DESIGN.md §12).

Modules: `membership` (triangular sets, fuzzify/defuzzify), `scenes` (who stands where, joint
correspondence), `perception` (marker blob features), `learning` (one network per membership
function), `experiment` (learn, imitate, score), `plots` (Fig. 4.11, learning curves).
"""
