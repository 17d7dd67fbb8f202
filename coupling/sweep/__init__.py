"""`kolk sweep`: a scene's variants (the product or pairing of --set values, or a sweep file,
optionally an ensemble of perturbed starts) run in parallel on Dask distributed, each as an
ordinary `kolk run` folder; `kolk report DIR` compares them (coupling.report.sweep)."""
