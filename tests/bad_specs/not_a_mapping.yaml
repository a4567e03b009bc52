# BAD SPEC: the document is a YAML list, not a mapping.
- name: smoke
- engine: liggghts
- seed: 7
