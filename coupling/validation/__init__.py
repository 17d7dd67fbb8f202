"""Validation cases and studies: each case module has run(dx, out, progress) -> dict,
describe(dict) and a __main__ (`python -m coupling.validation.dambreak`); `kolk validate CASE`
runs the cases, `kolk study accuracy|stability` the studies."""
