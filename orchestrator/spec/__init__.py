"""Layer 1, the spec: the validated YAML experiment (model.py), how it is read (loading.py, yaml12.py)."""
