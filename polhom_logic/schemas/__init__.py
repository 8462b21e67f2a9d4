"""JSON Schemas of the file formats (policy, skill, rules, store index), shipped with the package.

They carry the structural checks of every reader (types, required and allowed keys,
enumerations, ranges); the checks across fields — ids that must exist, lengths that must
agree, probabilities that must sum to one — stay in the readers' code. Long per-state
arrays are described by their shape only; the readers check their elements with numpy.
``docs/formats.md`` publishes them.
"""
