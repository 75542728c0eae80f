- just
- a list
# expect: 1:1: top level must be a mapping
